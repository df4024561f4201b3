//! Names of the options that appear on the command line and in TOML files. Each option is one
//! enum defined through [`option_enum!`](crate::option_enum): strum's `EnumString`,
//! `IntoStaticStr`, `VariantArray` (command line, through the CLI's value parser) and serde, both
//! with kebab-case names derived from the variant names, so a name is written nowhere by hand,
//! and `name()` and `Display` ([`option_names!`](crate::option_names)). [`OptionEnum`] is what a
//! command-line parser needs of such an enum.

#[doc(hidden)]
pub use strum as __strum;

/// An option enum: its variants and their names (the command line's possible values).
pub trait OptionEnum:
    Copy + std::str::FromStr + strum::VariantArray + Into<&'static str> + 'static
{
    /// The option's name on the command line and in files.
    fn option_name(self) -> &'static str {
        self.into()
    }
}

impl<T> OptionEnum for T where
    T: Copy + std::str::FromStr + strum::VariantArray + Into<&'static str> + 'static
{
}

/// Define an option enum: its variants' kebab-case names in files (serde) and on the command line
/// (strum), `name()` and `Display`, with `Clone, Copy, Debug, PartialEq, Eq`. Further derives
/// (`Default`, `Hash`, ...) go in the enum's own attributes. The defining crate depends on serde
/// and strum (the derives name them).
#[macro_export]
macro_rules! option_enum {
    ($(#[$meta:meta])* $vis:vis enum $name:ident { $($body:tt)* }) => {
        $(#[$meta])*
        #[derive(
            Clone,
            Copy,
            Debug,
            PartialEq,
            Eq,
            serde::Serialize,
            serde::Deserialize,
            strum::EnumString,
            strum::IntoStaticStr,
            strum::VariantArray,
        )]
        #[serde(rename_all = "kebab-case")]
        #[strum(serialize_all = "kebab-case")]
        $vis enum $name { $($body)* }
        $crate::option_names!($name);
    };
}

/// Give option enums `name()` (their command-line and file name) and `Display`, from their
/// strum names.
#[macro_export]
macro_rules! option_names {
    ($($t:ty),+ $(,)?) => {$(
        impl $t {
            /// The option's name on the command line and in files.
            pub fn name(&self) -> &'static str {
                self.into()
            }
        }
        impl ::std::fmt::Display for $t {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.name())
            }
        }
    )+};
}

/// Assert that an option enum's serde names are its strum names (for the tests of each crate
/// that defines options): every variant serialises to its command-line name, and that name
/// parses back to the variant, through serde and through `FromStr`.
pub fn assert_serde_names<T>()
where
    T: OptionEnum + serde::Serialize + serde::de::DeserializeOwned + PartialEq + std::fmt::Debug,
{
    #[derive(serde::Serialize, serde::Deserialize)]
    struct Wrap<T> {
        v: T,
    }
    for &v in T::VARIANTS {
        let name = v.option_name();
        let text = toml::to_string(&Wrap { v }).expect("an option serialises");
        assert_eq!(
            text.trim(),
            format!("v = \"{name}\""),
            "{v:?}: file form, command-line name {name:?}"
        );
        let back: Wrap<T> = toml::from_str(&text).expect("an option's file form parses");
        assert_eq!(back.v, v, "{v:?}: {name:?} parses back as {:?}", back.v);
        assert_eq!(
            name.parse::<T>().ok(),
            Some(v),
            "{v:?}: {name:?} by FromStr"
        );
    }
}

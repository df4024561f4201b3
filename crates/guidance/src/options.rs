//! Names of the options that appear on the command line and in TOML files. Each option is one
//! enum deriving `clap::ValueEnum` (command line) and serde with `rename_all = "kebab-case"`
//! (files); both derive the same kebab-case names from the variant names, so a name is written
//! nowhere by hand. [`option_names!`](crate::option_names) gives each such enum `name()` and
//! `Display` from the `ValueEnum` names.

#[doc(hidden)]
pub use clap as __clap;

/// Give option enums `name()` (their command-line and file name) and `Display`, from their
/// `clap::ValueEnum` names.
#[macro_export]
macro_rules! option_names {
    ($($t:ty),+ $(,)?) => {$(
        impl $t {
            /// The option's name on the command line and in files.
            pub fn name(&self) -> String {
                use $crate::options::__clap::ValueEnum;
                self.to_possible_value()
                    .map(|v| v.get_name().to_string())
                    .unwrap_or_default()
            }
        }
        impl ::std::fmt::Display for $t {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(&self.name())
            }
        }
    )+};
}

/// Check that an option enum's serde names are its `ValueEnum` names (for the tests of each
/// crate that defines options): every variant serialises to its command-line name, and that
/// name parses back to the variant.
pub fn serde_names_match<T>() -> Result<(), String>
where
    T: clap::ValueEnum
        + serde::Serialize
        + serde::de::DeserializeOwned
        + PartialEq
        + std::fmt::Debug,
{
    #[derive(serde::Serialize, serde::Deserialize)]
    struct Wrap<T> {
        v: T,
    }
    for v in T::value_variants() {
        let name = v
            .to_possible_value()
            .map(|p| p.get_name().to_string())
            .ok_or_else(|| format!("{v:?} has no command-line name"))?;
        let text = toml::to_string(&Wrap { v: v.clone() }).map_err(|e| e.to_string())?;
        if text.trim() != format!("v = \"{name}\"") {
            return Err(format!(
                "{v:?}: file form {text:?}, command-line name {name:?}"
            ));
        }
        let back: Wrap<T> = toml::from_str(&text).map_err(|e| e.to_string())?;
        if back.v != *v {
            return Err(format!("{v:?}: {name:?} parses back as {:?}", back.v));
        }
    }
    Ok(())
}

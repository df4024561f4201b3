//! The manifests as types. Every output folder carries `manifest.json`: a [`Head`] (what wrote
//! it, when, from which commit), the details of its kind (a type implementing [`Details`], with
//! its own schema name and version) and the listing of its files with their sizes and SHA-256.
//! The folder's writer is [`crate::output::OutputDir`]; a reader gets a [`Manifest`] back with
//! its format, schema and fields checked (a field no type knows is refused, as a manifest of
//! another version would be).

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The format marker of our manifests (the head and the listing).
pub const FORMAT: &str = "ivf-output/1";
/// The manifest's file name inside an output folder.
pub const MANIFEST: &str = "manifest.json";

/// What a kind of output records about itself beside the head and the listing.
pub trait Details: Serialize + DeserializeOwned {
    /// Its schema name and version, e.g. `ivf-experiment/1`: a reader refuses another.
    const SCHEMA: &'static str;
}

/// The head of every manifest: the format, the kind of output, where it came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Head {
    /// [`FORMAT`].
    pub format: String,
    /// The command that wrote the folder (`experiment`, `sweep cell`, ...).
    pub kind: String,
    /// The schema of the details ([`Details::SCHEMA`]).
    pub schema: String,
    /// The command line (lossy UTF-8).
    pub command: Vec<String>,
    /// The workbench version.
    pub version: String,
    /// The commit the binary was built from.
    pub commit: String,
    /// CPU model and cores.
    pub machine: String,
    /// When it was finished (s since the Unix epoch).
    pub unix_time_s: u64,
}

/// A file listed in a manifest.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ListedFile {
    /// Path relative to the output folder, `/`-separated.
    pub path: String,
    /// Size in bytes.
    pub bytes: u64,
    /// SHA-256, hex.
    pub sha256: String,
}

/// A manifest: the head, the details of its kind, the files it lists.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound(serialize = "D: Serialize", deserialize = "D: DeserializeOwned"))]
pub struct Manifest<D> {
    /// What wrote it.
    #[serde(flatten)]
    pub head: Head,
    /// What its kind records.
    #[serde(flatten)]
    pub details: D,
    /// Every file of the folder but the manifest, with its size and SHA-256.
    pub listing: Vec<ListedFile>,
}

/// Details of a kind that records nothing more (a test's, a folder's whose files say it all).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NoDetails {}

impl Details for NoDetails {
    const SCHEMA: &'static str = "ivf-none/1";
}

/// A file of an output folder and its rows, as a manifest lists what it wrote.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileRows {
    /// Path relative to the folder.
    pub file: String,
    /// Data rows (none for a text file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rows: Option<usize>,
}

impl FileRows {
    /// `file` with `rows` data rows.
    pub fn new(file: impl Into<String>, rows: usize) -> Self {
        FileRows {
            file: file.into(),
            rows: Some(rows),
        }
    }
}

impl<D: Serialize> Manifest<D> {
    /// The manifest as the text of `manifest.json` (its details owned or borrowed).
    pub fn to_json(&self) -> String {
        let v = serde_json::to_value(self).expect("a manifest serialises");
        format!("{v:#}\n")
    }
}

impl<D: Details> Manifest<D> {
    /// A manifest from the text of `manifest.json`; the error says what is wrong: another
    /// format or schema, a missing field, a field no type of this version knows.
    pub fn from_json(text: &str) -> Result<Self, String> {
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
        let field = |k: &str| v.get(k).and_then(|x| x.as_str()).unwrap_or("none");
        if field("format") != FORMAT {
            return Err(format!("format {:?}, expected {FORMAT:?}", field("format")));
        }
        if field("schema") != D::SCHEMA {
            return Err(format!(
                "schema {:?}, expected {:?} (written by another version or another command)",
                field("schema"),
                D::SCHEMA
            ));
        }
        let m: Self = serde_json::from_value(v.clone()).map_err(|e| e.to_string())?;
        // Flattened fields cannot deny unknown ones: what the types write back must be all.
        let known = serde_json::to_value(&m).expect("a manifest serialises");
        if let (Some(read), Some(known)) = (v.as_object(), known.as_object()) {
            if let Some(k) = read.keys().find(|k| !known.contains_key(*k)) {
                return Err(format!("unknown field {k:?} for schema {}", D::SCHEMA));
            }
        }
        Ok(m)
    }

    /// The manifest of the output folder `dir`, read as a regular file (a FIFO, a link or a
    /// folder in its place is refused unopened); the error names the file.
    pub fn read(dir: &Path) -> Result<Self, crate::Error> {
        let p = dir.join(MANIFEST);
        let bad = |what: String| crate::Error::input(format!("{}: {what}", p.display()));
        let text = ivf_kinematics::input_file::read_text(&p).map_err(|e| bad(e.to_string()))?;
        Self::from_json(&text).map_err(bad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    struct Seeded {
        seed: u64,
    }

    impl Details for Seeded {
        const SCHEMA: &'static str = "ivf-seeded/1";
    }

    fn manifest() -> Manifest<Seeded> {
        Manifest {
            head: Head {
                format: FORMAT.into(),
                kind: "test".into(),
                schema: Seeded::SCHEMA.into(),
                command: vec!["ivf".into(), "test".into()],
                version: "0.1.0".into(),
                commit: "abc".into(),
                machine: "cpu (2 cores)".into(),
                unix_time_s: 1,
            },
            details: Seeded { seed: 7 },
            listing: vec![ListedFile {
                path: "a.csv".into(),
                bytes: 3,
                sha256: "00".into(),
            }],
        }
    }

    #[test]
    fn a_manifest_reads_back_whole_and_flat() {
        let m = manifest();
        let text = m.to_json();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["seed"], 7, "{text}");
        assert_eq!(v["kind"], "test");
        assert_eq!(Manifest::<Seeded>::from_json(&text).unwrap(), m);
    }

    #[test]
    fn another_format_schema_or_field_is_refused_by_name() {
        let text = manifest().to_json();
        let e = Manifest::<Seeded>::from_json(&text.replace(FORMAT, "ivf-output/0")).unwrap_err();
        assert!(e.contains("ivf-output/0"), "{e}");
        let e = Manifest::<Seeded>::from_json(&text.replace("ivf-seeded/1", "ivf-seeded/2"))
            .unwrap_err();
        assert!(
            e.contains("ivf-seeded/2") && e.contains("ivf-seeded/1"),
            "{e}"
        );
        let e = Manifest::<Seeded>::from_json(&text.replace("\"seed\"", "\"seeds\"")).unwrap_err();
        assert!(e.contains("seed"), "{e}");
        let extra = text.replacen('{', "{\"planted\": 1,", 1);
        let e = Manifest::<Seeded>::from_json(&extra).unwrap_err();
        assert!(e.contains("\"planted\""), "{e}");
        assert!(Manifest::<Seeded>::from_json("[")
            .unwrap_err()
            .contains("not JSON"));
    }
}

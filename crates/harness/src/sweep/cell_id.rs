//! A cell's id: the first 16 hex digits (lowercase) of the SHA-256 of its resolved experiment.
//! It names the cell's folder (`cells/<id>/`) and its failure record (`failures/<id>.json`), so
//! it is checked wherever it is read: a plan cannot name a path outside the sweep folder.

use ivf_results::{Error, Result};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Hex digits of an id.
pub const CELL_ID_LEN: usize = 16;

/// A checked cell id (16 lowercase hex digits).
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct CellId(String);

impl CellId {
    /// `s` as an id, or an error naming it (cut short) and what an id is.
    pub fn parse(s: &str) -> Result<Self> {
        if s.len() == CELL_ID_LEN
            && s.bytes()
                .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
        {
            Ok(CellId(s.to_string()))
        } else {
            Err(Error::input(format!(
                "cell id {:?}: expected {CELL_ID_LEN} lowercase hex digits",
                ivf_kinematics::input_file::truncated(s, 40)
            )))
        }
    }

    /// The id as text.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl TryFrom<String> for CellId {
    type Error = Error;
    fn try_from(s: String) -> Result<Self> {
        CellId::parse(&s)
    }
}

impl From<CellId> for String {
    fn from(id: CellId) -> String {
        id.0
    }
}

impl fmt::Display for CellId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::ops::Deref for CellId {
    type Target = str;
    fn deref(&self) -> &str {
        &self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_sixteen_lowercase_hex_digits_are_an_id() {
        assert_eq!(
            CellId::parse("0123456789abcdef").unwrap().as_str(),
            "0123456789abcdef"
        );
        for bad in [
            "",
            "0123456789ABCDEF",
            "0123456789abcde",
            "0123456789abcdef0",
            "../../victimdir/r",
            "/etc/passwd/aaaaa",
            "0123456789abcde\n",
        ] {
            let e = CellId::parse(bad).unwrap_err();
            assert_eq!(e.exit_code(), 2, "{bad:?}");
            assert!(e.to_string().contains("16 lowercase hex digits"), "{e}");
        }
        let e = serde_json::from_str::<CellId>("\"../x\"")
            .unwrap_err()
            .to_string();
        assert!(e.contains("hex digits"), "{e}");
    }
}

//! Strict fixed-size arrays for serde: a file that gives 8 numbers where 7 are expected is an
//! error naming both counts, not 7 numbers read and one dropped.

use serde::{de::Error, Deserialize, Deserializer};

/// Deserialise exactly `N` numbers (`#[serde(deserialize_with = "ivf_kinematics::strict::array")]`).
pub fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    let n = v.len();
    v.try_into()
        .map_err(|_| D::Error::invalid_length(n, &format!("exactly {N} numbers").as_str()))
}

/// [`array()`] for an optional field (`#[serde(default, deserialize_with = ...)]`).
pub fn option_array<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<[f64; N]>, D::Error> {
    array(d).map(Some)
}

#[cfg(test)]
mod tests {
    #[derive(serde::Deserialize, Debug)]
    struct T {
        #[serde(deserialize_with = "super::array")]
        q: [f64; 3],
    }

    #[test]
    fn the_count_must_match() {
        let t: T = toml::from_str("q = [1, 2, 3]").unwrap();
        assert_eq!(t.q, [1.0, 2.0, 3.0]);
        for bad in ["q = [1, 2, 3, 4]", "q = [1, 2]", "q = []"] {
            let e = toml::from_str::<T>(bad).unwrap_err().to_string();
            assert!(e.contains("exactly 3 numbers") && e.contains("q ="), "{e}");
        }
    }
}

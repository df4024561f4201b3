//! Numbers in messages ([`crate::show`]): at most 6 significant digits, so `1e308` reads as
//! `1e308`, not as 309 digits.

use std::fmt;

/// `f64` shown with at most 6 significant digits (plain notation from 1e-4 to 1e6, scientific
/// outside; trailing zeros dropped; NaN and infinities as Rust writes them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sig(pub f64);

impl fmt::Display for Sig {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if !v.is_finite() || v == 0.0 {
            return write!(f, "{v}");
        }
        let a = v.abs();
        if (1e-4..1e6).contains(&a) {
            let digits = 5 - a.log10().floor() as i32;
            let s = format!("{v:.*}", digits.max(0) as usize);
            let s = if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.').to_string()
            } else {
                s
            };
            // Rounding can carry to a seventh digit's place (999999.5): fall through to e.
            if s.trim_start_matches('-')
                .replace('.', "")
                .trim_start_matches('0')
                .len()
                <= 6
            {
                return f.write_str(&s);
            }
        }
        let s = format!("{v:.5e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        write!(f, "{m}e{e}")
    }
}

#[cfg(test)]
mod tests {
    use super::Sig;

    #[test]
    fn six_significant_digits_at_most() {
        let cases = [
            (1e308, "1e308"),
            (-1e300, "-1e300"),
            (1.7976931348623157e308, "1.79769e308"),
            (0.34, "0.34"),
            (120.0, "120"),
            (-170.0, "-170"),
            (2.5, "2.5"),
            (1.0 / 3.0, "0.333333"),
            (123456.7, "123457"),
            (999999.7, "1e6"),
            (1e-5, "1e-5"),
            (5e-324, "4.94066e-324"),
            (0.0, "0"),
            (f64::NAN, "NaN"),
            (f64::NEG_INFINITY, "-inf"),
        ];
        for (v, want) in cases {
            assert_eq!(Sig(v).to_string(), want, "{v:e}");
        }
    }
}

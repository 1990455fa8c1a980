//! Numbers as the sentences of the report write them.
//!
//! The verdicts the library chooses from its results (Problem 2.1 e–f,
//! 2.2 c–e, h–i) are plain text with numbers in them; [`Sci`] writes a
//! number in scientific notation the way a reader expects, `3.49 × 10⁻³`,
//! not as Rust's `3.49e-3`, and [`significant`] rounds to significant digits
//! in plain decimal notation.

use std::fmt;

/// A number in scientific notation with `.1` decimals, for `format!`:
/// `format!("{}", Sci(0.00349, 2))` is `3.49 × 10⁻³`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sci(pub f64, pub usize);

impl fmt::Display for Sci {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Sci(x, decimals) = *self;
        let s = format!("{x:.decimals$e}");
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        let mantissa = mantissa.replace('-', "−");
        if exponent == "0" {
            return f.write_str(&mantissa);
        }
        let superscript = superscript(exponent.parse().unwrap_or(0));
        write!(f, "{mantissa} × 10{superscript}")
    }
}

/// `x` with `decimals` decimals, a true minus sign (U+2212), and never
/// "−0": the way the report's sentences write a measured number.
pub fn fixed(x: f64, decimals: usize) -> String {
    let text = format!("{x:.decimals$}");
    let zero = text
        .trim_start_matches('-')
        .chars()
        .all(|c| matches!(c, '0' | '.'));
    if zero {
        text.trim_start_matches('-').to_string()
    } else {
        text.replace('-', "\u{2212}")
    }
}

/// `x` as short as it round-trips, with a true minus sign: `−0.8`, `0.25`, `3`.
pub fn shortest(x: f64) -> String {
    let text = format!("{x}");
    if x == 0.0 {
        "0".to_string()
    } else {
        text.replace('-', "\u{2212}")
    }
}

/// A vector written `[0.3, −0.8]`.
pub fn vector(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| shortest(*x)).collect();
    format!("[{}]", items.join(", "))
}

/// `x` with `decimals` decimals and its sign always written, `+0.057` or
/// `−0.302` (zero without a sign).
pub fn signed(x: f64, decimals: usize) -> String {
    let text = fixed(x, decimals);
    if text.starts_with('\u{2212}') || text.trim_start_matches(['0', '.']).is_empty() {
        text
    } else {
        format!("+{text}")
    }
}

/// A non-negative integer in Unicode subscript digits: `12` is `₁₂`.
pub fn subscript(n: usize) -> String {
    n.to_string()
        .chars()
        .map(|c| char::from_u32(0x2080 + c.to_digit(10).unwrap_or(0)).unwrap_or(c))
        .collect()
}

/// An integer in Unicode superscript digits, with a true minus: `−3` is `⁻³`.
pub fn superscript(n: i32) -> String {
    n.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}

/// `x` rounded to `digits` significant digits, in plain decimal notation
/// (`significant(0.012345, 3)` is `0.0123`, `significant(1234.5, 3)` is `1234`).
pub fn significant(x: f64, digits: i32) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor() as i32;
    let decimals = (digits - 1 - magnitude).max(0) as usize;
    format!("{x:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::Sci;

    #[test]
    fn fixed_decimals_with_a_true_minus() {
        assert_eq!(super::fixed(-12.5, 2), "\u{2212}12.50");
        assert_eq!(super::fixed(-0.0004, 2), "0.00");
        assert_eq!(super::fixed(0.997, 3), "0.997");
        assert_eq!(super::signed(0.0567, 3), "+0.057");
        assert_eq!(super::vector(&[0.3, -0.8]), "[0.3, \u{2212}0.8]");
        assert_eq!(super::shortest(-0.0), "0");
        assert_eq!(super::subscript(12), "₁₂");
        assert_eq!(super::signed(-0.3025, 2), "\u{2212}0.30");
        assert_eq!(super::signed(-0.0001, 2), "0.00");
    }

    #[test]
    fn writes_powers_of_ten_as_superscripts() {
        assert_eq!(Sci(0.00349, 2).to_string(), "3.49 × 10⁻³");
        assert_eq!(Sci(-2.5e12, 1).to_string(), "−2.5 × 10¹²");
        assert_eq!(Sci(4.0, 0).to_string(), "4");
        assert_eq!(Sci(1e-10, 0).to_string(), "1 × 10⁻¹⁰");
    }
}

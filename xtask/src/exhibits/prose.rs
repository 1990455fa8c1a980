//! Numbers as the book writes them: the one number formatter of the report.
//!
//! Every number the reader sees goes through here: the `{{res KEY FMT}}`
//! placeholders of the chapters (the numbers inside their conditional
//! wordings too), the tables and figures of [`crate::exhibits`] and the bench.
//! [`number`] writes a number in a [`Notation`] for its [`Place`]: in text
//! with a true minus sign (U+2212) and scientific notation as
//! `3.49 × 10<sup>−3</sup>` (the HTML the book's Markdown passes through,
//! with narrow no-break spaces around the ×), in a formula as
//! `3.49 \times 10^{-3}`; never as Rust's `3.49e-3`. [`Sci`] is the text
//! form for `format!`, [`fixed`] and [`significant`] the plain decimal ones.

use std::fmt;

/// How a number is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Notation {
    /// As short as round-trips (integers without a decimal point).
    Shortest,
    /// A fixed number of decimals.
    Decimals(usize),
    /// Scientific notation with this many decimals in the mantissa.
    Scientific(usize),
    /// This many significant digits, scientific only when very large or small.
    Significant(usize),
}

/// Where a number stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// Running text or a table cell (Markdown).
    Text,
    /// Inside a LaTeX formula.
    Math,
    /// Plain Unicode text, where no markup is read (an image's text
    /// alternative): the exponent in superscript digits, `5.48 × 10⁻⁶⁴`.
    Plain,
}

/// Significant-digit numbers whose power of ten lies in this range are
/// written in plain decimal notation, others in scientific notation.
const PLAIN_EXPONENTS: std::ops::Range<i32> = -3..6;

/// `x` in `notation`, written for `place`.
pub fn number(x: f64, notation: Notation, place: Place) -> String {
    let (mantissa, exponent) = match notation {
        Notation::Shortest => (format!("{x}"), None),
        Notation::Decimals(d) => (format!("{x:.d$}"), None),
        Notation::Scientific(d) => scientific(x, d),
        Notation::Significant(s) => {
            let e = if x == 0.0 {
                0
            } else {
                x.abs().log10().floor() as i32
            };
            if PLAIN_EXPONENTS.contains(&e) {
                let d = (s as i32 - 1 - e).max(0) as usize;
                (format!("{x:.d$}"), None)
            } else {
                scientific(x, s.saturating_sub(1))
            }
        }
    };
    match (place, exponent) {
        (Place::Math, None) => mantissa,
        (Place::Math, Some(e)) => format!(r"{mantissa} \times 10^{{{e}}}"),
        (Place::Text, None) => mantissa.replace('-', "\u{2212}"),
        (Place::Text, Some(e)) => format!(
            "{}&#8239;×&#8239;10<sup>{}</sup>",
            mantissa.replace('-', "\u{2212}"),
            e.to_string().replace('-', "\u{2212}")
        ),
        (Place::Plain, None) => mantissa.replace('-', "\u{2212}"),
        (Place::Plain, Some(e)) => format!(
            "{}\u{202f}×\u{202f}10{}",
            mantissa.replace('-', "\u{2212}"),
            superscript(e)
        ),
    }
}

/// Rust's scientific form split into mantissa and exponent (`None` for 10⁰).
fn scientific(x: f64, decimals: usize) -> (String, Option<i32>) {
    let s = format!("{x:.decimals$e}");
    match s.split_once('e') {
        Some((m, e)) => {
            let e: i32 = e.parse().unwrap_or(0);
            (m.to_string(), (e != 0).then_some(e))
        }
        // NaN and infinity have no exponent.
        None => (s, None),
    }
}

/// A number in scientific notation with `.1` decimals, in text, for
/// `format!`: `format!("{}", Sci(0.00349, 2))` is
/// `3.49&#8239;×&#8239;10<sup>−3</sup>`, which the book shows as 3.49 × 10⁻³.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sci(pub f64, pub usize);

impl fmt::Display for Sci {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&number(self.0, Notation::Scientific(self.1), Place::Text))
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
/// with a true minus sign (`significant(0.012345, 3)` is `0.0123`,
/// `significant(1234.5, 3)` is `1234`).
pub fn significant(x: f64, digits: i32) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor() as i32;
    let decimals = (digits - 1 - magnitude).max(0) as usize;
    format!("{x:.decimals$}").replace('-', "\u{2212}")
}

/// [`significant`] with a `+` before a positive value: `+0.56`, `−0.21`.
pub fn signed_significant(x: f64, digits: i32) -> String {
    let text = significant(x, digits);
    if x > 0.0 { format!("+{text}") } else { text }
}

/// A ratio "N times": one decimal below 10 (`2.5`), none from 10 on (`26`).
pub fn factor(x: f64) -> String {
    fixed(x, if x < 10.0 { 1 } else { 0 })
}

#[cfg(test)]
mod tests {
    use super::{Notation, Place, Sci, factor, number, signed_significant, significant};

    #[test]
    fn plain_text_writes_the_exponent_in_superscript() {
        assert_eq!(
            number(-5.477e-64, Notation::Significant(3), Place::Plain),
            "\u{2212}5.48\u{202f}×\u{202f}10⁻⁶⁴"
        );
        assert_eq!(
            number(0.263, Notation::Significant(3), Place::Plain),
            "0.263"
        );
        assert_eq!(
            number(1.5e12, Notation::Significant(2), Place::Plain),
            "1.5\u{202f}×\u{202f}10¹²"
        );
    }

    #[test]
    fn significant_digits_in_plain_decimals() {
        assert_eq!(significant(9.80665, 3), "9.81");
        assert_eq!(significant(0.0012345, 2), "0.0012");
        assert_eq!(significant(-29.4321, 5), "\u{2212}29.432");
        assert_eq!(signed_significant(0.555, 2), "+0.56");
        assert_eq!(factor(2.54), "2.5");
        assert_eq!(factor(26.2), "26");
        assert_eq!(significant(1234.5, 3), "1234");
    }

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
    fn writes_powers_of_ten_the_same_way_everywhere() {
        let (t, m) = (Place::Text, Place::Math);
        assert_eq!(
            Sci(0.00349, 2).to_string(),
            "3.49&#8239;×&#8239;10<sup>\u{2212}3</sup>"
        );
        assert_eq!(
            Sci(-2.5e12, 1).to_string(),
            "\u{2212}2.5&#8239;×&#8239;10<sup>12</sup>"
        );
        assert_eq!(Sci(4.0, 0).to_string(), "4");
        assert_eq!(number(9.80665, Notation::Decimals(2), t), "9.81");
        assert_eq!(number(-0.5, Notation::Decimals(1), t), "\u{2212}0.5");
        assert_eq!(number(300.0, Notation::Shortest, t), "300");
        assert_eq!(
            number(0.000123, Notation::Significant(2), m),
            r"1.2 \times 10^{-4}"
        );
        assert_eq!(number(12.345, Notation::Significant(3), t), "12.3");
        assert_eq!(
            number(2.5e4, Notation::Scientific(1), t),
            "2.5&#8239;×&#8239;10<sup>4</sup>"
        );
        assert_eq!(number(f64::NAN, Notation::Scientific(1), t), "NaN");
    }
}

//! How the appendix writes what the bench measured: fitted exponents,
//! counts grouped in thousands, bytes in binary units, durations in s, ms
//! or µs and the fitted parts of a cost down to ps, all built on
//! [`crate::exhibits::prose::number`].

use crate::exhibits::prose::{Notation, Place, number};

/// Decimals of a fitted exponent.
const EXPONENT_DECIMALS: usize = 2;

/// A fitted exponent with [`EXPONENT_DECIMALS`] decimals for `place`; one
/// that rounds to zero is written without a sign (no "−0.00").
pub(super) fn exponent(e: f64, place: Place) -> String {
    let text = number(e, Notation::Decimals(EXPONENT_DECIMALS), place);
    let unsigned = text.trim_start_matches(['-', '\u{2212}']);
    if unsigned.chars().all(|c| matches!(c, '0' | '.')) {
        unsigned.to_string()
    } else {
        text
    }
}

/// Counts with more digits than this are grouped in thousands.
const UNGROUPED_DIGITS: usize = 4;
/// Digits in a group.
const GROUP_DIGITS: usize = 3;
/// The separator of thousands groups: a narrow no-break space.
const GROUP_SEPARATOR: char = '\u{202f}';

/// A count as digits, grouped in thousands when it has more than
/// [`UNGROUPED_DIGITS`] digits (1000, 10 000, 1 000 000).
pub(super) fn count(v: f64) -> String {
    let digits = number(v.round(), Notation::Decimals(0), Place::Text);
    let len = digits.chars().count();
    let mut out = String::new();
    for (i, ch) in digits.chars().enumerate() {
        if i > 0 && (len - i).is_multiple_of(GROUP_DIGITS) && len > UNGROUPED_DIGITS {
            out.push(GROUP_SEPARATOR);
        }
        out.push(ch);
    }
    out
}

/// Bytes with a binary unit: whole bytes, else one decimal.
pub(crate) fn bytes(b: f64) -> String {
    const UNITS: [&str; 4] = ["B", "KiB", "MiB", "GiB"];
    const STEP: f64 = 1024.0;
    let mut v = b;
    let mut unit = 0;
    while v >= STEP && unit + 1 < UNITS.len() {
        v /= STEP;
        unit += 1;
    }
    let decimals = if unit == 0 { 0 } else { 1 };
    format!(
        "{} {}",
        number(v, Notation::Decimals(decimals), Place::Text),
        UNITS[unit]
    )
}

/// Seconds in the largest of s, ms and µs that keeps the number at least 1.
pub(super) fn duration(s: f64) -> String {
    let (value, unit, decimals) = if s >= 1.0 {
        (s, "s", 2)
    } else if s >= 1e-3 {
        (s * 1e3, "ms", 2)
    } else {
        (s * 1e6, "µs", 1)
    };
    format!(
        "{} {unit}",
        number(value, Notation::Decimals(decimals), Place::Text)
    )
}

/// Significant digits of a fitted part of a cost.
const FITTED_DIGITS: usize = 3;

/// A fitted part of a cost, `a` in s or `b` in s per unit of its growth
/// term, with [`FITTED_DIGITS`] significant digits in the largest of s, ms,
/// µs, ns and ps that keeps the rounded number at least 1 (ps below that);
/// zero is `0 s`. A time per sample or per `n²` can be far below a
/// microsecond.
pub(super) fn fitted_time(s: f64) -> String {
    const UNITS: [(f64, &str); 5] = [
        (1.0, "s"),
        (1e-3, "ms"),
        (1e-6, "µs"),
        (1e-9, "ns"),
        (1e-12, "ps"),
    ];
    if s == 0.0 {
        return "0 s".to_string();
    }
    let last = UNITS[UNITS.len() - 1];
    // Rounded first, so that 999.6 µs is 1.00 ms and 9.9999 µs is 10.0 µs.
    let (value, unit) = UNITS
        .iter()
        .map(|&(scale, unit)| (round_significant(s / scale, FITTED_DIGITS), unit))
        .find(|&(value, _)| value >= 1.0)
        .unwrap_or((round_significant(s / last.0, FITTED_DIGITS), last.1));
    format!(
        "{} {unit}",
        number(value, Notation::Significant(FITTED_DIGITS), Place::Text)
    )
}

/// `v > 0` rounded to `digits` significant digits.
fn round_significant(v: f64, digits: usize) -> f64 {
    let step = 10f64.powi(v.log10().floor() as i32 + 1 - digits as i32);
    (v / step).round() * step
}

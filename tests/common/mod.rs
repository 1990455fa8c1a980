//! Inputs of the integration tests that come from the course: its generators'
//! reference outputs, checked in under `tests/fixtures/` (their provenance is
//! in `tests/fixtures/README.md`), and its Spinbot data file, which the
//! repository may not hold: the tests that need it are ignored by default and
//! read it from the path in [`COURSE_DATA_VAR`].
#![allow(dead_code)]

use approx::abs_diff_eq;
use rlbook::spinbot::data::SpinbotData;
use std::path::Path;

/// The environment variable naming the course's `spinbotdata.txt`.
pub const COURSE_DATA_VAR: &str = "RLBOOK_COURSE_DATA";

/// Rows of numbers of `tests/fixtures/NAME` (whitespace separated; `#` lines
/// and blank lines skipped).
pub fn fixture(name: &str) -> Vec<Vec<f64>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name);
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("the fixture {} is checked in: {e}", path.display()));
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            l.split_whitespace()
                .map(|v| v.parse().expect("a number"))
                .collect()
        })
        .collect()
}

/// Column `col` of `rows`.
pub fn column(rows: &[Vec<f64>], col: usize) -> Vec<f64> {
    rows.iter().map(|r| r[col]).collect()
}

/// Asserts that `ours` agrees with `reference` element by element within
/// `epsilon` (absolute), naming `what` and the first index that misses;
/// returns the largest deviation.
pub fn assert_close(what: &str, reference: &[f64], ours: &[f64], epsilon: f64) -> f64 {
    assert_eq!(reference.len(), ours.len(), "{what}: lengths");
    for (k, (r, o)) in reference.iter().zip(ours).enumerate() {
        assert!(
            abs_diff_eq!(r, o, epsilon = epsilon),
            "{what}[{k}]: {o} vs the reference's {r} (|dev| {:e} > {epsilon:e})",
            (r - o).abs()
        );
    }
    reference
        .iter()
        .zip(ours)
        .map(|(r, o)| (r - o).abs())
        .fold(0.0, f64::max)
}

/// The course's Spinbot data file, from the path in [`COURSE_DATA_VAR`]
/// (absolute, or relative to the crate's root, where `cargo test` runs).
/// The tests that call it are ignored by default; one that is run without
/// the variable, or with a path that does not hold the file, fails.
pub fn course_data() -> SpinbotData {
    let path = std::env::var(COURSE_DATA_VAR).unwrap_or_else(|_| {
        panic!(
            "this test needs the course's spinbotdata.txt: set {COURSE_DATA_VAR} to its path \
             (the test is ignored unless it is asked for)"
        )
    });
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {path} (from {COURSE_DATA_VAR}): {e}"));
    SpinbotData::parse(&text, &path)
        .unwrap_or_else(|e| panic!("{path} (from {COURSE_DATA_VAR}) is no Spinbot data file: {e}"))
}

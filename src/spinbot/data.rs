//! The Spinbot's logged samples, parsed from the course's text format.
//!
//! Problem 2.1 hands out `spinbotdata.txt`: a 12-row matrix whose columns are
//! samples taken at 500 Hz and whose rows are q1, q2, q3, their velocities,
//! their accelerations and the forces/torques u1, u2, u3. This module turns
//! that text into [`SpinbotData`] (and back, for the data our simulator
//! ships), naming `file:line:column` and the problem when the text is not such
//! a matrix.
//!
//! # File format
//!
//! * One line per row, values separated by whitespace, one column per sample.
//!   Numbers may use scientific notation (`9.5e-03`) or Fortran's
//!   (`9.5D-03`, or `9.5-103` for three-digit exponents); NaN and infinity
//!   are rejected.
//! * Lines end with LF, CR LF or a lone CR (old Mac files). Values are
//!   separated by ASCII whitespace only: any other character, visible or not
//!   (a no-break space, a byte order mark), makes its token an error that
//!   names the character.
//! * Blank lines are ignored; a line whose first non-blank character is `#`
//!   is a comment. A `#` after values on a data line is an error that says
//!   so, not part of a number.
//! * The text must be UTF-8 ([`SpinbotData::parse_bytes`] names the line and
//!   column of the first byte that is not).
//! * Optional ground truth, written by our simulator (the course's file has
//!   none): one comment line starting with `# truth` followed by `key=value`
//!   pairs, for example
//!   `# truth m1=0.3 m2=1.2 g=9.81 I2=0.3 b1=4 fc1=2 noise_u=0.1`.
//!   `m1` and `m2` (kg) and `g` (m/s²) are required. The effects of the
//!   simulated robot that the homework's model leaves out are optional: `I2`,
//!   a rotational inertia about joint 2 that does not move with q3 (kg m²);
//!   viscous friction `b1`, `b2`, `b3` (N s/m, N m s/rad, N s/m) and Coulomb
//!   friction `fc1`, `fc2`, `fc3` (N, N m, N) per joint. An absent effect is
//!   one the robot does not have. The standard deviations of the additive
//!   Gaussian sensor noise on positions (`noise_q`, m or rad), velocities
//!   (`noise_qd`, m/s or rad/s) and forces/torques (`noise_u`, N or N m) are
//!   optional too. Masses, `I2` and `g` must be positive, friction and noise
//!   not negative. Other keys, repeated keys and a second `# truth` line are
//!   errors; an error names the column of the offending pair.

use std::fmt;

/// Time between two samples: the robot was logged at 500 Hz.
pub const SAMPLE_PERIOD: f64 = 1.0 / 500.0;

/// Names of the twelve rows, in file order.
pub const ROW_NAMES: [&str; 12] = [
    "q1", "q2", "q3", "qd1", "qd2", "qd3", "qdd1", "qdd2", "qdd3", "u1", "u2", "u3",
];

/// The Spinbot's physical constants: point masses and gravity.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SpinbotParameters {
    /// Point mass at the second joint, kg.
    pub m1: f64,
    /// Point mass at the end effector E, kg.
    pub m2: f64,
    /// Gravitational acceleration along the linear axis q1, m/s².
    pub g: f64,
}

/// The largest magnitude a logged value may have for the models to compute with it.
///
/// The models' features multiply up to three values (`q3² q̈2`) and least
/// squares sums the squares of features and forces: (10⁵⁰)⁶ = 10³⁰⁰, times
/// the 3n equations of millions of samples, stays below f64's 1.8 × 10³⁰⁸.
/// No physical Spinbot signal in SI units comes near it.
pub const MAX_MAGNITUDE: f64 = 1e50;

/// A logged value beyond [`MAX_MAGNITUDE`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{row} = {value:e} at sample {sample} is too large to compute with: the models multiply \
     up to three values and square the products, so every value must stay within \
     ±{MAX_MAGNITUDE:e}"
)]
pub struct TooLarge {
    /// The row's name ([`ROW_NAMES`]).
    pub row: &'static str,
    /// The sample, counted from 1 (the value's column in its row).
    pub sample: usize,
    /// The value.
    pub value: f64,
}

/// Ground truth a simulated data file declares in its `# truth` header.
///
/// The effects beyond the homework's model (`inertia2`, `viscous`, `coulomb`)
/// are `None` when the file does not declare them: the robot has no such
/// effect (files written before these keys existed declare none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// The constants the data were simulated with.
    pub parameters: SpinbotParameters,
    /// Rotational inertia about joint 2 that does not move with q3 (the
    /// link's own, the motor's), kg m² (key `I2`).
    pub inertia2: Option<f64>,
    /// Viscous friction coefficient per joint, N s/m, N m s/rad, N s/m
    /// (keys `b1`, `b2`, `b3`).
    pub viscous: [Option<f64>; 3],
    /// Coulomb friction force/torque per joint, N, N m, N (keys `fc1`, `fc2`, `fc3`).
    pub coulomb: [Option<f64>; 3],
    /// Standard deviation of the noise on logged positions, m or rad.
    pub noise_q: Option<f64>,
    /// Standard deviation of the noise on logged velocities, m/s or rad/s.
    pub noise_qd: Option<f64>,
    /// Standard deviation of the noise on logged forces/torques, N or N m.
    pub noise_u: Option<f64>,
}

/// What a `# truth` value must satisfy.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Bound {
    /// Strictly positive: masses, an inertia, gravity.
    Positive,
    /// Zero or positive: friction coefficients, noise levels.
    NonNegative,
}

/// Number of `# truth` keys.
const TRUTH_KEY_COUNT: usize = 13;

/// The `# truth` keys in header order, what each is (for error messages) and its bound.
const TRUTH_KEYS: [(&str, &str, Bound); TRUTH_KEY_COUNT] = [
    ("m1", "a mass", Bound::Positive),
    ("m2", "a mass", Bound::Positive),
    ("g", "gravity", Bound::Positive),
    ("I2", "an inertia", Bound::Positive),
    ("b1", "a friction coefficient", Bound::NonNegative),
    ("b2", "a friction coefficient", Bound::NonNegative),
    ("b3", "a friction coefficient", Bound::NonNegative),
    ("fc1", "a friction force", Bound::NonNegative),
    ("fc2", "a friction torque", Bound::NonNegative),
    ("fc3", "a friction force", Bound::NonNegative),
    ("noise_q", "a noise level", Bound::NonNegative),
    ("noise_qd", "a noise level", Bound::NonNegative),
    ("noise_u", "a noise level", Bound::NonNegative),
];

impl Truth {
    /// The constants only, no effect beyond the homework's model, no noise declared.
    pub fn of(parameters: SpinbotParameters) -> Self {
        Self {
            parameters,
            inertia2: None,
            viscous: [None; 3],
            coulomb: [None; 3],
            noise_q: None,
            noise_qd: None,
            noise_u: None,
        }
    }

    /// The value of a `# truth` key (`m1`, `I2`, `fc3`, …); `None` when the
    /// file does not declare it or the key does not exist.
    pub fn value(&self, key: &str) -> Option<f64> {
        let slot = TRUTH_KEYS.iter().position(|k| k.0 == key)?;
        self.values()[slot]
    }

    /// The first value no robot can have (the bounds [`SpinbotData::parse`]
    /// checks), as `key=value: reason`; `None` when every value is physical.
    pub fn problem(&self) -> Option<String> {
        self.values().iter().enumerate().find_map(|(slot, value)| {
            let value = (*value)?;
            out_of_bounds(slot, value).map(|why| format!("{}={value}: {why}", TRUTH_KEYS[slot].0))
        })
    }

    /// The values in [`TRUTH_KEYS`] order.
    fn values(&self) -> [Option<f64>; TRUTH_KEY_COUNT] {
        let p = &self.parameters;
        let [b1, b2, b3] = self.viscous;
        let [c1, c2, c3] = self.coulomb;
        [
            Some(p.m1),
            Some(p.m2),
            Some(p.g),
            self.inertia2,
            b1,
            b2,
            b3,
            c1,
            c2,
            c3,
            self.noise_q,
            self.noise_qd,
            self.noise_u,
        ]
    }

    /// The `# truth …` header line (without newline) that [`SpinbotData::parse`] reads back.
    pub fn header_line(&self) -> String {
        let mut line = "# truth".to_owned();
        for ((key, _, _), value) in TRUTH_KEYS.iter().zip(self.values()) {
            if let Some(v) = value {
                line.push_str(&format!(" {key}={v}"));
            }
        }
        line
    }
}

/// The logged samples of the Spinbot: sample `k` was taken at `t = k / 500 s`.
///
/// Every series has the same length, at least one sample, and only finite
/// values (the constructors check this).
#[derive(Debug, Clone, PartialEq)]
pub struct SpinbotData {
    q: [Vec<f64>; 3],
    qd: [Vec<f64>; 3],
    qdd: [Vec<f64>; 3],
    u: [Vec<f64>; 3],
    truth: Option<Truth>,
}

/// Why a text is not a Spinbot data file, and where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}:{line}:{column}: {kind}")]
pub struct DataError {
    /// The file name the text was read from, as the caller named it.
    pub file: String,
    /// Line of the problem, counted from 1.
    pub line: usize,
    /// Column (in characters) of the problem, counted from 1.
    pub column: usize,
    /// What is wrong.
    pub kind: DataErrorKind,
}

/// The problems [`SpinbotData::parse`] recognizes.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DataErrorKind {
    /// The bytes are not UTF-8; `byte` is the first that is not.
    #[error("byte 0x{byte:02X} is not UTF-8: the file must be UTF-8 (or ASCII) text")]
    InvalidUtf8 {
        /// The offending byte.
        byte: u8,
    },
    /// No data rows at all: `lines` lines, every one blank or a comment.
    #[error(fmt = no_data)]
    Empty {
        /// Lines in the text.
        lines: usize,
        /// How many of them are comments.
        comments: usize,
    },
    /// The file holds `found` data rows instead of 12.
    #[error("expected 12 rows (q1..q3, qd1..qd3, qdd1..qdd3, u1..u3), found {found}")]
    WrongRowCount { found: usize },
    /// Data row `row` (0-based) has `found` values, but the first row has `expected`.
    #[error(
        "row {} ({}) has {found} values, expected {expected} as in row 1 (q1)",
        row + 1,
        ROW_NAMES[*row]
    )]
    RaggedRow {
        row: usize,
        found: usize,
        expected: usize,
    },
    /// A `#` after values on a data line: comments take lines of their own.
    #[error(
        "`#` after values: a comment must be a line of its own (a line whose first \
         non-blank character is `#`)"
    )]
    CommentAfterValues,
    /// A token that is not a number.
    #[error(fmt = not_a_number)]
    NotANumber { token: String },
    /// A number that is NaN or infinite (or overflows to infinity).
    #[error(fmt = not_finite)]
    NotFinite { token: String },
    /// A `# truth` header that does not follow the format.
    #[error("bad `# truth` header: {reason}")]
    BadTruthHeader { reason: String },
    /// Series of different lengths handed to [`SpinbotData::new`] (`row` 0-based).
    #[error(
        "series {} ({}) has {found} samples, expected {expected} as q1",
        row + 1,
        ROW_NAMES[*row]
    )]
    LengthMismatch {
        row: usize,
        found: usize,
        expected: usize,
    },
}

/// The message of [`DataErrorKind::Empty`]: a file without lines is empty.
fn no_data(lines: &usize, comments: &usize, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    if *lines == 0 {
        write!(f, "no data: the file is empty")
    } else {
        write!(
            f,
            "no data: the file's {lines} line(s) are all blank or comments ({comments} \
             comment line(s))"
        )
    }
}

/// The message of [`DataErrorKind::NotANumber`].
fn not_a_number(token: &str, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    let (quoted, note) = quote_token(token);
    write!(f, "{quoted} is not a number{note}")
}

/// The message of [`DataErrorKind::NotFinite`].
fn not_finite(token: &str, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    let (quoted, note) = quote_token(token);
    write!(
        f,
        "{quoted} is NaN or infinite; every value must be finite{note}"
    )
}

impl SpinbotData {
    /// Samples from series held in memory (our simulator's output).
    ///
    /// Each array holds the three joints' series; all twelve must have the
    /// same, non-zero length and finite values. Errors carry the file name
    /// `<memory>`, line 1 and column 1 + the series' index of the bad value.
    pub fn new(
        q: [Vec<f64>; 3],
        qd: [Vec<f64>; 3],
        qdd: [Vec<f64>; 3],
        u: [Vec<f64>; 3],
        truth: Option<Truth>,
    ) -> Result<Self, DataError> {
        let error = |column: usize, kind| DataError {
            file: "<memory>".to_owned(),
            line: 1,
            column,
            kind,
        };
        let data = Self {
            q,
            qd,
            qdd,
            u,
            truth,
        };
        let expected = data.q[0].len();
        if expected == 0 {
            let kind = DataErrorKind::Empty {
                lines: 0,
                comments: 0,
            };
            return Err(error(1, kind));
        }
        for (row, series) in data.rows().enumerate() {
            if series.len() != expected {
                let kind = DataErrorKind::LengthMismatch {
                    row,
                    found: series.len(),
                    expected,
                };
                return Err(error(1, kind));
            }
            if let Some(k) = series.iter().position(|v| !v.is_finite()) {
                let token = series[k].to_string();
                return Err(error(k + 1, DataErrorKind::NotFinite { token }));
            }
        }
        Ok(data)
    }

    /// Parses the bytes of a data file: [`parse`](Self::parse) after checking
    /// that they are UTF-8 (an error names the line and column of the first
    /// byte that is not).
    pub fn parse_bytes(bytes: &[u8], file: &str) -> Result<Self, DataError> {
        match std::str::from_utf8(bytes) {
            Ok(text) => Self::parse(text, file),
            Err(e) => {
                let valid =
                    std::str::from_utf8(&bytes[..e.valid_up_to()]).expect("valid up to here");
                let starts = line_starts(valid);
                let last = *starts.last().expect("one line at least");
                Err(DataError {
                    file: file.to_owned(),
                    line: starts.len(),
                    column: valid[last..].chars().count() + 1,
                    kind: DataErrorKind::InvalidUtf8 {
                        byte: bytes[e.valid_up_to()],
                    },
                })
            }
        }
    }

    /// Parses the 12-row text format described in the [module docs](self).
    ///
    /// `file` only names the text in error messages.
    pub fn parse(text: &str, file: &str) -> Result<Self, DataError> {
        let error = |line: usize, column: usize, kind| DataError {
            file: file.to_owned(),
            line,
            column,
            kind,
        };
        let mut rows: Vec<Vec<f64>> = Vec::with_capacity(12);
        let mut truth = None;
        let mut line_count = 0;
        let mut comments = 0;
        for (index, line) in lines(text).enumerate() {
            let line_no = index + 1;
            line_count = line_no;
            let trimmed = line.trim_start_matches(is_separator);
            if trimmed.is_empty() {
                continue;
            }
            if let Some(comment) = trimmed.strip_prefix('#') {
                comments += 1;
                if let Some(pairs) = truth_pairs(comment) {
                    let column = char_column(line, trimmed);
                    if truth.is_some() {
                        let reason = "a second `# truth` line".to_owned();
                        return Err(error(
                            line_no,
                            column,
                            DataErrorKind::BadTruthHeader { reason },
                        ));
                    }
                    let parsed = parse_truth(pairs).map_err(|(at, reason)| {
                        let column = at.map_or(column, |c| char_column(line, pairs) + c - 1);
                        error(line_no, column, DataErrorKind::BadTruthHeader { reason })
                    })?;
                    truth = Some(parsed);
                }
                continue;
            }
            let row = rows.len();
            let tokens = tokens(line);
            if let Some(comment) = tokens.iter().find(|t| t.text.starts_with('#')) {
                return Err(error(
                    line_no,
                    comment.column,
                    DataErrorKind::CommentAfterValues,
                ));
            }
            if row == 12 {
                // A line that is not numbers (stray NUL bytes, text) is named
                // for what it holds, not counted as a thirteenth row.
                if let Some(token) = tokens.first() {
                    parse_number(token.text).map_err(|kind| error(line_no, token.column, kind))?;
                }
                let column = char_column(line, trimmed);
                return Err(error(
                    line_no,
                    column,
                    DataErrorKind::WrongRowCount {
                        found: 13 + count_rows_after(text, index),
                    },
                ));
            }
            let mut values = Vec::with_capacity(rows.first().map_or(100, Vec::len));
            let expected = rows.first().map(Vec::len);
            for token in &tokens {
                if expected == Some(values.len()) {
                    let kind = DataErrorKind::RaggedRow {
                        row,
                        found: tokens.len(),
                        expected: values.len(),
                    };
                    return Err(error(line_no, token.column, kind));
                }
                let value =
                    parse_number(token.text).map_err(|kind| error(line_no, token.column, kind))?;
                values.push(value);
            }
            if let Some(expected) = expected
                && values.len() != expected
            {
                let column = line.chars().count() + 1;
                let kind = DataErrorKind::RaggedRow {
                    row,
                    found: values.len(),
                    expected,
                };
                return Err(error(line_no, column, kind));
            }
            rows.push(values);
        }
        match rows.len() {
            0 => Err(error(
                line_count.max(1),
                1,
                DataErrorKind::Empty {
                    lines: line_count,
                    comments,
                },
            )),
            12 => {
                let mut rows = rows.into_iter();
                let mut next3 = || std::array::from_fn(|_| rows.next().unwrap_or_default());
                let (q, qd, qdd, u) = (next3(), next3(), next3(), next3());
                Ok(Self {
                    q,
                    qd,
                    qdd,
                    u,
                    truth,
                })
            }
            found => Err(error(
                line_count + 1,
                1,
                DataErrorKind::WrongRowCount { found },
            )),
        }
    }

    /// The text format [`parse`](Self::parse) reads: optional header
    /// comments (`comments`, each written after `# `), the `# truth` line
    /// when known, then the twelve rows with 17 significant digits in
    /// C-style scientific notation (`" %24.16e"`), so parsing gives back the
    /// same numbers.
    pub fn to_text(&self, comments: &[&str]) -> String {
        let mut text = String::new();
        for comment in comments {
            text.push_str("# ");
            text.push_str(comment);
            text.push('\n');
        }
        if let Some(truth) = &self.truth {
            text.push_str(&truth.header_line());
            text.push('\n');
        }
        for series in self.rows() {
            for &value in series {
                text.push_str(&format!(" {:>24}", c_scientific(value)));
            }
            text.push('\n');
        }
        text
    }

    /// Number of samples n.
    pub fn len(&self) -> usize {
        self.q[0].len()
    }

    /// Always false: parsing rejects a file without samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Sample times `t_k = k / 500` s.
    pub fn time(&self) -> Vec<f64> {
        (0..self.len()).map(|k| k as f64 * SAMPLE_PERIOD).collect()
    }

    /// Joint positions q1 (m), q2 (rad), q3 (m).
    pub fn q(&self) -> &[Vec<f64>; 3] {
        &self.q
    }

    /// Joint velocities.
    pub fn qd(&self) -> &[Vec<f64>; 3] {
        &self.qd
    }

    /// Joint accelerations.
    pub fn qdd(&self) -> &[Vec<f64>; 3] {
        &self.qdd
    }

    /// Forces and torque u1 (N), u2 (N m), u3 (N).
    pub fn u(&self) -> &[Vec<f64>; 3] {
        &self.u
    }

    /// The ground truth of the `# truth` header, if the file has one.
    pub fn truth(&self) -> Option<&Truth> {
        self.truth.as_ref()
    }

    /// The first value, in file order, whose magnitude exceeds [`MAX_MAGNITUDE`].
    pub fn check_magnitudes(&self) -> Result<(), TooLarge> {
        for (series, row) in self.rows().zip(ROW_NAMES) {
            if let Some(k) = series.iter().position(|v| v.abs() > MAX_MAGNITUDE) {
                return Err(TooLarge {
                    row,
                    sample: k + 1,
                    value: series[k],
                });
            }
        }
        Ok(())
    }

    /// The twelve series in file order.
    fn rows(&self) -> impl Iterator<Item = &Vec<f64>> {
        self.q
            .iter()
            .chain(&self.qd)
            .chain(&self.qdd)
            .chain(&self.u)
    }
}

/// A whitespace-separated token and its 1-based character column.
struct Token<'a> {
    text: &'a str,
    column: usize,
}

/// Values are separated by ASCII whitespace only (see the module docs).
fn is_separator(c: char) -> bool {
    c.is_ascii_whitespace()
}

/// The lines of `text`, each ended by LF, CR LF or a lone CR (not included).
fn lines(text: &str) -> impl Iterator<Item = &str> {
    let mut rest = Some(text);
    std::iter::from_fn(move || {
        let current = rest?;
        match current.find(['\n', '\r']) {
            Some(i) => {
                let after = if current[i..].starts_with("\r\n") {
                    i + 2
                } else {
                    i + 1
                };
                rest = Some(&current[after..]);
                Some(&current[..i])
            }
            None => {
                rest = None;
                (!current.is_empty()).then_some(current)
            }
        }
    })
}

/// Byte offsets where the lines of `text` start (as [`lines`] splits them):
/// always at least one.
fn line_starts(text: &str) -> Vec<usize> {
    let mut starts = vec![0];
    let bytes = text.as_bytes();
    for (i, &b) in bytes.iter().enumerate() {
        let ends_line = b == b'\n' || (b == b'\r' && bytes.get(i + 1) != Some(&b'\n'));
        if ends_line {
            starts.push(i + 1);
        }
    }
    starts
}

/// Tokens longer than this many characters are shown cut in messages.
pub const TOKEN_SHOWN: usize = 40;

/// A token as an error message shows it: in backticks, cut after
/// [`TOKEN_SHOWN`] characters (with its length), every invisible character
/// written as `[U+XXXX]`; and a note naming those characters (empty if none).
fn quote_token(token: &str) -> (String, String) {
    let count = token.chars().count();
    let mut shown = String::new();
    let mut named: Vec<char> = Vec::new();
    for c in token.chars().take(TOKEN_SHOWN) {
        if invisible(c) {
            shown.push_str(&format!("[U+{:04X}]", c as u32));
            if !named.contains(&c) {
                named.push(c);
            }
        } else {
            shown.push(c);
        }
    }
    let quoted = if count > TOKEN_SHOWN {
        format!("`{shown}…` ({count} characters, the first {TOKEN_SHOWN} shown)")
    } else {
        format!("`{shown}`")
    };
    let note = if named.is_empty() {
        String::new()
    } else {
        let names: Vec<String> = named
            .iter()
            .map(|&c| format!("U+{:04X} is {}", c as u32, character_name(c)))
            .collect();
        format!("; it holds invisible characters: {}", names.join("; "))
    };
    (quoted, note)
}

/// [`quote_token`] with its note, for messages that end with the token.
fn quoted(token: &str) -> String {
    let (quoted, note) = quote_token(token);
    quoted + &note
}

/// A character a reader cannot see in a message: controls, non-ASCII
/// spaces and format characters such as the byte order mark.
fn invisible(c: char) -> bool {
    c.is_control()
        || (c.is_whitespace() && !c.is_ascii())
        || matches!(c, '\u{200B}'..='\u{200F}' | '\u{2060}'..='\u{2064}' | '\u{FEFF}' | '\u{00AD}')
}

/// The name of an invisible character, with a hint where one helps.
fn character_name(c: char) -> &'static str {
    match c {
        '\u{0}' => "NUL, a zero byte",
        '\t' => "a tab",
        '\r' => "a carriage return (CR)",
        '\u{A0}' => "a no-break space (copied from a web page or word processor?)",
        '\u{AD}' => "a soft hyphen",
        '\u{200B}' => "a zero-width space",
        '\u{FEFF}' => "a byte order mark (BOM): save the file as UTF-8 without BOM",
        c if c.is_control() => "a control character",
        c if c.is_whitespace() => "a non-ASCII space",
        _ => "an invisible formatting character",
    }
}

fn tokens(line: &str) -> Vec<Token<'_>> {
    let mut out = Vec::new();
    let mut open: Option<(usize, usize)> = None; // (byte offset, column) of the current token
    for (index, (byte, c)) in line.char_indices().enumerate() {
        match (is_separator(c), open) {
            (false, None) => open = Some((byte, index + 1)),
            (true, Some((start, column))) => {
                out.push(Token {
                    text: &line[start..byte],
                    column,
                });
                open = None;
            }
            _ => {}
        }
    }
    if let Some((start, column)) = open {
        out.push(Token {
            text: &line[start..],
            column,
        });
    }
    out
}

/// 1-based character column where `suffix` (a suffix of `line`) starts.
fn char_column(line: &str, suffix: &str) -> usize {
    line[..line.len() - suffix.len()].chars().count() + 1
}

/// Number of data rows after line `index` (for the row-count message).
fn count_rows_after(text: &str, index: usize) -> usize {
    lines(text)
        .skip(index + 1)
        .filter(|l| {
            let t = l.trim_start_matches(is_separator);
            !t.is_empty() && !t.starts_with('#')
        })
        .count()
}

/// Parses a number in C or Fortran notation, rejecting NaN and infinity.
fn parse_number(token: &str) -> Result<f64, DataErrorKind> {
    let not_a_number = || DataErrorKind::NotANumber {
        token: token.to_owned(),
    };
    // Rust accepts "inf", "NaN", "infinity": only digits, sign, point and
    // exponent letters may form a number here.
    if !token
        .chars()
        .all(|c| c.is_ascii_digit() || matches!(c, '+' | '-' | '.' | 'e' | 'E' | 'd' | 'D'))
    {
        let lower = token.trim_start_matches(['+', '-']).to_ascii_lowercase();
        if matches!(lower.as_str(), "nan" | "inf" | "infinity") {
            return Err(DataErrorKind::NotFinite {
                token: token.to_owned(),
            });
        }
        return Err(not_a_number());
    }
    let normalized = fortran_to_c(token);
    let value: f64 = normalized.parse().map_err(|_| not_a_number())?;
    if value.is_finite() {
        Ok(value)
    } else {
        Err(DataErrorKind::NotFinite {
            token: token.to_owned(),
        })
    }
}

/// `1.5D-03` → `1.5e-03`; `1.5-103` (Fortran's three-digit exponent without
/// letter, only after a mantissa with a point) → `1.5e-103`.
fn fortran_to_c(token: &str) -> String {
    let s = token.replace(['d', 'D'], "e");
    if s.contains(['e', 'E']) || !s.contains('.') {
        return s;
    }
    match s[1..].rfind(['+', '-']) {
        Some(i) => format!("{}e{}", &s[..=i], &s[i + 1..]),
        None => s,
    }
}

/// `%.16e` as C prints it: two-digit exponent at least, with sign.
fn c_scientific(value: f64) -> String {
    let rust = format!("{value:.16e}");
    match rust.split_once('e') {
        Some((mantissa, exponent)) => {
            let (sign, digits) = match exponent.strip_prefix('-') {
                Some(d) => ('-', d),
                None => ('+', exponent),
            };
            format!("{mantissa}e{sign}{digits:0>2}")
        }
        None => rust,
    }
}

/// The `key=value` part of a comment if it is a `# truth` line.
fn truth_pairs(comment: &str) -> Option<&str> {
    let rest = comment.trim_start().strip_prefix("truth")?;
    (rest.is_empty() || rest.starts_with(char::is_whitespace)).then_some(rest)
}

/// Why `value` cannot be that of the key in `slot` of [`TRUTH_KEYS`], if it cannot.
fn out_of_bounds(slot: usize, value: f64) -> Option<String> {
    let (key, what, bound) = TRUTH_KEYS[slot];
    match bound {
        Bound::Positive if value.is_nan() || value <= 0.0 => {
            Some(format!("{key} is {what} and must be positive"))
        }
        Bound::NonNegative if value.is_nan() || value < 0.0 => {
            Some(format!("{key} is {what} and cannot be negative"))
        }
        _ => None,
    }
}

/// Parses the `key=value` pairs of a `# truth` line. An error carries the
/// 1-based column within `pairs` of the offending pair (`None`: the line as a
/// whole, e.g. a missing key) and the reason.
fn parse_truth(pairs: &str) -> Result<Truth, (Option<usize>, String)> {
    let mut values = [None; TRUTH_KEY_COUNT];
    for token in tokens(pairs) {
        let pair = token.text;
        let at = |reason: String| (Some(token.column), reason);
        let (key, value) = pair
            .split_once('=')
            .ok_or_else(|| at(format!("{} is not key=value", quoted(pair))))?;
        let known = || {
            let names: Vec<&str> = TRUTH_KEYS.iter().map(|k| k.0).collect();
            names.join(", ")
        };
        let slot = TRUTH_KEYS
            .iter()
            .position(|k| k.0 == key)
            .ok_or_else(|| at(format!("unknown key {} (known: {})", quoted(key), known())))?;
        if values[slot].is_some() {
            return Err(at(format!("{} given twice", quoted(key))));
        }
        let number = parse_number(value).map_err(|e| at(format!("{key}: {e}")))?;
        if let Some(problem) = out_of_bounds(slot, number) {
            return Err(at(format!("{}: {problem}", quoted(pair))));
        }
        values[slot] = Some(number);
    }
    let required = |slot: usize| {
        values[slot].ok_or_else(|| (None, format!("`{}` is missing", TRUTH_KEYS[slot].0)))
    };
    Ok(Truth {
        parameters: SpinbotParameters {
            m1: required(0)?,
            m2: required(1)?,
            g: required(2)?,
        },
        inertia2: values[3],
        viscous: [values[4], values[5], values[6]],
        coulomb: [values[7], values[8], values[9]],
        noise_q: values[10],
        noise_qd: values[11],
        noise_u: values[12],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matrix(n: usize) -> String {
        (0..12)
            .map(|r| {
                (0..n)
                    .map(|k| format!("{}.5e-1", r + k))
                    .collect::<Vec<_>>()
                    .join("  ")
                    + "\n"
            })
            .collect()
    }

    #[test]
    fn parses_rows_in_order() {
        let data = SpinbotData::parse(&matrix(3), "m.txt").unwrap();
        assert_eq!(data.len(), 3);
        assert_eq!(data.q()[0], vec![0.05, 0.15, 0.25]);
        assert_eq!(data.qd()[1][2], 0.65);
        assert_eq!(data.u()[2][0], 1.15);
        assert!(data.truth().is_none());
        assert_eq!(data.time()[2], 0.004);
    }

    #[test]
    fn fortran_and_c_notation() {
        assert_eq!(parse_number("1.5D-03"), Ok(1.5e-3));
        assert_eq!(parse_number("-1.5d+02"), Ok(-150.0));
        assert_eq!(parse_number("1.5-103"), Ok(1.5e-103));
        assert_eq!(parse_number("-2.5+100"), Ok(-2.5e100));
        assert_eq!(parse_number("7"), Ok(7.0));
        assert!(matches!(
            parse_number("1-2"),
            Err(DataErrorKind::NotANumber { .. })
        ));
        assert!(matches!(
            parse_number("1e999"),
            Err(DataErrorKind::NotFinite { .. })
        ));
        assert!(matches!(
            parse_number("-inf"),
            Err(DataErrorKind::NotFinite { .. })
        ));
        assert!(matches!(
            parse_number("x1"),
            Err(DataErrorKind::NotANumber { .. })
        ));
    }

    #[test]
    fn text_round_trip_is_exact() {
        let truth = Truth {
            inertia2: Some(0.25),
            coulomb: [None, Some(0.5), None],
            noise_q: Some(1e-5),
            noise_u: Some(0.05),
            ..Truth::of(SpinbotParameters {
                m1: 2.0,
                m2: 0.75,
                g: 9.81,
            })
        };
        let s = |x: f64| vec![x, -x / 3.0, x * 1e-7, f64::MIN_POSITIVE];
        let data = SpinbotData::new(
            [s(1.0), s(2.0), s(3.0)],
            [s(4.0), s(5.0), s(6.0)],
            [s(7.0), s(8.0), s(9.0)],
            [s(10.0), s(11.0), s(1e300)],
            Some(truth),
        )
        .unwrap();
        let text = data.to_text(&["made by a test"]);
        assert!(text.starts_with(
            "# made by a test\n# truth m1=2 m2=0.75 g=9.81 I2=0.25 fc2=0.5 noise_q=0.00001 \
             noise_u=0.05\n"
        ));
        assert_eq!(SpinbotData::parse(&text, "t").unwrap(), data);
    }

    #[test]
    fn truth_values_out_of_range_name_file_line_column_and_key() {
        let body = matrix(2);
        let error = |header: &str| {
            SpinbotData::parse(&format!("{header}\n{body}"), "t.txt")
                .unwrap_err()
                .to_string()
        };
        let cases = [
            (
                "# truth m1=-0.5 m2=1 g=9.81",
                9,
                "`m1=-0.5`: m1 is a mass and must be positive",
            ),
            (
                "# truth m1=1 m2=0 g=9.81",
                14,
                "`m2=0`: m2 is a mass and must be positive",
            ),
            (
                "# truth m1=1 m2=1 g=-9.81",
                19,
                "`g=-9.81`: g is gravity and must be positive",
            ),
            (
                "# truth m1=1 m2=1 g=9.81 I2=0",
                26,
                "`I2=0`: I2 is an inertia and must be positive",
            ),
            (
                "# truth m1=1 m2=1 g=9.81 b2=-1e-3",
                26,
                "`b2=-1e-3`: b2 is a friction coefficient and cannot be negative",
            ),
            (
                "# truth m1=1 m2=1 g=9.81  fc3=-2",
                27,
                "`fc3=-2`: fc3 is a friction force and cannot be negative",
            ),
            (
                "# truth m1=1 m2=1 g=9.81 noise_u=-0.1",
                26,
                "`noise_u=-0.1`: noise_u is a noise level and cannot be negative",
            ),
        ];
        for (header, column, reason) in cases {
            assert_eq!(
                error(header),
                format!("t.txt:1:{column}: bad `# truth` header: {reason}"),
                "{header}"
            );
        }
        // Zero friction and zero noise are allowed; absent effects stay None.
        let text = format!("# truth m1=1 m2=1 g=9.81 b1=0 fc2=0 noise_q=0\n{body}");
        let truth = *SpinbotData::parse(&text, "t.txt").unwrap().truth().unwrap();
        assert_eq!(truth.viscous, [Some(0.0), None, None]);
        assert_eq!(truth.coulomb, [None, Some(0.0), None]);
        assert_eq!((truth.inertia2, truth.noise_q), (None, Some(0.0)));
        assert_eq!((truth.value("fc2"), truth.value("I2")), (Some(0.0), None));
        assert_eq!((truth.value("m2"), truth.value("mass")), (Some(1.0), None));
        assert_eq!(truth.problem(), None);
        let negative = Truth {
            coulomb: [None, None, Some(-1.5)],
            ..truth
        };
        assert_eq!(
            negative.problem().as_deref(),
            Some("fc3=-1.5: fc3 is a friction force and cannot be negative")
        );
    }

    #[test]
    fn truth_lines_without_the_new_keys_still_parse() {
        // The header of the files written before the effects existed.
        let header = "# truth m1=2 m2=1 g=9.81 noise_q=0.0001 noise_qd=0.001 noise_u=0.1";
        let text = format!("{header}\n{}", matrix(2));
        let truth = *SpinbotData::parse(&text, "old.txt")
            .unwrap()
            .truth()
            .unwrap();
        assert_eq!(
            truth,
            Truth {
                noise_q: Some(1e-4),
                noise_qd: Some(1e-3),
                noise_u: Some(0.1),
                ..Truth::of(SpinbotParameters {
                    m1: 2.0,
                    m2: 1.0,
                    g: 9.81
                })
            }
        );
        assert_eq!(truth.header_line(), header);
    }

    #[test]
    fn c_scientific_matches_printf() {
        assert_eq!(c_scientific(0.0095172117), "9.5172117000000001e-03");
        assert_eq!(c_scientific(-1.5e100), "-1.4999999999999999e+100");
        assert_eq!(c_scientific(0.0), "0.0000000000000000e+00");
    }

    fn error(text: &str) -> String {
        SpinbotData::parse(text, "m.txt").unwrap_err().to_string()
    }

    #[test]
    fn lone_carriage_returns_end_lines() {
        let crlf = matrix(2).replace('\n', "\r\n");
        let cr = format!("# an old Mac file\r{}", matrix(2).replace('\n', "\r"));
        let lf = SpinbotData::parse(&matrix(2), "m.txt").unwrap();
        assert_eq!(SpinbotData::parse(&crlf, "m.txt").unwrap(), lf);
        assert_eq!(SpinbotData::parse(&cr, "m.txt").unwrap(), lf);
        assert_eq!(
            error("\r\r\r"),
            "m.txt:3:1: no data: the file's 3 line(s) are all blank or comments (0 comment line(s))"
        );
        let bad = format!("{}x 1\r", matrix(2).replace('\n', "\r"));
        assert!(error(&bad).starts_with("m.txt:13:1: "), "{}", error(&bad));
    }

    #[test]
    fn invalid_utf8_names_line_and_column_of_the_first_bad_byte() {
        let mut bytes = b"# caf\xc3\xa9\n1 2\n3 4".to_vec();
        bytes.extend_from_slice(b"\xff5\n");
        let e = SpinbotData::parse_bytes(&bytes, "m.txt").unwrap_err();
        assert_eq!(
            e.to_string(),
            "m.txt:3:4: byte 0xFF is not UTF-8: the file must be UTF-8 (or ASCII) text"
        );
        let latin1 = b"# caf\xe9\n";
        let e = SpinbotData::parse_bytes(latin1, "m.txt").unwrap_err();
        assert_eq!((e.line, e.column), (1, 6));
        assert_eq!(
            SpinbotData::parse_bytes(matrix(1).as_bytes(), "m.txt").unwrap(),
            SpinbotData::parse(&matrix(1), "m.txt").unwrap()
        );
    }

    #[test]
    fn invisible_characters_are_named_and_long_tokens_cut() {
        let with_first = |token: &str| {
            let mut text = matrix(2);
            text.replace_range(0..text.find(' ').unwrap(), token);
            error(&text)
        };
        for (token, shown, name) in [
            (
                "\u{feff}0.5e-1",
                "`[U+FEFF]0.5e-1`",
                "U+FEFF is a byte order mark",
            ),
            ("0.5\u{0}", "`0.5[U+0000]`", "U+0000 is NUL"),
            ("0.5\u{a0}1", "`0.5[U+00A0]1`", "U+00A0 is a no-break space"),
            (
                "0.5\u{200b}",
                "`0.5[U+200B]`",
                "U+200B is a zero-width space",
            ),
        ] {
            let e = with_first(token);
            assert!(
                e.starts_with(&format!("m.txt:1:1: {shown} is not a number")) && e.contains(name),
                "{e}"
            );
        }
        let long = "9".repeat(100_000) + "x";
        let e = with_first(&long);
        assert!(e.len() < 200, "{e}");
        assert!(
            e.contains(&format!(
                "`{}…` (100001 characters",
                "9".repeat(TOKEN_SHOWN)
            )),
            "{e}"
        );
    }

    #[test]
    fn values_too_large_to_compute_with_are_named() {
        let mut lines: Vec<String> = matrix(3).lines().map(str::to_string).collect();
        lines[11] = "1 2 -3e300".to_string();
        let text = lines.join("\n");
        let data = SpinbotData::parse(&text, "m.txt").unwrap();
        assert_eq!(
            data.check_magnitudes().unwrap_err().to_string(),
            "u3 = -3e300 at sample 3 is too large to compute with: the models multiply up to \
             three values and square the products, so every value must stay within ±1e50"
        );
        assert!(
            SpinbotData::parse(&matrix(3), "m.txt")
                .unwrap()
                .check_magnitudes()
                .is_ok()
        );
    }

    #[test]
    fn new_rejects_inconsistent_series() {
        let e = SpinbotData::new(
            [vec![1.0], vec![1.0], vec![1.0]],
            [vec![1.0], vec![1.0, 2.0], vec![1.0]],
            [vec![1.0], vec![1.0], vec![1.0]],
            [vec![1.0], vec![1.0], vec![1.0]],
            None,
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "<memory>:1:1: series 5 (qd2) has 2 samples, expected 1 as q1"
        );
    }
}

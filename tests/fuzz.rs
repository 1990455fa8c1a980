//! Fuzz tests: the data parser on arbitrary text and bytes, and the
//! Spinbot pipeline (model learning, model comparison, forward model) on
//! random data of the right shape. Neither may panic or hang: every input
//! gives a result or an error, within a time limit. The case counts are
//! fixed (see [`PARSER_CASES`], [`PIPELINE_CASES`]), so each test runs in
//! seconds, in CI as anywhere.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use rlbook::spinbot::comparison::{evaluate, forward_model};
use rlbook::spinbot::data::{ROW_NAMES, SpinbotData};
use rlbook::spinbot::learning::homework;
use std::sync::mpsc;
use std::time::Duration;

/// Random texts and byte strings given to the parser, per test.
const PARSER_CASES: u32 = 1000;
/// Random data sets given to the pipeline.
const PIPELINE_CASES: u32 = 256;
/// Longest one case may take before it counts as a hang (the slowest,
/// the Gaussian process's search on 60 samples, takes well under a second).
const CASE_LIMIT: Duration = Duration::from_secs(30);

/// The generator's seed: the same cases on every run, so that CI is
/// reproducible (change it to explore other cases).
const SEED: u64 = 2017;

fn config(cases: u32) -> Config {
    Config {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(SEED),
        ..Config::default()
    }
}

/// Runs `f` on another thread and fails if it does not finish in [`CASE_LIMIT`].
/// A panic in `f` fails the case as well, with its message.
fn within<T: Send + 'static>(what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (send, receive) = mpsc::channel();
    let worker = std::thread::spawn(move || {
        let _ = send.send(f());
    });
    match receive.recv_timeout(CASE_LIMIT) {
        Ok(value) => value,
        Err(mpsc::RecvTimeoutError::Disconnected) => match worker.join() {
            Err(payload) => std::panic::resume_unwind(payload),
            Ok(()) => unreachable!("the worker sends before it ends"),
        },
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("{what} hung for {CASE_LIMIT:?}"),
    }
}

/// Text pieces a data file is made of, hostile ones included.
fn piece() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => "[-+]?[0-9]{1,4}(\\.[0-9]{0,6})?([eEdD][-+]?[0-9]{1,3})?",
        2 => Just(" ".to_string()),
        1 => Just("\t".to_string()),
        2 => Just("\n".to_string()),
        1 => Just("\r".to_string()),
        1 => Just("\r\n".to_string()),
        1 => Just("# comment".to_string()),
        1 => "# truth( [a-z_0-9]{1,8}=[-0-9.e]{1,6}){0,7}",
        1 => prop_oneof![
            Just("nan".to_string()),
            Just("-inf".to_string()),
            Just("1e999".to_string()),
            Just("1.5-103".to_string()),
            Just("\u{feff}".to_string()),
            Just("\u{0}".to_string()),
            Just("\u{a0}".to_string()),
            Just("\u{200b}".to_string()),
            Just("9".repeat(500)),
        ],
        1 => any::<String>(),
    ]
}

/// Checks what every parser error must hold: a position and a short message.
fn check_error(
    e: &rlbook::spinbot::data::DataError,
    text_lines: usize,
) -> Result<(), TestCaseError> {
    prop_assert!(e.line >= 1 && e.column >= 1, "{e}");
    prop_assert!(
        e.line <= text_lines + 1,
        "line {} of {text_lines}: {e}",
        e.line
    );
    let message = e.to_string();
    prop_assert!(message.starts_with("f.txt:"), "{message}");
    // A token is cut at 40 characters, so no message repeats the input.
    prop_assert!(
        message.chars().count() < 600,
        "{} characters",
        message.chars().count()
    );
    Ok(())
}

proptest! {
    #![proptest_config(config(PARSER_CASES))]

    #[test]
    fn the_parser_never_panics_and_always_points_somewhere(pieces in prop::collection::vec(piece(), 0..200)) {
        let text: String = pieces.concat();
        let lines = text.split(['\n', '\r']).count();
        let parsed = within("the parser", move || SpinbotData::parse(&text, "f.txt"));
        if let Err(e) = parsed {
            check_error(&e, lines)?;
        }
    }

    #[test]
    fn the_parser_takes_any_bytes(bytes in prop::collection::vec(any::<u8>(), 0..2000)) {
        let lines = bytes.iter().filter(|&&b| b == b'\n' || b == b'\r').count() + 1;
        let parsed = within("the parser", move || SpinbotData::parse_bytes(&bytes, "f.txt"));
        if let Err(e) = parsed {
            check_error(&e, lines)?;
        }
    }

    #[test]
    fn well_formed_matrices_parse_to_their_values(
        values in prop::collection::vec(prop::collection::vec(finite(), 1..20), 12..=12),
        style in 0usize..3,
        line_end in prop_oneof![Just("\n"), Just("\r\n"), Just("\r")],
    ) {
        let n = values[0].len();
        let rows: Vec<Vec<f64>> = values.iter().map(|r| r.iter().cycle().take(n).copied().collect()).collect();
        let mut text = format!("# {} rows{line_end}", ROW_NAMES.len());
        for row in &rows {
            let tokens: Vec<String> = row
                .iter()
                .map(|v| match style {
                    0 => format!("{v:e}"),
                    1 => format!("{v:e}").replace('e', "D"),
                    _ => format!("{v:?}"),
                })
                .collect();
            text.push_str(&tokens.join(" \t "));
            text.push_str(line_end);
        }
        let data = SpinbotData::parse(&text, "f.txt").map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(data.len(), n);
        prop_assert_eq!(&data.q()[0], &rows[0]);
        prop_assert_eq!(&data.u()[2], &rows[11]);
    }
}

/// A finite value of any magnitude f64 holds.
fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>().prop_filter("finite", |v| v.is_finite()),
        -1e3..1e3f64,
    ]
}

/// A special value planted into otherwise ordinary data.
fn special_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(-0.0),
        Just(1e-300),
        Just(-1e-200),
        Just(5e-324),
        Just(1e49),
        Just(-1e51),
        Just(1e300),
        Just(f64::MAX),
    ]
}

/// A 12-row data set of `5..=60` samples of a robot's size (as the
/// simulator's trajectory would be, values of order 1 to 10), spoilt in up
/// to three places: a value replaced by a special one, or a row made
/// constant (a signal that does not move).
fn spinbot_rows() -> impl Strategy<Value = Vec<Vec<f64>>> {
    let spoil = prop_oneof![
        3 => (0usize..12, any::<prop::sample::Index>(), special_value())
            .prop_map(|(row, at, value)| (row, Some(at), value)),
        1 => (0usize..12, prop_oneof![Just(0.0), -10.0..10.0f64])
            .prop_map(|(row, value)| (row, None, value)),
    ];
    (5usize..=60)
        .prop_flat_map(move |n| {
            (
                prop::collection::vec(prop::collection::vec(-10.0..10.0f64, n), 12),
                prop::collection::vec(spoil.clone(), 0..=3),
            )
        })
        .prop_map(|(mut rows, spoils)| {
            for (row, at, value) in spoils {
                match at {
                    Some(at) => {
                        let k = at.index(rows[row].len());
                        rows[row][k] = value;
                    }
                    None => rows[row].iter_mut().for_each(|v| *v = value),
                }
            }
            rows
        })
}

/// Runs the three pipeline stages on `rows`; each gives `Ok` or an error
/// message (checked short and non-empty). Returns which were `Ok`.
fn pipeline(rows: Vec<Vec<f64>>) -> Result<[bool; 3], TestCaseError> {
    let mut rows = rows.into_iter();
    let mut next3 = || -> [Vec<f64>; 3] { std::array::from_fn(|_| rows.next().unwrap()) };
    let (q, qd, qdd, u) = (next3(), next3(), next3(), next3());
    let data = SpinbotData::new(q, qd, qdd, u, None).unwrap();
    let outcome = within("the pipeline", move || {
        let learned = homework(&data).map(|r| serde_json::to_value(&r).unwrap());
        let compared = evaluate(&data).map(|r| serde_json::to_value(&r.models).unwrap());
        let forward = forward_model(&data).map(|f| serde_json::to_value(f).unwrap());
        [
            learned.err().map(|e| e.to_string()),
            compared.err().map(|e| e.to_string()),
            forward.err().map(|e| e.to_string()),
        ]
    });
    for message in outcome.iter().flatten() {
        prop_assert!(!message.is_empty() && message.len() < 2000, "{message}");
    }
    Ok(outcome.map(|m| m.is_none()))
}

/// The pipeline on [`PIPELINE_CASES`] random data sets: never a panic or a
/// hang. Most data sets are of a robot's size, so most runs get through
/// every stage (counted, so the test cannot pass by rejecting everything).
#[test]
fn the_pipeline_gives_a_result_or_an_error_never_a_panic() {
    let mut runner = proptest::test_runner::TestRunner::new(config(PIPELINE_CASES));
    let counts = std::sync::Mutex::new([0usize; 3]);
    runner
        .run(&spinbot_rows(), |rows| {
            let ok = pipeline(rows)?;
            let mut counts = counts.lock().unwrap();
            for (count, ok) in counts.iter_mut().zip(ok) {
                *count += usize::from(ok);
            }
            Ok(())
        })
        .unwrap();
    let counts = counts.into_inner().unwrap();
    for (stage, count) in ["model learning", "model comparison", "forward model"]
        .iter()
        .zip(counts)
    {
        assert!(
            count >= PIPELINE_CASES as usize / 2,
            "{stage} succeeded on only {count} of {PIPELINE_CASES} data sets"
        );
    }
}

//! A snapshot of `results.json`, every value the book states: a report run
//! in a sandbox (the shipped data, the measurements of
//! `tests/fixtures/bench.json`, every setting at its default) must write the
//! values checked in as `xtask/tests/snapshots/results.json`.
//!
//! The comparison is exact: a run is deterministic (two runs write the same
//! bytes), so any difference, down to a number's last bit, is a change of
//! the results, and the failure lists where. Keys, strings, booleans and
//! array lengths must agree, and numbers must be the same `f64`.
//!
//! After a change that is meant to change the results, refresh the snapshot
//! and review its diff before committing it:
//!
//! ```sh
//! RLBOOK_BLESS=1 cargo test -p xtask --test snapshot
//! ```

mod common;

use common::{assert_success, run, sandbox, xtask};
use serde_json::Value;
use std::fs;
use std::path::Path;

/// The checked-in snapshot.
const SNAPSHOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/snapshots/results.json");

/// Set to `1` to overwrite the snapshot with this run's `results.json`.
const BLESS_VAR: &str = "RLBOOK_BLESS";

/// How many differences a failure lists.
const SHOWN: usize = 20;

/// Where `actual` differs from `expected`, as `path: actual (snapshot: expected)`.
fn differences(path: &str, actual: &Value, expected: &Value, out: &mut Vec<String>) {
    match (actual, expected) {
        (Value::Object(a), Value::Object(e)) => {
            for (key, value) in e {
                let at = format!("{path}.{key}");
                match a.get(key) {
                    Some(got) => differences(&at, got, value, out),
                    None => out.push(format!("{at}: missing (snapshot: {value})")),
                }
            }
            for key in a.keys().filter(|k| !e.contains_key(*k)) {
                out.push(format!("{path}.{key}: not in the snapshot"));
            }
        }
        (Value::Array(a), Value::Array(e)) if a.len() == e.len() => {
            for (i, (got, value)) in a.iter().zip(e).enumerate() {
                differences(&format!("{path}[{i}]"), got, value, out);
            }
        }
        (Value::Array(a), Value::Array(e)) => out.push(format!(
            "{path}: {} elements (snapshot: {})",
            a.len(),
            e.len()
        )),
        _ if actual != expected => out.push(format!("{path}: {actual} (snapshot: {expected})")),
        _ => {}
    }
}

#[test]
fn results_json_matches_the_snapshot() {
    let sb = sandbox("snapshot");
    assert_success(&run(xtask(&sb).arg("report")));
    let written = fs::read_to_string(sb.join("book/src/generated/results.json")).unwrap();
    if std::env::var(BLESS_VAR).is_ok_and(|v| v == "1") {
        fs::create_dir_all(Path::new(SNAPSHOT).parent().unwrap()).unwrap();
        fs::write(SNAPSHOT, &written).unwrap();
        eprintln!("{BLESS_VAR}=1: wrote {SNAPSHOT}; review its diff");
        return;
    }
    let snapshot = fs::read_to_string(SNAPSHOT).unwrap_or_else(|e| {
        panic!("cannot read {SNAPSHOT}: {e}; write it with `{BLESS_VAR}=1 cargo test -p xtask --test snapshot`")
    });
    let actual: Value = serde_json::from_str(&written).unwrap();
    let expected: Value = serde_json::from_str(&snapshot).unwrap();
    let mut found = Vec::new();
    differences("results", &actual, &expected, &mut found);
    assert!(
        found.is_empty(),
        "results.json differs from {SNAPSHOT} in {} place(s):\n{}{}\nIf the change is \
         intended, refresh the snapshot with `{BLESS_VAR}=1 cargo test -p xtask --test \
         snapshot` and review its diff.",
        found.len(),
        found[..found.len().min(SHOWN)].join("\n"),
        if found.len() > SHOWN { "\n…" } else { "" }
    );
}

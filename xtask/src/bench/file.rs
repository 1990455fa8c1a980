//! The format of `bench/bench.json`, which `cargo xtask bench` writes and the
//! report only reads: a [`BenchFile`] holds the date, the [`Machine`] and the
//! command of a run, one [`Measurement`] per stage and size, and the sizes
//! the time budget left out ([`Skipped`]). [`Machine::current`] and
//! [`utc_date`] fill in where and when a run happens.

use serde::{Deserialize, Serialize};

/// Where `cargo xtask bench` writes and the report reads the measurements.
pub const BENCH_FILE: &str = "bench/bench.json";

/// The command that produces [`BENCH_FILE`] with optimizations.
pub const BENCH_COMMAND: &str = "cargo run --release -p xtask -- bench";

/// `bench/bench.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct BenchFile {
    /// UTC date of the run, `YYYY-MM-DD`.
    pub date: String,
    /// Where it ran.
    pub machine: Machine,
    /// The command that wrote the file.
    pub command: String,
    /// The time budget of the whole run, s.
    pub budget_seconds: f64,
    /// Wall time of the whole run, s.
    pub total_seconds: f64,
    /// One entry per stage and size.
    pub measurements: Vec<Measurement>,
    /// Sizes left out because they would not fit the budget.
    #[serde(default)]
    pub skipped: Vec<Skipped>,
    /// The whole report's stages at each size it was measured at.
    #[serde(default)]
    pub report_stages: Vec<StageTime>,
}

/// One stage of the whole report (its timing line) at one number of samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct StageTime {
    /// The stage's name, as its timing line prints it.
    pub stage: String,
    /// Samples of the Spinbot log.
    pub size: u64,
    /// Median wall time of the stage over the report's calls, s. The stages
    /// run in parallel, so they share the machine's cores meanwhile.
    pub seconds: f64,
}

/// The machine a bench ran on.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Machine {
    pub os: String,
    pub arch: String,
    /// Logical CPUs the process may use (the bench itself is single-threaded).
    pub cpus: usize,
    /// `model name` of `/proc/cpuinfo`, if readable.
    pub cpu: String,
    /// `release` or `debug` (unoptimized: timings are not representative).
    pub profile: String,
    /// `/proc/loadavg` when the run started: other work on the machine
    /// slows the wall-clock times measured here.
    #[serde(default)]
    pub load_average: String,
}

/// One stage at one size.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct Measurement {
    pub stage: String,
    pub size: u64,
    /// Median time of one call over the repetitions, s.
    pub seconds: f64,
    /// Peak heap above the baseline during one call, bytes.
    pub peak_bytes: u64,
    /// Timed repetitions the median is taken over.
    #[serde(default)]
    pub repetitions: usize,
    /// Calls per repetition (several for calls shorter than
    /// [`MIN_REPETITION`](super::harness::MIN_REPETITION)).
    #[serde(default)]
    pub calls: usize,
}

/// A size that was not measured.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct Skipped {
    pub stage: String,
    pub size: u64,
    pub reason: String,
}

/// `profile` of a release build.
pub(super) const RELEASE: &str = "release";

impl Machine {
    /// The machine this process runs on.
    pub(super) fn current() -> Self {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|info| {
                info.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split_once(':'))
                    .map(|(_, v)| v.trim().to_string())
            })
            .unwrap_or_else(|| "unknown".into());
        let load_average = std::fs::read_to_string("/proc/loadavg")
            .map(|l| l.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
            .unwrap_or_default();
        Machine {
            load_average,
            os: std::env::consts::OS.into(),
            arch: std::env::consts::ARCH.into(),
            cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
            cpu,
            profile: if cfg!(debug_assertions) {
                "debug"
            } else {
                RELEASE
            }
            .into(),
        }
    }
}

/// Seconds in a day.
const DAY_SECONDS: u64 = 86_400;

/// Today's UTC date from the system clock (civil-from-days, proleptic Gregorian).
pub(super) fn utc_date() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (y, m, d) = civil_from_days((secs / DAY_SECONDS) as i64);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Year, month, day of the day `days` after 1970-01-01 (H. Hinnant's algorithm).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097); // day of era, 0 … 146096
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365; // year of era
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100); // day of year from March 1
    let mp = (5 * doy + 2) / 153; // month from March, 0 … 11
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

/// Bench files made up for the tests of the analysis and the figures.
#[cfg(test)]
pub(super) mod fixtures {
    use super::*;

    /// A release run on a test machine with these measurements.
    pub(in crate::bench) fn file(measurements: Vec<Measurement>) -> BenchFile {
        BenchFile {
            date: "2025-01-01".into(),
            machine: Machine {
                os: "linux".into(),
                arch: "x86_64".into(),
                cpus: 2,
                cpu: "test".into(),
                profile: RELEASE.into(),
                load_average: "0.5 0.5 0.5".into(),
            },
            command: BENCH_COMMAND.into(),
            budget_seconds: 90.0,
            total_seconds: 10.0,
            measurements,
            skipped: Vec::new(),
            report_stages: Vec::new(),
        }
    }

    /// `stage` at n = 10² … 10⁶ taking `1e-6 · n^exponent` s and `bytes(n)` of heap.
    pub(in crate::bench) fn power_law(
        stage: &str,
        exponent: f64,
        bytes: impl Fn(f64) -> f64,
    ) -> Vec<Measurement> {
        timed(
            stage,
            &[100, 1_000, 10_000, 100_000, 1_000_000],
            |n| 1e-6 * n.powf(exponent),
            bytes,
        )
    }

    /// `stage` at `sizes` taking `seconds(n)` s and `bytes(n)` of heap.
    pub(in crate::bench) fn timed(
        stage: &str,
        sizes: &[u64],
        seconds: impl Fn(f64) -> f64,
        bytes: impl Fn(f64) -> f64,
    ) -> Vec<Measurement> {
        sizes
            .iter()
            .map(|&n| Measurement {
                stage: stage.into(),
                size: n,
                seconds: seconds(n as f64),
                peak_bytes: bytes(n as f64) as u64,
                repetitions: 3,
                calls: 1,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::civil_from_days;

    #[test]
    fn dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(19_782), (2024, 2, 29));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
    }
}

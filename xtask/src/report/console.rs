//! The lines a run writes on standard output: one per stage with its time,
//! and the run's own notes. The run, its stages and the publish all write
//! through here, so [`recording_timings`] can collect the stages' times too
//! (the bench's per-stage timing of the whole report).

use std::sync::Mutex;
use std::time::Duration;

/// The stage times printed while [`recording_timings`] runs, in print order.
static RECORDED: Mutex<Option<Vec<(String, Duration)>>> = Mutex::new(None);

/// Runs `f` and returns its value with every stage time printed meanwhile
/// (name and time, in the order printed), from whichever thread.
pub fn recording_timings<T>(f: impl FnOnce() -> T) -> (T, Vec<(String, Duration)>) {
    let lock = || RECORDED.lock().unwrap_or_else(|e| e.into_inner());
    *lock() = Some(Vec::new());
    let value = f();
    let times = lock().take().unwrap_or_default();
    (value, times)
}

/// The line a stage prints: its name and how long it took.
pub fn print_timing(name: &str, elapsed: Duration) {
    print_timing_with(name, elapsed, "");
}

/// The same line with a note after the time.
pub fn print_timing_with(name: &str, elapsed: Duration, note: &str) {
    if let Some(times) = RECORDED.lock().unwrap_or_else(|e| e.into_inner()).as_mut() {
        times.push((name.to_string(), elapsed));
    }
    let line = format!(
        "{name:>24}  {:>8.1} ms  {note}",
        elapsed.as_secs_f64() * 1e3
    );
    say(format_args!("{}", line.trim_end()));
}

/// Writes a line of the run's report to standard output. A closed output
/// (`cargo xtask report | head -1`) is no reason to stop the run, which
/// goes on and publishes the book: the line is dropped.
pub fn say(line: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout().lock(), "{line}");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recorded_timings_are_those_printed_in_order_and_only_while_recording() {
        print_timing("before", Duration::from_millis(1));
        let ((), times) = recording_timings(|| {
            print_timing("first", Duration::from_millis(2));
            print_timing_with("second", Duration::from_millis(3), "note");
        });
        print_timing("after", Duration::from_millis(4));
        // Other tests of this process may print their stages meanwhile.
        let ours = ["before", "first", "second", "after"];
        let times: Vec<_> = times
            .into_iter()
            .filter(|(name, _)| ours.contains(&name.as_str()))
            .collect();
        assert_eq!(
            times,
            vec![
                ("first".to_string(), Duration::from_millis(2)),
                ("second".to_string(), Duration::from_millis(3)),
            ]
        );
    }
}

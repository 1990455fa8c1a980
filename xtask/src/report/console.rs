//! The lines a run writes on standard output: one per stage with its time,
//! and the run's own notes. The run, its stages and the publish all write
//! through here.

/// The line a stage prints: its name and how long it took.
pub fn print_timing(name: &str, elapsed: std::time::Duration) {
    print_timing_with(name, elapsed, "");
}

/// The same line with a note after the time.
pub fn print_timing_with(name: &str, elapsed: std::time::Duration, note: &str) {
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

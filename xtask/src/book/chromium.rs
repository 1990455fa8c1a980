//! Headless Chromium as a child process: found once, run under a timeout,
//! and never left behind.
//!
//! [`find`] takes the `CHROMIUM` variable, else the first of [`CANDIDATES`]
//! on the `PATH`. [`run`] starts it with [`CHROMIUM_FLAGS`] and a fresh
//! profile, in a process group of its own, and reads its standard output
//! and error while it runs (a thread each, so a browser that writes a lot
//! never blocks on a full pipe). Its exit is waited for by a thread that
//! sends it over a channel, received with the timeout as the bound; on a
//! timeout the whole group is killed, and so is whatever of the group is
//! left once the browser itself has exited (its renderers, or a child a
//! wrapper script forked). A failure's error gives the exit status and the
//! last lines of standard error.
//!
//! [`stop_all`] is for the Ctrl-C / SIGTERM handler: it kills every running
//! browser's group, refuses to start new ones, and returns once they are
//! gone (or after [`STOP_WAIT`]).

use anyhow::{Context, Result, bail};
use nix::sys::signal::{Signal, killpg};
use nix::unistd::Pid;
use std::ffi::OsString;
use std::io::Read;
use std::os::unix::fs::PermissionsExt;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStderr, ChildStdout, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::{Condvar, Mutex, MutexGuard};
use std::time::Duration;

/// The environment variable naming the Chromium executable.
pub const CHROMIUM_VARIABLE: &str = "CHROMIUM";

/// Names under which Chromium is commonly installed, looked for on the `PATH`.
pub const CANDIDATES: [&str; 3] = ["chromium", "chromium-browser", "google-chrome"];

/// The switches every headless Chromium run of the project takes: no
/// sandbox, GPU or QUIC, and none of the background traffic a first run
/// would start (updates, sync, component downloads), since the machine may
/// have no network. [`run`] adds a fresh `--user-data-dir`.
pub const CHROMIUM_FLAGS: [&str; 8] = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
];

/// How many of the last lines of standard error a failure quotes.
const STDERR_TAIL_LINES: usize = 20;
/// How many of the last bytes of standard error a failure quotes at most.
const STDERR_TAIL_BYTES: usize = 4096;

/// How long the pipes may stay open after the browser's group is gone
/// (only a process that left the group can hold them), and how long a
/// killed browser may take to be reaped.
const GRACE: Duration = Duration::from_secs(1);

/// How long [`stop_all`] waits for the killed browsers to be reaped.
const STOP_WAIT: Duration = Duration::from_secs(1);

/// Why [`stop_all`] stopped a browser, or kept one from starting.
const INTERRUPTED: &str = "the run is being interrupted";

/// How much a reader thread reads at a time.
const CHUNK: usize = 16 * 1024;

/// Finds the Chromium to run: the executable `CHROMIUM` names, else the
/// first of [`CANDIDATES`] on the `PATH`.
pub fn find() -> Result<PathBuf> {
    if let Some(path) = std::env::var_os(CHROMIUM_VARIABLE) {
        let path = PathBuf::from(path);
        if is_executable(&path) {
            return Ok(path);
        }
        bail!(
            "--pdf needs Chromium, and {CHROMIUM_VARIABLE}={} is not an executable file. \
             Point {CHROMIUM_VARIABLE} at Chromium's executable, or unset it to look for {} \
             on the PATH (on Debian or Ubuntu `sudo apt-get install chromium` installs it).",
            path.display(),
            CANDIDATES.join(", ")
        );
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    for dir in std::env::split_paths(&path) {
        for name in CANDIDATES {
            let candidate = dir.join(name);
            if is_executable(&candidate) {
                return Ok(candidate);
            }
        }
    }
    bail!(
        "--pdf needs Chromium, and none was found on the PATH (looked for {}). \
         Install it, e.g. on Debian or Ubuntu `sudo apt-get install chromium`, \
         or point the {CHROMIUM_VARIABLE} variable at the executable.",
        CANDIDATES.join(", ")
    )
}

fn is_executable(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

/// The process groups of the running browsers, and whether [`stop_all`]
/// has been called (then no browser starts any more).
struct Browsers {
    stopping: bool,
    groups: Vec<Pid>,
}

static BROWSERS: Mutex<Browsers> = Mutex::new(Browsers {
    stopping: false,
    groups: Vec::new(),
});

/// Signalled whenever a browser's group leaves [`BROWSERS`].
static GONE: Condvar = Condvar::new();

/// Numbers the profiles of this process (prints run in parallel).
static PROFILES: AtomicUsize = AtomicUsize::new(0);

/// The browser list; a thread that panicked holding it left it whole.
fn browsers() -> MutexGuard<'static, Browsers> {
    BROWSERS.lock().unwrap_or_else(|e| e.into_inner())
}

/// Kills every running browser's process group, lets no new browser
/// start, and waits until the killed ones are reaped, at most
/// [`STOP_WAIT`]. For the interrupt handler: the process exits next.
pub fn stop_all() {
    let mut list = browsers();
    list.stopping = true;
    for &group in &list.groups {
        kill_group(group);
    }
    let _ = GONE.wait_timeout_while(list, STOP_WAIT, |b| !b.groups.is_empty());
}

/// Sends SIGKILL to the process group `group`. A group with no process
/// left is no error. While any process of the group lives, its id is not
/// given to another process or group; once none is left, the kill finds no
/// group, unless in the moment since the browser was reaped a new process
/// took its id and made itself a group leader.
fn kill_group(group: Pid) {
    let _ = killpg(group, Signal::SIGKILL);
}

/// A browser's process group while it is in [`BROWSERS`]; dropping it
/// kills what is left of the group and takes it off the list.
struct Group(Pid);

impl Drop for Group {
    fn drop(&mut self) {
        kill_group(self.0);
        let mut list = browsers();
        list.groups.retain(|&g| g != self.0);
        GONE.notify_all();
    }
}

/// Starts `command` in a process group of its own and lists the group,
/// unless [`stop_all`] was called.
fn spawn(command: &mut Command, program: &Path) -> Result<(Child, Group)> {
    let mut list = browsers();
    if list.stopping {
        bail!("{} was not started: {INTERRUPTED}", program.display());
    }
    let child = command
        .process_group(0)
        .spawn()
        .with_context(|| format!("running {}", program.display()))?;
    let group = Pid::from_raw(i32::try_from(child.id()).context("a process id out of range")?);
    list.groups.push(group);
    Ok((child, Group(group)))
}

/// Runs `chromium` with [`CHROMIUM_FLAGS`], a fresh profile in `scratch`
/// (removed afterwards) and `args`, for at most `timeout`; returns its
/// standard output. Fails when it cannot start, exits unsuccessfully (the
/// error gives the status and the last lines of standard error), does
/// not finish in time, or is stopped by [`stop_all`].
pub fn run(
    chromium: &Path,
    args: &[OsString],
    scratch: &Path,
    timeout: Duration,
) -> Result<Vec<u8>> {
    let profile = scratch.join(format!(
        "chromium-profile-{}-{}",
        std::process::id(),
        PROFILES.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&profile);
    let outcome = run_with_profile(chromium, args, &profile, timeout);
    let _ = std::fs::remove_dir_all(&profile);
    outcome
}

fn run_with_profile(
    chromium: &Path,
    args: &[OsString],
    profile: &Path,
    timeout: Duration,
) -> Result<Vec<u8>> {
    let mut command = Command::new(chromium);
    command
        .args(CHROMIUM_FLAGS)
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let (mut child, group) = spawn(&mut command, chromium)?;
    let stdout = read_all(child.stdout.take().context("standard output is piped")?);
    let stderr = read_tail(child.stderr.take().context("standard error is piped")?);
    let exit = wait(child);
    let status = match exit.recv_timeout(timeout) {
        Ok(status) => Some(status),
        Err(RecvTimeoutError::Timeout) => {
            kill_group(group.0);
            // Reaped once the kill lands; the status itself is of no use.
            let _ = exit.recv_timeout(GRACE);
            None
        }
        Err(RecvTimeoutError::Disconnected) => bail!("waiting for {} failed", chromium.display()),
    };
    // What the browser left of its group (the pipes stay open while it lives).
    drop(group);
    let stopped = browsers().stopping;
    let stdout = stdout.recv_timeout(GRACE);
    let stderr = stderr
        .recv_timeout(GRACE)
        .unwrap_or_else(|_| "(its standard error stayed open)".to_string());
    if stopped {
        bail!("{} was stopped: {INTERRUPTED}", chromium.display());
    }
    let Some(status) = status else {
        bail!(
            "{} did not finish within {} s, and was stopped with every process it started \
             (raise --chromium-timeout if the machine is slow)",
            chromium.display(),
            timeout.as_secs_f64()
        );
    };
    let status = status.with_context(|| format!("waiting for {}", chromium.display()))?;
    if !status.success() {
        bail!(
            "{} failed ({status})\n  its standard error ended with:\n{}",
            chromium.display(),
            indent(&stderr)
        );
    }
    stdout.map_err(|_| {
        anyhow::anyhow!(
            "{} exited, but its standard output stayed open (held by a process outside its group)",
            chromium.display()
        )
    })
}

/// Waits for `child` in a thread; the channel receives its exit status.
fn wait(mut child: Child) -> Receiver<std::io::Result<ExitStatus>> {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = send.send(child.wait());
    });
    receive
}

/// Reads `pipe` to its end in a thread; the channel receives every byte.
fn read_all(mut pipe: ChildStdout) -> Receiver<Vec<u8>> {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let mut bytes = Vec::new();
        let _ = pipe.read_to_end(&mut bytes);
        let _ = send.send(bytes);
    });
    receive
}

/// Reads `pipe` to its end in a thread, keeping only its [`Tail`]; the
/// channel receives the tail as text.
fn read_tail(mut pipe: ChildStderr) -> Receiver<String> {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let mut tail = Tail::default();
        let mut chunk = vec![0; CHUNK];
        loop {
            match pipe.read(&mut chunk) {
                Ok(0) => break,
                Ok(n) => tail.push(&chunk[..n]),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(_) => break,
            }
        }
        let _ = send.send(tail.text());
    });
    receive
}

/// The end of a stream: its last [`STDERR_TAIL_BYTES`] bytes, and whether
/// anything came before them.
#[derive(Default)]
struct Tail {
    bytes: Vec<u8>,
    cut: bool,
}

impl Tail {
    fn push(&mut self, more: &[u8]) {
        self.bytes.extend_from_slice(more);
        // Trimmed in batches, so that a stream of small writes is not
        // copied again on each.
        if self.bytes.len() > 2 * STDERR_TAIL_BYTES {
            let excess = self.bytes.len() - STDERR_TAIL_BYTES;
            self.bytes.drain(..excess);
            self.cut = true;
        }
    }

    /// The last [`STDERR_TAIL_LINES`] lines of the last
    /// [`STDERR_TAIL_BYTES`] bytes, after `…` when more came before.
    fn text(&self) -> String {
        let start = self.bytes.len().saturating_sub(STDERR_TAIL_BYTES);
        let text = String::from_utf8_lossy(&self.bytes[start..]);
        let lines: Vec<&str> = text.trim_end().lines().collect();
        let from = lines.len().saturating_sub(STDERR_TAIL_LINES);
        let mut out = String::new();
        if self.cut || start > 0 || from > 0 {
            out.push_str("…\n");
        }
        out.push_str(&lines[from..].join("\n"));
        out
    }
}

/// `text` with every line indented, as the report's errors list things.
fn indent(text: &str) -> String {
    let lines: Vec<String> = text.lines().map(|l| format!("  {l}")).collect();
    lines.join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    /// A fresh directory for one test.
    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("xtask-chromium-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A fake browser: the shell script `body`, executable, in `dir`.
    fn fake_browser(dir: &Path, body: &str) -> PathBuf {
        let path = dir.join("fake-chromium");
        std::fs::write(&path, format!("#!/bin/sh\n{body}\n")).unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
        path
    }

    fn ends(pid: &str) -> bool {
        crate::testing::process_ends(pid, GRACE)
    }

    #[test]
    fn a_browser_that_floods_stderr_and_fails_is_quoted_and_not_timed_out() {
        let dir = scratch("flood");
        // 300 KB of noise on standard error, then the cause, then exit 1.
        let browser = fake_browser(
            &dir,
            "i=0; while [ $i -lt 3000 ]; do \
               printf '%0100d\\n' $i >&2; i=$((i+1)); done\n\
             echo 'fatal: the cause of the failure' >&2\nexit 1",
        );
        let start = Instant::now();
        let timeout = Duration::from_secs(30);
        let error = run(&browser, &[], &dir, timeout).unwrap_err();
        let message = format!("{error:#}");
        assert!(start.elapsed() < timeout / 2, "took {:?}", start.elapsed());
        assert!(
            message.contains("fatal: the cause of the failure"),
            "{message}"
        );
        assert!(message.contains("exit status: 1"), "{message}");
        assert!(!message.contains("did not finish"), "{message}");
        // Bounded: the last lines, not the 300 KB.
        assert!(
            message.len() < 2 * STDERR_TAIL_BYTES,
            "{} bytes",
            message.len()
        );
        assert!(
            message.lines().count() <= STDERR_TAIL_LINES + 3,
            "{message}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_hanging_browser_is_killed_at_the_timeout_with_its_child() {
        let dir = scratch("hang");
        let pid_file = dir.join("child.pid");
        let browser = fake_browser(
            &dir,
            &format!("sleep 1000 &\necho $! > {}\nsleep 1000", pid_file.display()),
        );
        let timeout = Duration::from_secs(1);
        let start = Instant::now();
        let error = run(&browser, &[], &dir, timeout).unwrap_err();
        let took = start.elapsed();
        let message = format!("{error:#}");
        assert!(took < timeout + Duration::from_secs(1), "took {took:?}");
        assert!(message.contains("did not finish within 1 s"), "{message}");
        let child = std::fs::read_to_string(&pid_file).unwrap();
        assert!(ends(child.trim()), "the browser's child {child} lives on");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_child_the_browser_leaves_behind_is_killed_and_does_not_hold_the_run() {
        let dir = scratch("fork");
        let pid_file = dir.join("child.pid");
        // Exits at once, successfully, leaving a child that holds both pipes.
        let browser = fake_browser(
            &dir,
            &format!(
                "sleep 1000 &\necho $! > {}\necho the page",
                pid_file.display()
            ),
        );
        let start = Instant::now();
        let out = run(&browser, &[], &dir, Duration::from_secs(30)).unwrap();
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "took {:?}",
            start.elapsed()
        );
        assert_eq!(String::from_utf8_lossy(&out), "the page\n");
        let child = std::fs::read_to_string(&pid_file).unwrap();
        assert!(ends(child.trim()), "the browser's child {child} lives on");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_browser_gets_the_flags_and_a_fresh_profile_that_is_removed() {
        let dir = scratch("args");
        let browser = fake_browser(&dir, "for a in \"$@\"; do echo \"$a\"; done");
        let out = run(
            &browser,
            &["--dump-dom".into()],
            &dir,
            Duration::from_secs(30),
        )
        .unwrap();
        let args: Vec<String> = String::from_utf8(out)
            .unwrap()
            .lines()
            .map(String::from)
            .collect();
        assert_eq!(args[..CHROMIUM_FLAGS.len()], CHROMIUM_FLAGS);
        let profile = args[CHROMIUM_FLAGS.len()]
            .strip_prefix("--user-data-dir=")
            .unwrap();
        assert!(Path::new(profile).starts_with(&dir), "{profile}");
        assert!(
            !Path::new(profile).exists(),
            "the profile {profile} is left"
        );
        assert_eq!(args.last().unwrap(), "--dump-dom");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_tail_keeps_the_last_lines_and_bytes() {
        let mut tail = Tail::default();
        for i in 0..1000 {
            tail.push(format!("line {i}\n").as_bytes());
        }
        let text = tail.text();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "…");
        assert_eq!(lines.len(), STDERR_TAIL_LINES + 1);
        assert_eq!(lines.last(), Some(&"line 999"));
        let mut long = Tail::default();
        long.push(&vec![b'x'; 10 * STDERR_TAIL_BYTES]);
        assert!(long.text().len() <= STDERR_TAIL_BYTES + "…\n".len());
        let mut short = Tail::default();
        short.push(b"one\ntwo\n");
        assert_eq!(short.text(), "one\ntwo");
    }
}

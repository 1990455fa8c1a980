//! End-to-end tests of publishing: one run at a time per book, and
//! `book/build` with `book/src/generated` always from one and the same run
//! once a run has ended or the next has started, whether runs overlap, fail
//! in any step, are killed after any step, or are interrupted with Ctrl-C.
//! The steps are stopped, paused and failed by the xtask's test hooks (its
//! `test-hooks` feature, which the dev-dependency on itself turns on).

mod common;

use common::{
    assert_success, book_state, consistent_pair, report_with, reported_run, run, sandbox, stderr,
    wait_bounded,
};
use fs4::fs_std::FileExt;
use std::fs;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

/// The steps of a publish (see the module docs of `xtask/src/book/publish.rs`).
const STEPS: [&str; 6] = ["stage", "build", "aside", "publish", "copy", "tidy"];
/// The step whose rename publishes the new book: a run stopped before it
/// leaves the old book.
const PUBLISH: usize = 3;

/// Makes `book/build` a directory, as a build from before the link left it
/// (with nothing staged), so that step `aside` has it to move.
fn build_as_directory(sb: &Path) {
    let build = sb.join("book/build");
    let target = fs::canonicalize(&build).unwrap();
    fs::remove_file(&build).unwrap();
    common::copy_dir(&target, &build, &[]);
    fs::remove_dir_all(sb.join("book").join(common::STAGE)).unwrap();
}

fn xtask(sb: &Path, data: &Path, extra: &[&str]) -> Command {
    let mut c = common::xtask(sb);
    c.args(["report", "--book"])
        .arg(sb.join("book"))
        .arg("--spinbot-data")
        .arg(data)
        .args(extra)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

/// A data file the parser rejects at once: a run on it fails before it
/// computes anything (but after it has repaired the book).
fn bad_data(sb: &Path) -> std::path::PathBuf {
    let path = sb.join("bad.txt");
    fs::write(&path, "not a data file\n").unwrap();
    path
}

#[test]
fn a_second_run_waits_for_the_lock_or_fails_fast_naming_the_holder() {
    let sb = sandbox("lock");
    let data = sb.join("data/spinbotdata.txt");
    // The lock is the book directory's; its `.lock` file names the holder.
    let lock = fs::File::open(sb.join("book")).unwrap();
    assert!(lock.try_lock_exclusive().unwrap());
    fs::write(sb.join("book/.lock"), format!("{}\n", std::process::id())).unwrap();
    let holder = format!("process {}", std::process::id());

    let out = report_with(&sb, &data, &["--no-wait"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let book = sb.join("book");
    assert!(
        err.contains(&holder) && err.contains(&book.display().to_string()),
        "{err}"
    );
    assert!(!sb.join("book/build").exists(), "the book was touched");

    let waiting = xtask(&sb, &data, &[]).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    assert!(
        !sb.join("book/build").exists(),
        "the second run did not wait"
    );
    FileExt::unlock(&lock).unwrap();
    let out = wait_bounded(waiting);
    assert_success(&out);
    assert!(stderr(&out).contains(&format!("waiting for another report run ({holder})")));
    consistent_pair(&sb);
}

/// Two runs at once, 20 times; in half of the rounds one of them is given
/// data it must reject. Every run's outcome is what it reports: a success
/// names its run id, and the book afterwards is the later success's.
#[test]
fn two_runs_at_once_never_mix_their_books() {
    let sb = sandbox("concurrent");
    let good = sb.join("data/spinbotdata.txt");
    let bad = bad_data(&sb);
    assert_success(&report_with(&sb, &good, &[]));
    let mut published = consistent_pair(&sb);
    const ROUNDS: usize = 20;
    for round in 0..ROUNDS {
        let second = if round % 2 == 0 { &good } else { &bad };
        let name_a = format!("A{round}");
        let name_b = format!("B{round}");
        let a = xtask(&sb, &good, &["--name", &name_a]).spawn().unwrap();
        let b = xtask(&sb, second, &["--name", &name_b]).spawn().unwrap();
        let (a, b) = (wait_bounded(a), wait_bounded(b));
        for (out, data) in [(&a, &good), (&b, second)] {
            let err = stderr(out);
            if data == &bad {
                assert_eq!(out.status.code(), Some(1), "round {round}: {err}");
                assert!(err.contains("bad.txt:1:1"), "round {round}: {err}");
                assert!(reported_run(out).is_none());
            } else {
                assert_success(out);
                assert!(reported_run(out).is_some(), "round {round}: no run id");
            }
        }
        let now = consistent_pair(&sb);
        // The lock orders the runs: at most one waited, and the book is the
        // later success's (a run id starts with the time its publish began).
        let waited = |o: &Output| stderr(o).contains("waiting for another report run");
        assert!(!(waited(&a) && waited(&b)), "round {round}: both waited");
        let started =
            |id: &String| u128::from_str_radix(id.split('-').next().unwrap(), 16).unwrap();
        let last_success = [reported_run(&a), reported_run(&b)]
            .into_iter()
            .flatten()
            .max_by_key(started)
            .unwrap_or_else(|| published.clone());
        assert_eq!(
            now, last_success,
            "round {round}: the book is not the last success's"
        );
        let results = fs::read_to_string(sb.join("book/src/generated/results.json")).unwrap();
        let intro = fs::read_to_string(sb.join("book/build/introduction.html")).unwrap();
        let name = if results.contains(&format!("\"{name_a}\"")) {
            &name_a
        } else {
            &name_b
        };
        assert!(
            intro.contains(name.as_str()),
            "round {round}: the title page shows another run's name"
        );
        published = now;
    }
}

/// Kills a run right after each step of its publish; the next run, even one
/// that fails at once on bad data, leaves a pair from one run: the one
/// before the killed run when it had not published, the killed run's when
/// it had. Then every step up to the publish fails once, as a refused rename
/// would: the error names the step and the book stays as it was.
#[test]
fn a_kill_or_a_failure_at_any_step_leaves_a_consistent_pair() {
    let sb = sandbox("kill");
    let good = sb.join("data/spinbotdata.txt");
    let bad = bad_data(&sb);
    assert_success(&report_with(&sb, &good, &[]));
    for (k, step) in STEPS.into_iter().enumerate() {
        if step == "aside" {
            build_as_directory(&sb);
        }
        let before = consistent_pair(&sb);
        let before_state = book_state(&sb);
        let killed = run(
            xtask(&sb, &good, &["--name", &format!("killed after {step}")])
                .env("RLBOOK_TEST_STOP_AFTER", step),
        );
        assert!(!killed.status.success(), "{step}: the run was not stopped");
        assert!(stderr(&killed).contains(&format!("RLBOOK_TEST_STOP_AFTER={step}")));
        // The next run repairs the book before it fails on its own input.
        let next = report_with(&sb, &bad, &[]);
        assert_eq!(next.status.code(), Some(1), "{step}: {}", stderr(&next));
        // After the last step there is nothing left to repair.
        assert_eq!(
            stderr(&next).contains("was interrupted"),
            k + 1 < STEPS.len(),
            "{step}: {}",
            stderr(&next)
        );
        let after = consistent_pair(&sb);
        if k < PUBLISH {
            assert_eq!(after, before, "{step}: not rolled back");
            assert!(
                book_state(&sb) == before_state,
                "{step}: the old book changed"
            );
        } else {
            assert_ne!(after, before, "{step}: a published run was rolled back");
            let intro = fs::read_to_string(sb.join("book/build/introduction.html")).unwrap();
            assert!(intro.contains(&format!("killed after {step}")), "{step}");
        }
    }
    for step in &STEPS[..=PUBLISH] {
        if *step == "publish" {
            build_as_directory(&sb);
        }
        let before = book_state(&sb);
        let out = run(xtask(&sb, &good, &["--name", "failing"]).env("RLBOOK_TEST_FAIL", step));
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{step}: {err}");
        assert!(err.contains(&format!("step `{step}` failed")), "{err}");
        assert!(book_state(&sb) == before, "{step}: not rolled back");
        consistent_pair(&sb);
    }
    // After the rename the book is published: a failure to copy or tidy is
    // a warning, and the next run repairs what it left.
    for step in &STEPS[PUBLISH + 1..] {
        let before = consistent_pair(&sb);
        let out = run(
            xtask(&sb, &good, &["--name", &format!("tidy fails at {step}")])
                .env("RLBOOK_TEST_FAIL", step),
        );
        let err = stderr(&out);
        assert_success(&out);
        assert!(
            err.contains("warning: the book is published, but tidying it failed")
                && err.contains(&format!("step `{step}` failed")),
            "{step}: {err}"
        );
        let intro = fs::read_to_string(sb.join("book/build/introduction.html")).unwrap();
        assert!(intro.contains(&format!("tidy fails at {step}")), "{step}");
        assert_success(&report_with(&sb, &good, &[]));
        assert_ne!(consistent_pair(&sb), before, "{step}");
    }
}

/// Ctrl-C (SIGINT) between any two steps: the handler rolls back (or, once
/// published, completes) by itself and exits with 130.
#[test]
fn ctrl_c_between_any_two_steps_cleans_up() {
    let sb = sandbox("ctrl-c");
    let good = sb.join("data/spinbotdata.txt");
    assert_success(&report_with(&sb, &good, &[]));
    for (k, step) in STEPS[..STEPS.len() - 1].iter().enumerate() {
        let before = consistent_pair(&sb);
        let mut child = xtask(
            &sb,
            &good,
            &["--name", &format!("interrupted after {step}")],
        )
        .env("RLBOOK_TEST_PAUSE_AFTER", step)
        .spawn()
        .unwrap();
        // Read standard error as it comes, to signal once the run says it
        // pauses after the step (for 3 s).
        let stderr_pipe = child.stderr.take().unwrap();
        let (lines, received) = std::sync::mpsc::channel();
        let reader = std::thread::spawn(move || {
            use std::io::BufRead;
            for line in std::io::BufReader::new(stderr_pipe).lines() {
                let Ok(line) = line else { break };
                if lines.send(line).is_err() {
                    break;
                }
            }
        });
        let pausing = format!("RLBOOK_TEST_PAUSE_AFTER={step}: pausing");
        let mut err = String::new();
        loop {
            let line = received
                .recv_timeout(common::RUN_LIMIT)
                .unwrap_or_else(|_| panic!("{step}: no pause: {err}"));
            err.push_str(&line);
            err.push('\n');
            if line == pausing {
                break;
            }
        }
        Command::new("kill")
            .args(["-INT".to_string(), child.id().to_string()])
            .status()
            .unwrap();
        let out = wait_bounded(child);
        reader.join().unwrap();
        err.extend(received.try_iter().map(|l| l + "\n"));
        assert_eq!(out.status.code(), Some(130), "{step}: {err}");
        let after = consistent_pair(&sb);
        if k < PUBLISH {
            assert_eq!(after, before, "{step}: not rolled back: {err}");
            assert!(
                err.contains("the book is as it was before this run"),
                "{err}"
            );
        } else {
            assert_ne!(after, before, "{step}: the published run was undone");
            assert!(err.contains("it stays"), "{err}");
        }
    }
}

/// Real kills at arbitrary moments (SIGKILL, which no handler sees) and
/// Ctrl-C (SIGINT, handled: it rolls back and exits with 130).
#[test]
fn signals_at_arbitrary_moments_leave_a_consistent_pair() {
    let sb = sandbox("signals");
    let good = sb.join("data/spinbotdata.txt");
    let bad = bad_data(&sb);
    let start = std::time::Instant::now();
    assert_success(&report_with(&sb, &good, &[]));
    let duration = start.elapsed();
    // Moments spread over a run as long as this one, the last ones in the
    // publish at its end.
    const AT: [f64; 8] = [0.2, 0.5, 0.7, 0.8, 0.9, 1.0, 1.1, 1.3];
    let mut outcomes = std::collections::BTreeMap::<String, usize>::new();
    for (i, at) in AT.iter().enumerate() {
        for signal in ["KILL", "INT"] {
            let before = consistent_pair(&sb);
            let child = xtask(&sb, &good, &["--name", &format!("{signal} {i}")])
                .spawn()
                .unwrap();
            std::thread::sleep(duration.mul_f64(*at));
            let _ = Command::new("kill")
                .args([format!("-{signal}"), child.id().to_string()])
                .status();
            let out = wait_bounded(child);
            let err = stderr(&out);
            if signal == "INT" {
                // Exit 0 (done before the signal), or 130 with what the
                // handler did, which must be what the book shows; or killed
                // by SIGINT before the handler was installed (nothing written).
                use std::os::unix::process::ExitStatusExt;
                let said = err.lines().last().unwrap_or("").to_string();
                let now = consistent_pair(&sb);
                let outcome = match out.status.code() {
                    Some(0) => {
                        assert_eq!(Some(now.clone()), reported_run(&out));
                        "finished"
                    }
                    Some(130)
                        if said.contains("published nothing") || said.contains("as it was") =>
                    {
                        assert_eq!(now, before, "{said}");
                        "rolled back"
                    }
                    Some(130) if said.contains("it stays") => {
                        assert_ne!(now, before, "{said}");
                        "published"
                    }
                    _ if out.status.signal() == Some(2) => {
                        assert_eq!(now, before);
                        "killed before the handler"
                    }
                    _ => panic!("INT at {at} of a run: {:?} {err}", out.status),
                };
                *outcomes.entry(format!("INT {outcome}")).or_default() += 1;
            }
            let next = report_with(&sb, &bad, &[]);
            assert_eq!(next.status.code(), Some(1), "{}", stderr(&next));
            if stderr(&next).contains("was interrupted") {
                *outcomes
                    .entry(format!("{signal} left a publish to repair"))
                    .or_default() += 1;
            }
            consistent_pair(&sb);
        }
    }
    eprintln!("outcomes: {outcomes:?}");
}

/// A book that fails to build names the book's own files, not those of the
/// copy the run builds (which is gone with the run).
#[test]
fn a_failed_build_names_the_books_own_files() {
    let sb = sandbox("own-paths");
    let summary = sb.join("book/src/SUMMARY.md");
    let mut text = fs::read_to_string(&summary).unwrap();
    text.push_str("- [Missing](missing.md)\n");
    fs::write(&summary, text).unwrap();
    let out = report_with(&sb, &sb.join("data/spinbotdata.txt"), &[]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let own = format!("loading the book {}: ", sb.join("book").display());
    assert!(err.contains(&own) && err.contains("missing.md"), "{err}");
    assert!(!err.contains(common::STAGE), "{err}");
    assert!(!sb.join("book/build").exists(), "a book was published");
}

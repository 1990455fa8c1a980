//! One report run at a time per book: an exclusive lock on `BOOK/.lock`.
//!
//! Two runs on the same book would otherwise interleave their writes of
//! `src/generated/`, `build/` and `.stage/`. A run takes the lock before it
//! touches anything (before it even repairs an interrupted predecessor) and
//! holds it until it exits; the operating system releases it when the
//! process ends, however it ends, so a killed run never leaves it stuck.
//! The holder writes its process id into the file, so that a second run can
//! say whom it waits for.
//!
//! By default a second run waits, saying so, for at most [`WAIT_LIMIT`];
//! with `--no-wait` it fails at once.

use anyhow::{Context, Result, bail};
use fs4::fs_std::FileExt;
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::path::Path;
use std::time::{Duration, Instant};

/// The lock file's name in the book directory. It stays there between
/// runs: deleting it could let two runs lock two different files.
pub const LOCK_FILE: &str = ".lock";

/// How long a run waits for another to finish. A report takes about a
/// second, with `--pdf` up to Chromium's timeout; a holder that takes longer
/// than this is stuck and the waiting run says so.
pub const WAIT_LIMIT: Duration = Duration::from_secs(600);

/// How often a waiting run tries again.
const POLL: Duration = Duration::from_millis(50);

/// The held lock; dropping it (or exiting) releases it.
pub struct BookLock {
    _file: File,
}

/// Whether a run waits for the lock or fails at once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Wait {
    /// Wait, with a message, for at most [`WAIT_LIMIT`].
    Yes,
    /// Fail at once, naming the holder.
    No,
}

impl BookLock {
    /// Takes the lock of the book at `book`.
    pub fn acquire(book: &Path, wait: Wait) -> Result<BookLock> {
        let path = book.join(LOCK_FILE);
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .with_context(|| format!("opening the lock file {}", path.display()))?;
        let start = Instant::now();
        let mut told = false;
        while !file
            .try_lock_exclusive()
            .with_context(|| format!("locking {}", path.display()))?
        {
            let holder = holder(&mut file);
            if wait == Wait::No {
                bail!(
                    "another report run ({holder}) is building this book (it holds {}); \
                     try again when it has finished, or leave out --no-wait to wait for it",
                    path.display()
                );
            }
            if start.elapsed() > WAIT_LIMIT {
                bail!(
                    "waited {} s for another report run ({holder}), which still holds {}; \
                     if that process is stuck, end it",
                    WAIT_LIMIT.as_secs(),
                    path.display()
                );
            }
            if !told {
                eprintln!(
                    "waiting for another report run ({holder}), which holds {}",
                    path.display()
                );
                told = true;
            }
            std::thread::sleep(POLL);
        }
        write_pid(&mut file, &path)?;
        Ok(BookLock { _file: file })
    }
}

/// "process 1234", from the lock file, or a phrase saying it is unknown.
fn holder(file: &mut File) -> String {
    let mut text = String::new();
    let read = file.rewind().and_then(|()| file.read_to_string(&mut text));
    match read.ok().and_then(|_| text.trim().parse::<u32>().ok()) {
        Some(pid) => format!("process {pid}"),
        None => "a process that has not yet written its id".to_string(),
    }
}

fn write_pid(file: &mut File, path: &Path) -> Result<()> {
    file.set_len(0)
        .and_then(|()| file.rewind())
        .and_then(|()| writeln!(file, "{}", std::process::id()))
        .and_then(|()| file.flush())
        .with_context(|| format!("writing the process id into {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_fails_fast_naming_the_holder() {
        let dir = std::env::temp_dir().join(format!("xtask-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let held = BookLock::acquire(&dir, Wait::No).unwrap();
        let text = std::fs::read_to_string(dir.join(LOCK_FILE)).unwrap();
        assert_eq!(text.trim(), std::process::id().to_string());
        // A second open file description conflicts even within one process.
        let err = BookLock::acquire(&dir, Wait::No)
            .err()
            .expect("the lock is held");
        let err = format!("{err:#}");
        assert!(
            err.contains(&format!("process {}", std::process::id())) && err.contains(".lock"),
            "{err}"
        );
        drop(held);
        BookLock::acquire(&dir, Wait::No).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

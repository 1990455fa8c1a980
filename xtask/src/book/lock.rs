//! One report run at a time per book: an exclusive lock on the book's
//! directory itself.
//!
//! Two runs on the same book would otherwise interleave their writes of
//! `src/generated/`, `build/` and `.stage/`. A run takes the lock before it
//! touches anything (before it even repairs an interrupted predecessor) and
//! holds it until it exits; the operating system releases it when the
//! process ends, however it ends, so a killed run never leaves it stuck.
//!
//! The lock is `flock` on the directory, not on a file in it: a file can be
//! deleted or replaced while a run holds it, and the next run would lock the
//! new file and roll back the first run's live staging directory. The
//! directory cannot be swapped under a run without moving the whole book.
//! The holder writes its process id into [`LOCK_FILE`], so that a second run
//! can say whom it waits for; that file only informs.
//!
//! By default a second run waits, saying so, for at most [`WAIT_LIMIT`];
//! with `--no-wait` it fails at once.

use anyhow::{Context, Result, bail};
use fs4::fs_std::FileExt;
use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::Path;
use std::time::{Duration, Instant};

/// The file in the book directory that names the lock's holder. It stays
/// there between runs; deleting it loses only the name.
pub const LOCK_FILE: &str = ".lock";

/// How long a run waits for another to finish. A report takes about a
/// second, with `--pdf` up to Chromium's timeout; a holder that takes longer
/// than this is stuck and the waiting run says so.
pub const WAIT_LIMIT: Duration = Duration::from_secs(600);

/// How often a waiting run tries again.
const POLL: Duration = Duration::from_millis(50);

/// The held lock; dropping it (or exiting) releases it.
pub struct BookLock {
    _dir: File,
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
        let dir = File::open(book)
            .with_context(|| format!("opening the book directory {} to lock it", book.display()))?;
        let path = book.join(LOCK_FILE);
        let start = Instant::now();
        let mut told = false;
        while !dir
            .try_lock_exclusive()
            .with_context(|| format!("locking the book directory {}", book.display()))?
        {
            let holder = holder(&path);
            if wait == Wait::No {
                bail!(
                    "another report run ({holder}) is building the book {}; try again when it \
                     has finished, or leave out --no-wait to wait for it",
                    book.display()
                );
            }
            if start.elapsed() > WAIT_LIMIT {
                bail!(
                    "waited {} s for another report run ({holder}), which still holds the book \
                     {}; if that process is stuck, end it",
                    WAIT_LIMIT.as_secs(),
                    book.display()
                );
            }
            if !told {
                eprintln!(
                    "waiting for another report run ({holder}), which holds the book {}",
                    book.display()
                );
                told = true;
            }
            std::thread::sleep(POLL);
        }
        write_pid(&path)?;
        Ok(BookLock { _dir: dir })
    }
}

/// "process 1234", from the lock file, or a phrase saying it is unknown.
fn holder(path: &Path) -> String {
    let mut text = String::new();
    let read = File::open(path).and_then(|mut f| f.read_to_string(&mut text));
    match read.ok().and_then(|_| text.trim().parse::<u32>().ok()) {
        Some(pid) => format!("process {pid}"),
        None => "a process that has not written its id".to_string(),
    }
}

fn write_pid(path: &Path) -> Result<()> {
    OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .open(path)
        .and_then(|mut file| writeln!(file, "{}", std::process::id()))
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
            err.contains(&format!("process {}", std::process::id()))
                && err.contains(&dir.display().to_string()),
            "{err}"
        );
        drop(held);
        BookLock::acquire(&dir, Wait::No).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn deleting_the_holders_file_does_not_free_the_lock() {
        let dir = std::env::temp_dir().join(format!("xtask-lock-gone-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let held = BookLock::acquire(&dir, Wait::No).unwrap();
        std::fs::remove_file(dir.join(LOCK_FILE)).unwrap();
        let err = format!(
            "{:#}",
            BookLock::acquire(&dir, Wait::No)
                .err()
                .expect("the lock is still held")
        );
        assert!(
            err.contains("a process that has not written its id"),
            "{err}"
        );
        drop(held);
        BookLock::acquire(&dir, Wait::No).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

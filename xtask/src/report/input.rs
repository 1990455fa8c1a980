//! The run's input files, read before the book's lock is taken: the Spinbot
//! data file and `report.toml`.
//!
//! Each must be a regular file (a FIFO would block the run forever, a
//! device such as `/dev/zero` would never end) and no larger than its
//! limit, [`DATA_LIMIT`] or [`CONFIG_LIMIT`]. The file is opened without
//! blocking, and the kind and size are those of the file that was opened
//! (so a file swapped for a FIFO after a check is still refused). The read
//! itself stops one byte past the limit, so a file that grows while it is
//! read cannot take more memory than that. A refusal names the file, what
//! it is and the limit.

use crate::bench::units::bytes;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The largest Spinbot data file a run reads: 1 GiB, some 8 million
/// samples of twelve values, far beyond what the fits need.
pub const DATA_LIMIT: u64 = 1 << 30;

/// The largest `report.toml` a run reads: 1 MiB, thousands of times what
/// its few settings take.
pub const CONFIG_LIMIT: u64 = 1 << 20;

/// Why an input file was not read.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// Not a regular file.
    #[error("{what} {} is {kind}, not a regular file", .path.display())]
    NotRegular {
        what: &'static str,
        path: PathBuf,
        kind: &'static str,
    },
    /// Over its limit.
    #[error(
        "{what} {} is {size}, more than the {limit} a run reads",
        .path.display()
    )]
    TooLarge {
        what: &'static str,
        path: PathBuf,
        size: String,
        limit: String,
    },
    /// Opening or reading failed.
    #[error("cannot read {what} {}: {source}", .path.display())]
    Io {
        what: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl InputError {
    /// The file does not exist (a missing `report.toml` means defaults).
    pub fn is_not_found(&self) -> bool {
        matches!(self, InputError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound)
    }
}

/// What a file that is not a regular one is, in words.
fn kind(file_type: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if file_type.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if file_type.is_char_device() {
            return "a character device";
        }
        if file_type.is_block_device() {
            return "a block device";
        }
        if file_type.is_socket() {
            return "a socket";
        }
    }
    if file_type.is_dir() {
        "a directory"
    } else {
        "not a file"
    }
}

/// Opens `path` for reading without waiting for a writer (a FIFO).
fn open(path: &Path) -> std::io::Result<std::fs::File> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(nix::libc::O_NONBLOCK);
    }
    options.open(path)
}

/// The bytes of the regular file `path` (`what` names it in errors), at
/// most `limit` of them.
pub fn read(path: &Path, what: &'static str, limit: u64) -> Result<Vec<u8>, InputError> {
    let io = |source| InputError::Io {
        what,
        path: path.to_path_buf(),
        source,
    };
    let too_large = |size: u64, more: bool| InputError::TooLarge {
        what,
        path: path.to_path_buf(),
        size: if more {
            format!("over {}", bytes(size as f64))
        } else {
            bytes(size as f64)
        },
        limit: bytes(limit as f64),
    };
    let file = open(path).map_err(io)?;
    let metadata = file.metadata().map_err(io)?;
    if !metadata.is_file() {
        return Err(InputError::NotRegular {
            what,
            path: path.to_path_buf(),
            kind: kind(metadata.file_type()),
        });
    }
    if metadata.len() > limit {
        return Err(too_large(metadata.len(), false));
    }
    let mut content = Vec::with_capacity(metadata.len() as usize);
    file.take(limit + 1).read_to_end(&mut content).map_err(io)?;
    if content.len() as u64 > limit {
        return Err(too_large(limit, true));
    }
    Ok(content)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("xtask-input-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_regular_file_within_its_limit_is_read_whole() {
        let dir = scratch("regular");
        let file = dir.join("data.txt");
        std::fs::write(&file, "1 2 3\n").unwrap();
        assert_eq!(read(&file, "the data file", 6).unwrap(), b"1 2 3\n");
        let err = read(&file, "the data file", 5).unwrap_err().to_string();
        assert!(
            err.contains("data.txt") && err.contains("is 6 B, more than the 5 B a run reads"),
            "{err}"
        );
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_missing_file_is_told_apart() {
        let dir = scratch("missing");
        let err = read(&dir.join("absent"), "report.toml", CONFIG_LIMIT).unwrap_err();
        assert!(err.is_not_found(), "{err}");
        assert!(
            err.to_string().starts_with("cannot read report.toml "),
            "{err}"
        );
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn directories_and_devices_are_refused_by_kind() {
        let dir = scratch("kinds");
        let err = read(&dir, "the data file", DATA_LIMIT)
            .unwrap_err()
            .to_string();
        assert!(err.ends_with("is a directory, not a regular file"), "{err}");
        #[cfg(unix)]
        {
            let err = read(Path::new("/dev/zero"), "the data file", DATA_LIMIT)
                .unwrap_err()
                .to_string();
            assert_eq!(
                err,
                "the data file /dev/zero is a character device, not a regular file"
            );
        }
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_is_refused_without_waiting_for_a_writer() {
        let dir = scratch("fifo");
        let fifo = dir.join("pipe");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success());
        let start = std::time::Instant::now();
        let err = read(&fifo, "report.toml", CONFIG_LIMIT)
            .unwrap_err()
            .to_string();
        assert!(start.elapsed() < std::time::Duration::from_secs(1));
        assert!(
            err.ends_with("is a FIFO (named pipe), not a regular file"),
            "{err}"
        );
        std::fs::remove_dir_all(dir).unwrap();
    }
}

//! Stage outputs kept between runs, under a key of what they are computed from.
//!
//! A stage's outputs are a function of the code, which is this executable,
//! and of the inputs the stage declares (the Spinbot data file's bytes, say;
//! the DMP and ProMP stages declare none, their demonstrations are in the
//! code). After a stage succeeds, its [`Outputs`] are stored in
//! `<directory of this executable>/rlbook-cache/` (or in
//! [`CACHE_DIR_VARIABLE`]) under a key of both; a
//! later run with the same key loads them instead of computing them again,
//! which makes a report whose computations have not changed take about as
//! long as its book. `--recompute` computes every stage anyway (and stores
//! the new outputs).
//!
//! The executable is identified by its file's device, inode, length and
//! modification time: cargo links a new file for every build, so new code
//! never meets outputs of old code. Entries are written to a temporary
//! file and renamed into place, so a reader sees a whole entry or none. An
//! entry that cannot be read back exactly (cut short, edited, of another
//! format) counts as absent, and the stage is computed. The cache only
//! saves time: a failure to store an entry is a note, never an error. When
//! a stage stores an entry, its entries of other executables are removed,
//! and all but the newest [`KEPT_PER_STAGE`] of this one.

use crate::outputs::Outputs;
use anyhow::{Context, Result, bail};
use std::hash::{DefaultHasher, Hasher};
use std::io::Write;
use std::os::unix::fs::MetadataExt;
use std::path::PathBuf;
use std::time::{Duration, SystemTime};

/// The cache's directory, beside the executable.
pub const CACHE_DIR: &str = "rlbook-cache";

/// The environment variable naming another directory for the cache (the
/// tests give each sandbox its own).
pub const CACHE_DIR_VARIABLE: &str = "RLBOOK_CACHE_DIR";

/// The first line of every entry; a new layout gets a new number, so that
/// entries of the old one are read as absent.
const MAGIC: &[u8] = b"rlbook stage cache 1\n";

/// Entries kept per stage for this executable (one per data file in use,
/// as when the tests run the report on several).
pub const KEPT_PER_STAGE: usize = 8;

/// A temporary file older than this was left by a run that was killed
/// while storing, and is removed.
const STALE_TEMPORARY: Duration = Duration::from_secs(600);

/// Prefix of the temporary files entries are written to.
const TEMPORARY_PREFIX: &str = ".tmp-";

/// The 64-bit digest the keys are made of: SipHash of the bytes, each
/// piece preceded by its length so that pieces cannot run into each other.
/// Not a cryptographic hash: it tells builds and inputs apart, it does not
/// defend against someone forging an entry, who could edit the book as well.
#[derive(Default)]
pub struct Digest(DefaultHasher);

impl Digest {
    /// Adds one piece.
    pub fn piece(mut self, bytes: &[u8]) -> Self {
        self.0.write_usize(bytes.len());
        self.0.write(bytes);
        self
    }

    /// The digest of the pieces so far.
    pub fn finish(&self) -> u64 {
        self.0.finish()
    }
}

/// Where a stage's entry is stored: `<stage>-<executable>-<inputs>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Key {
    stage: String,
    exe: u64,
    inputs: u64,
}

impl Key {
    fn file_name(&self) -> String {
        format!("{}-{:016x}-{:016x}", self.stage, self.exe, self.inputs)
    }
}

/// The cache of one executable.
pub struct Cache {
    dir: PathBuf,
    exe: u64,
}

impl Cache {
    /// The cache of the running executable: in [`CACHE_DIR_VARIABLE`] if
    /// it is set, else beside the executable.
    pub fn of_this_exe() -> Result<Cache> {
        let exe = std::env::current_exe().context("locating this executable")?;
        let meta = std::fs::metadata(&exe)
            .with_context(|| format!("reading the metadata of {}", exe.display()))?;
        let modified = meta
            .modified()
            .ok()
            .and_then(|t| t.duration_since(SystemTime::UNIX_EPOCH).ok())
            .unwrap_or_default();
        let identity = Digest::default()
            .piece(exe.as_os_str().as_encoded_bytes())
            .piece(&meta.dev().to_le_bytes())
            .piece(&meta.ino().to_le_bytes())
            .piece(&meta.len().to_le_bytes())
            .piece(&modified.as_nanos().to_le_bytes())
            .finish();
        let dir = match std::env::var_os(CACHE_DIR_VARIABLE) {
            Some(dir) => PathBuf::from(dir),
            None => exe
                .parent()
                .context("the executable has no directory")?
                .join(CACHE_DIR),
        };
        Ok(Cache::at(dir, identity))
    }

    /// A cache in `dir` for the code identified by `exe`.
    pub fn at(dir: PathBuf, exe: u64) -> Cache {
        Cache { dir, exe }
    }

    /// The key of `stage` computed from `inputs` (digests or bytes).
    pub fn key(&self, stage: &str, inputs: &[&[u8]]) -> Key {
        let digest = inputs
            .iter()
            .fold(Digest::default().piece(stage.as_bytes()), |d, input| {
                d.piece(input)
            });
        Key {
            stage: stage.replace(|c: char| !c.is_ascii_alphanumeric(), "_"),
            exe: self.exe,
            inputs: digest.finish(),
        }
    }

    /// The outputs stored under `key`, if an entry is there and reads back whole.
    pub fn load(&self, key: &Key) -> Option<Outputs> {
        let bytes = std::fs::read(self.dir.join(key.file_name())).ok()?;
        decode(&bytes, key).ok()
    }

    /// Stores `outputs` under `key`, then removes the stage's old entries.
    pub fn store(&self, key: &Key, outputs: &Outputs) -> Result<()> {
        std::fs::create_dir_all(&self.dir)
            .with_context(|| format!("creating {}", self.dir.display()))?;
        let name = key.file_name();
        let temporary = self
            .dir
            .join(format!("{TEMPORARY_PREFIX}{name}-{}", std::process::id()));
        let write = || -> Result<()> {
            let mut file = std::fs::File::create(&temporary)?;
            file.write_all(&encode(key, outputs)?)?;
            std::fs::rename(&temporary, self.dir.join(&name))?;
            Ok(())
        };
        if let Err(e) = write() {
            let _ = std::fs::remove_file(&temporary);
            return Err(e.context(format!("writing {}", self.dir.join(&name).display())));
        }
        self.prune(key);
        Ok(())
    }

    /// Removes the entries of `key`'s stage that other executables stored,
    /// all but the newest [`KEPT_PER_STAGE`] of this one, and temporary
    /// files of killed runs. Entries another run removes first are skipped.
    fn prune(&self, key: &Key) {
        let Ok(entries) = std::fs::read_dir(&self.dir) else {
            return;
        };
        let prefix = format!("{}-", key.stage);
        let ours = format!("{prefix}{:016x}-", self.exe);
        let mut kept = Vec::new();
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let modified = entry.metadata().and_then(|m| m.modified()).ok();
            let age = modified.and_then(|m| m.elapsed().ok()).unwrap_or_default();
            if name.starts_with(TEMPORARY_PREFIX) {
                if age > STALE_TEMPORARY {
                    let _ = std::fs::remove_file(entry.path());
                }
            } else if name.starts_with(&ours) {
                kept.push((modified, entry.path()));
            } else if is_entry_of(&name, &prefix) {
                let _ = std::fs::remove_file(entry.path());
            }
        }
        kept.sort_by_key(|k| std::cmp::Reverse(k.0));
        for (_, path) in kept.into_iter().skip(KEPT_PER_STAGE) {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// Whether `name` is an entry of the stage whose names start with `prefix`
/// (and not of another stage whose name merely starts the same way).
fn is_entry_of(name: &str, prefix: &str) -> bool {
    name.strip_prefix(prefix).is_some_and(|rest| {
        let parts: Vec<&str> = rest.split('-').collect();
        parts.len() == 2
            && parts
                .iter()
                .all(|p| p.len() == 16 && p.bytes().all(|b| b.is_ascii_hexdigit()))
    })
}

/// The head of an entry: its key, the outputs without their files (`O` is
/// `&Outputs` when written, `Outputs` when read), and the files' names and
/// lengths, in the order their bytes follow.
#[derive(serde::Serialize, serde::Deserialize)]
struct Head<O> {
    key: String,
    outputs: O,
    files: Vec<(String, usize)>,
}

/// An entry: [`MAGIC`], the head's length as 8 bytes little-endian, the
/// head as JSON, then the files' bytes.
fn encode(key: &Key, outputs: &Outputs) -> Result<Vec<u8>> {
    let files = outputs.files();
    let head = Head {
        key: key.file_name(),
        outputs,
        files: files.iter().map(|(n, b)| (n.clone(), b.len())).collect(),
    };
    let head = serde_json::to_vec(&head)?;
    let mut bytes = Vec::with_capacity(
        MAGIC.len() + 8 + head.len() + files.values().map(Vec::len).sum::<usize>(),
    );
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&(head.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&head);
    for b in files.values() {
        bytes.extend_from_slice(b);
    }
    Ok(bytes)
}

/// Reads an entry back; any difference from what [`encode`] writes for
/// `key` is an error.
fn decode(bytes: &[u8], key: &Key) -> Result<Outputs> {
    let rest = bytes
        .strip_prefix(MAGIC)
        .context("not an entry of this format")?;
    let (len, rest) = rest.split_first_chunk::<8>().context("cut short")?;
    let len = usize::try_from(u64::from_le_bytes(*len))?;
    if len > rest.len() {
        bail!("cut short");
    }
    let (head, mut body) = rest.split_at(len);
    let head: Head<Outputs> = serde_json::from_slice(head)?;
    if head.key != key.file_name() {
        bail!("the entry of another key");
    }
    let mut outputs = head.outputs;
    for (name, len) in head.files {
        if len > body.len() {
            bail!("cut short");
        }
        let (file, tail) = body.split_at(len);
        outputs.file(&name, file.to_vec());
        body = tail;
    }
    if !body.is_empty() {
        bail!("bytes after the last file");
    }
    Ok(outputs)
}

/// The note beside a stage's timing line when its outputs were loaded.
pub const LOADED_NOTE: &str = "(kept: same code and inputs)";

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn outputs() -> Outputs {
        let mut out = Outputs::default();
        out.result("dmp", json!({"rmse": 0.1 + 0.2, "n": 3}))
            .unwrap();
        out.part("answers", "answers", json!({"a": "b"})).unwrap();
        out.file("t.md", b"| a |\n".to_vec());
        out.file("f.svg", b"<svg/>".to_vec());
        out
    }

    fn dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("rlbook-cache-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn a_stored_entry_loads_back_exactly() {
        let cache = Cache::at(dir("roundtrip"), 7);
        let key = cache.key("dmp", &[b"input"]);
        assert!(cache.load(&key).is_none());
        cache.store(&key, &outputs()).unwrap();
        let mut back = cache.load(&key).unwrap();
        assert_eq!(back.take_part("answers"), Some(json!({"a": "b"})));
        let (results, files) = outputs().into_parts().unwrap();
        let (results_back, files_back) = back.into_parts().unwrap();
        // `results.json` is among the files: its bytes are the same too.
        assert_eq!(files_back, files);
        assert_eq!(results_back.figures, results.figures);
        let _ = std::fs::remove_dir_all(&cache.dir);
    }

    #[test]
    fn keys_tell_code_stages_and_inputs_apart() {
        let (a, b) = (Cache::at(dir("keys"), 1), Cache::at(dir("keys"), 2));
        let k = a.key("dmp", &[b"ab", b"c"]);
        assert_ne!(k, b.key("dmp", &[b"ab", b"c"]));
        assert_ne!(k, a.key("promp", &[b"ab", b"c"]));
        assert_ne!(k, a.key("dmp", &[b"a", b"bc"]));
        assert_eq!(k, a.key("dmp", &[b"ab", b"c"]));
    }

    #[test]
    fn a_damaged_entry_is_absent() {
        let cache = Cache::at(dir("damaged"), 3);
        let key = cache.key("promp", &[]);
        cache.store(&key, &outputs()).unwrap();
        let path = cache.dir.join(key.file_name());
        let whole = std::fs::read(&path).unwrap();
        for cut in [0, MAGIC.len() + 3, whole.len() / 2, whole.len() - 1] {
            std::fs::write(&path, &whole[..cut]).unwrap();
            assert!(cache.load(&key).is_none(), "cut at {cut}");
        }
        let mut longer = whole.clone();
        longer.push(b'x');
        std::fs::write(&path, &longer).unwrap();
        assert!(cache.load(&key).is_none());
        // The entry of one key renamed to another's name is not taken for it.
        let other = cache.key("promp", &[b"other"]);
        std::fs::write(cache.dir.join(other.file_name()), &whole).unwrap();
        assert!(cache.load(&other).is_none());
        let _ = std::fs::remove_dir_all(&cache.dir);
    }

    #[test]
    fn storing_removes_entries_of_other_code_and_the_oldest_of_this_one() {
        let d = dir("prune");
        let old = Cache::at(d.clone(), 1);
        let old_key = old.key("pendulum", &[]);
        old.store(&old_key, &outputs()).unwrap();
        let other_stage = old.key("pendulum_x", &[]);
        old.store(&other_stage, &outputs()).unwrap();
        let new = Cache::at(d.clone(), 2);
        let keys: Vec<Key> = (0..KEPT_PER_STAGE + 2)
            .map(|i| new.key("pendulum", &[&i.to_le_bytes()]))
            .collect();
        for k in &keys {
            new.store(k, &outputs()).unwrap();
            // Modification times must differ for "newest" to mean something.
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(new.load(&old_key).is_none(), "other code's entry removed");
        assert!(
            old.load(&other_stage).is_some(),
            "another stage's entry stays"
        );
        let present = keys.iter().filter(|k| new.load(k).is_some()).count();
        assert_eq!(present, KEPT_PER_STAGE);
        assert!(new.load(keys.last().unwrap()).is_some());
        assert!(new.load(&keys[0]).is_none());
        let _ = std::fs::remove_dir_all(&d);
    }
}

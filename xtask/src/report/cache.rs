//! Stage outputs kept between runs, under a key of what they are computed from.
//!
//! A stage's outputs are a function of the code and of the inputs the stage
//! declares (the Spinbot data file's bytes, say; the DMP and ProMP stages
//! declare none, their demonstrations are in the code). After a stage
//! succeeds, its [`Outputs`] are stored in
//! `<directory of this executable>/rlbook-cache/` (or in
//! [`CACHE_DIR_VARIABLE`]) under a key of both; a later run with the same
//! key loads them instead of computing them again, which makes a report
//! whose computations have not changed take about as long as its book.
//! `--recompute` computes every stage anyway (and stores the new outputs);
//! the bench neither loads nor stores ([`Use`]). The PDFs of `--pdf` are
//! kept here the same way, each as the one file of an entry
//! ([`crate::book::pdf`]).
//!
//! The code is identified by [`BUILD_ID`], which the build script makes
//! from the bytes of the sources, `Cargo.lock`, the compilation's target,
//! profile and flags, and the compiler; so every edit and every other
//! compiler gives another key, and a file's times do not count. Beside it
//! go what the build cannot see: on Linux the version of the C library
//! whose libm computes `sin` and `exp`, and the CPU features that libm
//! picks its routines by (a target directory may be copied to another
//! machine).
//!
//! Entries are written to a temporary file and renamed into place, so a
//! reader sees a whole entry or none. An entry carries a digest of its
//! bytes; one that cannot be read back exactly (cut short, edited, of
//! another format, not a regular file, naming a file outside `generated/`)
//! counts as absent, and the stage is computed. The cache only saves time:
//! a failure to store an entry is a note, never an error. Each stage keeps
//! its [`KEPT_PER_STAGE`] most recently used entries, whichever build
//! stored them.

use crate::report::outputs::Outputs;
use anyhow::{Context, Result, bail};
use std::hash::{DefaultHasher, Hasher};
use std::io::{Read, Write};
use std::path::{Component, Path, PathBuf};
use std::time::{Duration, SystemTime};

/// The cache's directory, beside the executable.
pub const CACHE_DIR: &str = "rlbook-cache";

/// The environment variable naming another directory for the cache (the
/// tests give each sandbox its own); empty means unset.
pub const CACHE_DIR_VARIABLE: &str = "RLBOOK_CACHE_DIR";

/// The first line of every entry; a new layout gets a new number, so that
/// entries of the old one are read as absent.
const MAGIC: &[u8] = b"rlbook stage cache 2\n";

/// Entries kept per stage: one per data file or build in use (a debug and
/// a release build sharing [`CACHE_DIR_VARIABLE`], say).
pub const KEPT_PER_STAGE: usize = 4;

/// An entry longer than this is not read (the entries of a 10⁵-sample log
/// are tens of megabytes).
const MAX_ENTRY_BYTES: u64 = 1 << 30;

/// A temporary file older than this was left by a run that was killed
/// while storing, and is removed.
const STALE_TEMPORARY: Duration = Duration::from_secs(600);

/// Prefix of the temporary files entries are written to.
const TEMPORARY_PREFIX: &str = ".tmp-";

/// The note beside a stage's timing line when its outputs were loaded.
pub const LOADED_NOTE: &str = "(kept: same code and inputs)";

/// How a run uses the cache.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Use {
    /// Loads current entries and stores new ones (the default).
    LoadAndStore,
    /// Computes every stage and stores its outputs (`--recompute`).
    StoreOnly,
    /// Neither loads nor stores (the bench, which times the computations).
    Off,
}

/// The 64-bit digest the keys and the entries' checks are made of: std's
/// `DefaultHasher` (SipHash today; its algorithm may change between Rust
/// releases, which are other compilers and so other [`BUILD_ID`]s), each piece
/// preceded by its length so that pieces cannot run into each other. Not a
/// cryptographic hash: it tells builds, inputs and damaged entries apart,
/// it does not stop someone who forges an entry.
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

/// Where a stage's entry is stored: `<stage>-<code>-<inputs>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Key {
    stage: String,
    code: u64,
    inputs: u64,
}

impl Key {
    fn file_name(&self) -> String {
        format!("{}-{:016x}-{:016x}", self.stage, self.code, self.inputs)
    }
}

/// The id of this build, made by the build script (`xtask/build.rs`): a
/// digest of the sources of both crates, their manifests, `Cargo.lock`, the
/// compilation's target, profile and flags, and the compiler.
pub const BUILD_ID: &str = env!("RLBOOK_BUILD_ID");

/// What decides the results of libm's `exp`, `sin` and their kin beyond
/// the build: glibc's version, and the CPU features it picks among FMA,
/// FMA4, AVX and SSE2 builds of them by. FMA4 (AMD's, bit 16 of ECX in
/// CPUID leaf 0x8000_0001) is not among std's detectable features.
fn libm_identity() -> Vec<u8> {
    let mut identity = Vec::new();
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        unsafe extern "C" {
            safe fn gnu_get_libc_version() -> *const std::ffi::c_char;
        }
        // SAFETY: glibc returns a pointer to a static NUL-terminated string.
        let version = unsafe { std::ffi::CStr::from_ptr(gnu_get_libc_version()) };
        identity.extend_from_slice(version.to_bytes());
    }
    #[cfg(target_arch = "x86_64")]
    {
        let fma4 = std::arch::x86_64::__cpuid(0x8000_0001).ecx >> 16 & 1 == 1;
        let features = [
            std::arch::is_x86_feature_detected!("fma"),
            std::arch::is_x86_feature_detected!("avx"),
            std::arch::is_x86_feature_detected!("avx2"),
            std::arch::is_x86_feature_detected!("avx512f"),
            fma4,
        ];
        identity.extend(features.map(u8::from));
    }
    identity
}

/// The digest of the code this process runs: [`BUILD_ID`] and
/// [`libm_identity`].
fn code_identity() -> u64 {
    Digest::default()
        .piece(BUILD_ID.as_bytes())
        .piece(&libm_identity())
        .finish()
}

/// The cache of one build of the code.
pub struct Cache {
    dir: PathBuf,
    code: u64,
}

impl Cache {
    /// The cache of the running build: in [`CACHE_DIR_VARIABLE`] if it is
    /// set and not empty, else beside the executable.
    pub fn of_this_exe() -> Result<Cache> {
        let exe = std::env::current_exe().context("locating this executable")?;
        let dir = match std::env::var_os(CACHE_DIR_VARIABLE).filter(|d| !d.is_empty()) {
            Some(dir) => PathBuf::from(dir),
            None => exe
                .parent()
                .context("the executable has no directory")?
                .join(CACHE_DIR),
        };
        Ok(Cache::at(dir, code_identity()))
    }

    /// A cache in `dir` for the code identified by `code`.
    pub fn at(dir: PathBuf, code: u64) -> Cache {
        Cache { dir, code }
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
            code: self.code,
            inputs: digest.finish(),
        }
    }

    /// The outputs stored under `key`, if an entry is there and reads back
    /// whole; a hit marks the entry as just used.
    pub fn load(&self, key: &Key) -> Option<Outputs> {
        // Only a regular file: a link is not followed, and a FIFO put in an
        // entry's place is not opened (its open would wait for a writer).
        // A swap between this look and the open is not guarded against: who
        // can write here can replace the executable too.
        let path = self.dir.join(key.file_name());
        if !std::fs::symlink_metadata(&path).ok()?.is_file() {
            return None;
        }
        let file = std::fs::File::open(&path).ok()?;
        let meta = file.metadata().ok()?;
        if !meta.is_file() || meta.len() > MAX_ENTRY_BYTES {
            return None;
        }
        let mut bytes = Vec::with_capacity(usize::try_from(meta.len()).ok()?);
        (&file).take(meta.len()).read_to_end(&mut bytes).ok()?;
        let outputs = decode(&bytes, key).ok()?;
        // Eviction goes by use; a read-only cache just keeps its times.
        let _ = file.set_modified(SystemTime::now());
        Some(outputs)
    }

    /// Stores `outputs` under `key`, then removes the stage's least
    /// recently used entries beyond [`KEPT_PER_STAGE`].
    pub fn store(&self, key: &Key, outputs: &Outputs) -> Result<()> {
        std::fs::create_dir_all(&self.dir)
            .with_context(|| format!("creating {}", self.dir.display()))?;
        let name = key.file_name();
        let nanos = SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let temporary = self.dir.join(format!(
            "{TEMPORARY_PREFIX}{name}-{}-{nanos:x}",
            std::process::id()
        ));
        let bytes = encode(key, outputs)?;
        let written = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temporary)
            .and_then(|mut file| file.write_all(&bytes))
            .with_context(|| format!("writing {}", temporary.display()));
        let stored = written.and_then(|()| {
            std::fs::rename(&temporary, self.dir.join(&name))
                .with_context(|| format!("renaming {} to {name}", temporary.display()))
        });
        if stored.is_err() {
            let _ = std::fs::remove_file(&temporary);
        }
        stored?;
        self.prune(key);
        Ok(())
    }

    /// Removes the entries of `key`'s stage beyond the [`KEPT_PER_STAGE`]
    /// most recently used, and temporary files of killed runs. Entries
    /// another run removes first are skipped.
    fn prune(&self, key: &Key) {
        let Ok(entries) = std::fs::read_dir(&self.dir) else {
            return;
        };
        let prefix = format!("{}-", key.stage);
        let mut kept = Vec::new();
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let modified = entry.metadata().and_then(|m| m.modified()).ok();
            let age = modified.and_then(|m| m.elapsed().ok()).unwrap_or_default();
            if name.starts_with(TEMPORARY_PREFIX) {
                if age > STALE_TEMPORARY {
                    let _ = std::fs::remove_file(entry.path());
                }
            } else if is_entry_of(&name, &prefix) {
                kept.push((modified, entry.path()));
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

/// An entry: [`MAGIC`], the digest of what follows it and the head's
/// length (8 bytes each, little-endian), the head as JSON, then the files'
/// bytes.
fn encode(key: &Key, outputs: &Outputs) -> Result<Vec<u8>> {
    let files = outputs.files();
    let head = Head {
        key: key.file_name(),
        outputs,
        files: files.iter().map(|(n, b)| (n.clone(), b.len())).collect(),
    };
    let head = serde_json::to_vec(&head)?;
    let body: usize = files.values().map(Vec::len).sum();
    let mut bytes = Vec::with_capacity(MAGIC.len() + 16 + head.len() + body);
    bytes.extend_from_slice(MAGIC);
    // The digest's place, filled in once the bytes it covers are written.
    let digest_at = bytes.len();
    bytes.extend_from_slice(&[0; 8]);
    bytes.extend_from_slice(&(head.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&head);
    for b in files.values() {
        bytes.extend_from_slice(b);
    }
    let digest = Digest::default().piece(&bytes[digest_at + 8..]).finish();
    bytes[digest_at..digest_at + 8].copy_from_slice(&digest.to_le_bytes());
    Ok(bytes)
}

/// Whether `name` is a plain relative path, which stays below `generated/`.
fn is_plain_relative(name: &str) -> bool {
    !name.is_empty()
        && Path::new(name)
            .components()
            .all(|c| matches!(c, Component::Normal(_)))
}

/// Reads an entry back; any difference from what [`encode`] writes for
/// `key` is an error.
fn decode(bytes: &[u8], key: &Key) -> Result<Outputs> {
    let rest = bytes
        .strip_prefix(MAGIC)
        .context("not an entry of this format")?;
    let (digest, rest) = rest.split_first_chunk::<8>().context("cut short")?;
    if u64::from_le_bytes(*digest) != Digest::default().piece(rest).finish() {
        bail!("its bytes are not the ones stored");
    }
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
        if !is_plain_relative(&name) || outputs.files().contains_key(&name) {
            bail!("a file name that is not a plain relative path, or twice: {name:?}");
        }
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

    /// The build script, whose `build_id` is tested here.
    mod build_script {
        #![allow(dead_code)]
        include!(concat!(env!("CARGO_MANIFEST_DIR"), "/build.rs"));
    }

    /// A workspace holding `files` (path, text) in a fresh directory.
    fn workspace(name: &str, files: &[(&str, &str)]) -> PathBuf {
        let ws = dir(name);
        for (path, text) in files {
            let path = ws.join(path);
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(path, text).unwrap();
        }
        ws
    }

    #[test]
    fn the_build_id_changes_with_the_sources_flags_and_compiler_only() {
        const FILES: [(&str, &str); 7] = [
            ("Cargo.toml", "[workspace]"),
            ("Cargo.lock", "version = 4"),
            ("src/lib.rs", "pub fn f() -> f64 { 1.0 }"),
            ("xtask/Cargo.toml", "[package]"),
            ("xtask/build.rs", "fn main() {}"),
            ("xtask/src/main.rs", "fn main() {}"),
            ("book/src/dmp.md", "# DMP"),
        ];
        let ws = workspace("build-id", &FILES);
        let flags = |value: Option<&str>| [("CARGO_ENCODED_RUSTFLAGS", value.map(String::from))];
        let id_with = |flags: &[(&str, Option<String>)], compiler: &[u8]| {
            build_script::build_id(&ws, flags, compiler).unwrap()
        };
        let id = || id_with(&flags(Some("")), b"rustc 1").0;
        let (first, hashed) = id_with(&flags(Some("")), b"rustc 1");
        let hashed: Vec<_> = hashed
            .iter()
            .map(|f| f.strip_prefix(&ws).unwrap())
            .collect();
        let sources: Vec<&Path> = FILES[..6].iter().map(|(p, _)| Path::new(p)).collect();
        assert_eq!(hashed, sources, "every source file, and no chapter");

        // A copy elsewhere, a file's times, a chapter: the same id.
        let copy = workspace("build-id-copy", &FILES);
        let (copied, _) = build_script::build_id(&copy, &flags(Some("")), b"rustc 1").unwrap();
        assert_eq!(copied, first, "a copy of the workspace");
        let lib = ws.join("src/lib.rs");
        let old = SystemTime::UNIX_EPOCH + Duration::from_secs(1);
        std::fs::File::options()
            .write(true)
            .open(&lib)
            .unwrap()
            .set_modified(old)
            .unwrap();
        std::fs::write(ws.join("book/src/dmp.md"), "# Other words").unwrap();
        assert_eq!(id(), first, "times and chapters");

        // The flags, an unset variable, the compiler: other ids.
        assert_ne!(
            id_with(&flags(Some("-Ctarget-cpu=native")), b"rustc 1").0,
            first
        );
        assert_ne!(
            id_with(&flags(None), b"rustc 1").0,
            first,
            "unset is not empty"
        );
        assert_ne!(id_with(&flags(Some("")), b"rustc 2").0, first);

        // One byte of a source, a new file, a renamed one: other ids.
        std::fs::write(&lib, "pub fn f() -> f64 { 2.0 }").unwrap();
        assert_ne!(id(), first, "an edit");
        std::fs::write(&lib, FILES[2].1).unwrap();
        assert_eq!(id(), first, "the edit undone");
        let added = ws.join("xtask/src/new.rs");
        std::fs::write(&added, "").unwrap();
        assert_ne!(id(), first, "a new file");
        std::fs::remove_file(&added).unwrap();
        std::fs::rename(&lib, ws.join("src/other.rs")).unwrap();
        assert_ne!(id(), first, "a file renamed");
        let _ = std::fs::remove_dir_all(&ws);
        let _ = std::fs::remove_dir_all(&copy);
    }

    #[test]
    fn the_code_identity_is_the_build_id_of_this_build() {
        assert_eq!(BUILD_ID.len(), 16, "{BUILD_ID}");
        assert!(
            BUILD_ID.bytes().all(|b| b.is_ascii_hexdigit()),
            "{BUILD_ID}"
        );
        assert_eq!(code_identity(), code_identity(), "the same in one process");
        let other_build = Digest::default()
            .piece(b"0000000000000000")
            .piece(&libm_identity())
            .finish();
        assert_ne!(code_identity(), other_build);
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
        // One byte changed, in the head's numbers or in a file: same length,
        // other bytes.
        for (within, at, to) in [(&b"\"n\":3"[..], 4, b'4'), (b"<svg/>", 4, b'.')] {
            let start = whole
                .windows(within.len())
                .position(|w| w == within)
                .unwrap_or_else(|| panic!("{}", String::from_utf8_lossy(within)));
            let mut edited = whole.clone();
            edited[start + at] = to;
            std::fs::write(&path, &edited).unwrap();
            assert!(
                cache.load(&key).is_none(),
                "{}",
                String::from_utf8_lossy(within)
            );
        }
        std::fs::write(&path, &whole).unwrap();
        assert!(cache.load(&key).is_some(), "the whole entry loads again");
        // The entry of one key renamed to another's name is not taken for it.
        let other = cache.key("promp", &[b"other"]);
        std::fs::write(cache.dir.join(other.file_name()), &whole).unwrap();
        assert!(cache.load(&other).is_none());
        let _ = std::fs::remove_dir_all(&cache.dir);
    }

    #[test]
    fn an_entry_naming_a_file_outside_generated_is_absent() {
        let cache = Cache::at(dir("escape"), 4);
        let key = cache.key("dmp", &[]);
        for name in ["../../escaped.txt", "/tmp/escaped.txt", "a/../../b", ""] {
            let mut out = outputs();
            out.file(name, b"x".to_vec());
            cache.store(&key, &out).unwrap();
            assert!(cache.load(&key).is_none(), "{name:?}");
        }
        let _ = std::fs::remove_dir_all(&cache.dir);
    }

    #[test]
    #[cfg(unix)]
    fn a_fifo_or_a_link_in_an_entrys_place_is_absent_at_once() {
        let cache = Cache::at(dir("special"), 5);
        let key = cache.key("pendulum", &[]);
        cache.store(&key, &outputs()).unwrap();
        let path = cache.dir.join(key.file_name());
        let whole = cache.dir.join("whole");
        std::fs::rename(&path, &whole).unwrap();
        std::os::unix::fs::symlink(&whole, &path).unwrap();
        assert!(cache.load(&key).is_none(), "a link is not followed");
        std::fs::remove_file(&path).unwrap();
        let made = std::process::Command::new("mkfifo").arg(&path).status();
        assert!(made.unwrap().success(), "mkfifo {}", path.display());
        let started = std::time::Instant::now();
        assert!(cache.load(&key).is_none(), "a FIFO is not read");
        assert!(
            started.elapsed() < Duration::from_secs(5),
            "no wait for a writer"
        );
        let _ = std::fs::remove_dir_all(&cache.dir);
    }

    #[test]
    fn each_stage_keeps_its_most_recently_used_entries_whoever_stored_them() {
        let d = dir("prune");
        let other_build = Cache::at(d.clone(), 1);
        let its_key = other_build.key("pendulum", &[]);
        other_build.store(&its_key, &outputs()).unwrap();
        let other_stage = other_build.key("pendulum_x", &[]);
        other_build.store(&other_stage, &outputs()).unwrap();
        let this_build = Cache::at(d.clone(), 2);
        let keys: Vec<Key> = (0..KEPT_PER_STAGE + 2)
            .map(|i| this_build.key("pendulum", &[&i.to_le_bytes()]))
            .collect();
        let pause = || std::thread::sleep(Duration::from_millis(20));
        pause();
        this_build.store(&keys[0], &outputs()).unwrap();
        // Shared by two builds: the other build's entry stays while it is among the newest.
        assert!(other_build.load(&its_key).is_some());
        for k in &keys[1..] {
            pause();
            this_build.store(k, &outputs()).unwrap();
            // The first key is used after every store: it is never the oldest.
            pause();
            assert!(this_build.load(&keys[0]).is_some());
        }
        assert!(
            other_build.load(&its_key).is_none(),
            "least recently used: removed"
        );
        assert!(
            other_build.load(&other_stage).is_some(),
            "another stage's entry stays"
        );
        let present: Vec<bool> = keys.iter().map(|k| this_build.load(k).is_some()).collect();
        assert_eq!(present.iter().filter(|p| **p).count(), KEPT_PER_STAGE);
        assert!(present[0] && present[KEPT_PER_STAGE + 1] && !present[1]);
        let _ = std::fs::remove_dir_all(&d);
    }
}

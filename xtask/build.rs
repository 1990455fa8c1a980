// The build id: a digest of what the xtask's code is made of, which the
// stage cache keys its entries on. It covers the bytes of the two crates'
// sources, their manifests and `Cargo.lock` (which pins every dependency's
// sources by checksum), what cargo says about this compilation (target,
// profile, optimization, flags, compiler path), and the bytes of this build
// script's own executable, which is compiled again, with another standard
// library inside, by every other compiler. The script reads files and its
// environment only: it starts no process and reaches no network. Every file
// it hashes is named to cargo with `rerun-if-changed`, so an edit runs it
// again and the id is always that of the sources being compiled.
//
// The stage cache's tests include this file to test `build_id`, so it has
// no inner attributes and its `main` may go unused there.

use std::hash::{DefaultHasher, Hasher};
use std::path::{Path, PathBuf};

/// The variable the id reaches the crate through (`env!`).
const BUILD_ID_VARIABLE: &str = "RLBOOK_BUILD_ID";

/// The files and folders, relative to the workspace, that the code is
/// compiled from. The chapters in `book/src` are not among them: the
/// library includes them as documentation only.
const SOURCES: [&str; 7] = [
    "Cargo.toml",
    "Cargo.lock",
    ".cargo/config.toml",
    "src",
    "xtask/Cargo.toml",
    "xtask/build.rs",
    "xtask/src",
];

/// The variables in which cargo describes this compilation to the script.
const COMPILATION: [&str; 9] = [
    "TARGET",
    "HOST",
    "PROFILE",
    "OPT_LEVEL",
    "DEBUG",
    "CARGO_ENCODED_RUSTFLAGS",
    "CARGO_CFG_TARGET_FEATURE",
    "RUSTC",
    "RUSTC_WRAPPER",
];

/// Adds one piece to `hasher`, preceded by its length so that pieces
/// cannot run into each other.
fn piece(hasher: &mut DefaultHasher, bytes: &[u8]) {
    hasher.write_usize(bytes.len());
    hasher.write(bytes);
}

/// The regular files at or below `path`, in order of their paths.
fn files_below(path: &Path, found: &mut Vec<PathBuf>) -> std::io::Result<()> {
    if path.is_dir() {
        let mut entries = std::fs::read_dir(path)?
            .map(|e| e.map(|e| e.path()))
            .collect::<std::io::Result<Vec<_>>>()?;
        entries.sort();
        for entry in entries {
            files_below(&entry, found)?;
        }
    } else if path.is_file() {
        found.push(path.to_path_buf());
    }
    Ok(())
}

/// The id of the code compiled from `workspace`'s [`SOURCES`] with the
/// `compilation` variables' values by the compiler that built `compiler`
/// (this script's executable), and the files it hashed. A file is hashed
/// by its path relative to `workspace` and its bytes, so a copy of the
/// workspace elsewhere has the same id, and a file's times do not count.
pub fn build_id(
    workspace: &Path,
    compilation: &[(&str, Option<String>)],
    compiler: &[u8],
) -> std::io::Result<(u64, Vec<PathBuf>)> {
    let mut hasher = DefaultHasher::new();
    let mut files = Vec::new();
    for source in SOURCES {
        files_below(&workspace.join(source), &mut files)?;
    }
    for file in &files {
        let relative = file.strip_prefix(workspace).unwrap_or(file);
        piece(&mut hasher, relative.as_os_str().as_encoded_bytes());
        piece(&mut hasher, &std::fs::read(file)?);
    }
    for (name, value) in compilation {
        piece(&mut hasher, name.as_bytes());
        // An unset variable differs from an empty one.
        match value {
            Some(v) => piece(&mut hasher, &[b"=".as_slice(), v.as_bytes()].concat()),
            None => piece(&mut hasher, b""),
        }
    }
    piece(&mut hasher, compiler);
    Ok((hasher.finish(), files))
}

fn main() {
    let manifest = std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let workspace = Path::new(&manifest)
        .parent()
        .expect("the xtask is a folder of the workspace");
    let compilation: Vec<_> = COMPILATION
        .iter()
        .map(|&name| (name, std::env::var(name).ok()))
        .collect();
    let exe = std::env::current_exe().expect("the build script knows its executable");
    let compiler = std::fs::read(&exe).expect("the build script reads its executable");
    let (id, files) = build_id(workspace, &compilation, &compiler).expect("the sources read");
    // The folders too, so that a file added to one runs the script again.
    for source in SOURCES {
        let path = workspace.join(source);
        if path.exists() {
            println!("cargo:rerun-if-changed={}", path.display());
        }
    }
    for file in files {
        println!("cargo:rerun-if-changed={}", file.display());
    }
    println!("cargo:rustc-env={BUILD_ID_VARIABLE}={id:016x}");
}

//! `report.toml` in the workspace root: who hands the report in, which
//! data it is computed from, and whether every run prints the PDFs.
//!
//! ```toml
//! [student]
//! name = "Ada"
//! surname = "Lovelace"
//! id = "1815"
//!
//! [data]
//! # The Spinbot data file of Problem 2.1, relative to this file.
//! spinbot = "course/spinbotdata.txt"
//!
//! [pdf]
//! # Print the submission and the whole book on every run.
//! enabled = true
//! ```
//!
//! Every key is optional; an unknown key is an error (a typo would otherwise
//! be ignored silently).

use crate::report::input;
use crate::report::student::Student;
use anyhow::{Context, Result};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The file's name in the workspace root.
pub const REPORT_TOML: &str = "report.toml";

/// What errors call the file.
const SETTINGS_FILE: &str = "the settings file";

/// `[data]`: the input files.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Data {
    /// The Spinbot data file, as written (relative to `report.toml`).
    pub spinbot: Option<PathBuf>,
}

/// `[pdf]`: the PDFs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pdf {
    /// Print the PDFs on every run, as `--pdf` does.
    #[serde(default)]
    pub enabled: bool,
}

/// The whole of `report.toml`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    #[serde(default)]
    pub student: Student,
    #[serde(default)]
    pub data: Data,
    #[serde(default)]
    pub pdf: Pdf,
    /// The directory holding the file, against which its paths are resolved.
    #[serde(skip)]
    pub dir: PathBuf,
}

impl Config {
    /// Reads the file if it exists (else everything is default); a malformed
    /// file is an error naming it.
    pub fn from_file(path: &Path) -> Result<Config> {
        let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let bytes = match input::read(path, SETTINGS_FILE, input::CONFIG_LIMIT) {
            Ok(bytes) => bytes,
            Err(e) if e.is_not_found() => {
                return Ok(Config {
                    dir,
                    ..Config::default()
                });
            }
            Err(e) => return Err(e.into()),
        };
        let text = String::from_utf8(bytes)
            .with_context(|| format!("{} is not valid: it is not UTF-8", path.display()))?;
        let mut config: Config =
            toml::from_str(&text).with_context(|| format!("{} is not valid", path.display()))?;
        config.dir = dir;
        Ok(config)
    }

    /// `[data] spinbot`, resolved against the file's directory, with the
    /// path as written.
    pub fn spinbot_data(&self) -> Option<(PathBuf, &Path)> {
        let written = self.data.spinbot.as_deref()?;
        Some((self.dir.join(written), written))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_student_and_data_and_rejects_unknown_keys() {
        let dir = std::env::temp_dir().join(format!("xtask-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(REPORT_TOML);
        std::fs::write(
            &p,
            "[student]\nname = \"Grace\"\n[data]\nspinbot = \"in/spin.txt\"\n[pdf]\nenabled = true\n",
        )
        .unwrap();
        let c = Config::from_file(&p).unwrap();
        assert_eq!(c.student.name, "Grace");
        assert!(c.pdf.enabled);
        let (resolved, written) = c.spinbot_data().unwrap();
        assert_eq!(resolved, dir.join("in/spin.txt"));
        assert_eq!(written, Path::new("in/spin.txt"));
        for typo in ["[student]\nnmae = \"Grace\"\n", "[data]\nspinbt = \"x\"\n"] {
            std::fs::write(&p, typo).unwrap();
            let err = format!("{:#}", Config::from_file(&p).unwrap_err());
            assert!(
                err.contains(REPORT_TOML) && err.contains("unknown field"),
                "{err}"
            );
        }
        let absent = Config::from_file(&dir.join("absent.toml")).unwrap();
        assert_eq!(absent.student, Student::default());
        assert!(absent.spinbot_data().is_none());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

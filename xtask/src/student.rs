//! `report.toml`: who hands the report in (the title page's name, surname
//! and ID number) and whether every run prints the PDFs.
//!
//! The homework asks for them on the first page. They come from
//! `report.toml` in the workspace root, overridden by command-line options;
//! a missing value stays a blank field, never a made-up or someone else's name.

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The student's details; empty strings are blanks.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Student {
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub surname: String,
    #[serde(default)]
    pub id: String,
}

/// The report's settings file, in the workspace root.
pub const REPORT_TOML: &str = "report.toml";

/// `report.toml`: who hands the report in, and whether every run prints the PDFs.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    /// `[student]`: the title page's fields.
    #[serde(default)]
    pub student: Student,
    /// `[pdf]`.
    #[serde(default)]
    pub pdf: PdfSettings,
}

/// `[pdf]` of `report.toml`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdfSettings {
    /// Print the PDFs on every run, as `--pdf` does.
    #[serde(default)]
    pub enabled: bool,
}

impl Settings {
    /// Reads the file, if it exists; a malformed file is an error naming it.
    pub fn from_file(path: &Path) -> Result<Settings> {
        if !path.exists() {
            return Ok(Settings::default());
        }
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        toml::from_str(&text).with_context(|| format!("{} is not valid", path.display()))
    }
}

impl Student {
    /// The PDFs' author: `Name Surname, ID`, or a request to fill it in.
    pub fn author(&self) -> String {
        let name = [self.name.trim(), self.surname.trim()]
            .iter()
            .filter(|s| !s.is_empty())
            .copied()
            .collect::<Vec<_>>()
            .join(" ");
        match (name.is_empty(), self.id.trim()) {
            (true, "") => format!("(no name: fill in [student] of {REPORT_TOML})"),
            (true, id) => id.to_string(),
            (false, "") => name,
            (false, id) => format!("{name}, {id}"),
        }
    }

    /// Replaces the values given on the command line.
    pub fn with_overrides(
        mut self,
        name: Option<&str>,
        surname: Option<&str>,
        id: Option<&str>,
    ) -> Student {
        for (field, value) in [
            (&mut self.name, name),
            (&mut self.surname, surname),
            (&mut self.id, id),
        ] {
            if let Some(v) = value {
                *field = v.trim().to_string();
            }
        }
        self
    }

    /// The title page's fields: the value, HTML-escaped, or a blank to fill in.
    pub fn fields(&self) -> serde_json::Value {
        let show = |v: &str| {
            if v.trim().is_empty() {
                "<span class=\"blank-field\"></span>".to_string()
            } else {
                v.replace('&', "&amp;")
                    .replace('<', "&lt;")
                    .replace('>', "&gt;")
            }
        };
        serde_json::json!({
            "name": show(&self.name),
            "surname": show(&self.surname),
            "id": show(&self.id),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_values_are_blank_fields_and_options_override() {
        let s = Student::default().with_overrides(Some("Ada"), None, Some(" 123 "));
        let f = s.fields();
        assert_eq!(f["name"], "Ada");
        assert_eq!(f["id"], "123");
        assert!(f["surname"].as_str().unwrap().contains("blank-field"));
        let s = Student::default().with_overrides(Some("<b>"), None, None);
        assert_eq!(s.fields()["name"], "&lt;b&gt;");
    }

    #[test]
    fn the_author_is_name_surname_and_id() {
        let s = Student::default().with_overrides(Some("Ada"), Some("Lovelace"), Some("1815"));
        assert_eq!(s.author(), "Ada Lovelace, 1815");
        assert!(Student::default().author().contains(REPORT_TOML));
    }

    #[test]
    fn reads_the_file_and_rejects_unknown_keys() {
        let dir = std::env::temp_dir().join(format!("xtask-student-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("report.toml");
        std::fs::write(&p, "[student]\nname = \"Grace\"\n[pdf]\nenabled = true\n").unwrap();
        assert_eq!(Settings::from_file(&p).unwrap().student.name, "Grace");
        assert!(Settings::from_file(&p).unwrap().pdf.enabled);
        std::fs::write(&p, "[student]\nnmae = \"Grace\"\n").unwrap();
        let err = format!("{:#}", Settings::from_file(&p).unwrap_err());
        assert!(err.contains("report.toml") && err.contains("nmae"), "{err}");
        assert_eq!(
            Settings::from_file(&dir.join("absent.toml")).unwrap(),
            Settings::default()
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

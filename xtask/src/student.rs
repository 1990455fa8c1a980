//! Who hands the report in: the title page's name, surname and ID number.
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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ReportToml {
    #[serde(default)]
    student: Student,
}

impl Student {
    /// Reads `[student]` of the file, if it exists; a malformed file is an error.
    pub fn from_file(path: &Path) -> Result<Student> {
        if !path.exists() {
            return Ok(Student::default());
        }
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let parsed: ReportToml =
            toml::from_str(&text).with_context(|| format!("{} is not valid", path.display()))?;
        Ok(parsed.student)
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
    fn reads_the_file_and_rejects_unknown_keys() {
        let dir = std::env::temp_dir().join(format!("xtask-student-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("report.toml");
        std::fs::write(&p, "[student]\nname = \"Grace\"\n").unwrap();
        assert_eq!(Student::from_file(&p).unwrap().name, "Grace");
        std::fs::write(&p, "[student]\nnmae = \"Grace\"\n").unwrap();
        let err = format!("{:#}", Student::from_file(&p).unwrap_err());
        assert!(err.contains("report.toml") && err.contains("nmae"), "{err}");
        assert_eq!(
            Student::from_file(&dir.join("absent.toml")).unwrap(),
            Student::default()
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

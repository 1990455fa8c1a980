//! `report.toml`: who hands the report in (the title page's name, surname
//! and ID number) and whether every run prints the PDFs.
//!
//! The homework asks for them on the first page. They come from
//! `[student]` of `report.toml` (read by `crate::report::config`), overridden by
//! command-line options; a missing value stays a blank field, never a
//! made-up or someone else's name. The values are kept as written: the
//! title page escapes them (`{{res meta.student.name field}}`), so a name
//! may hold any text.

use serde::{Deserialize, Serialize};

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

impl Student {
    /// The PDFs' author: `Name Surname, ID`, or empty when none is given (a
    /// submission names nobody rather than a placeholder).
    pub fn author(&self) -> String {
        let name = [self.name.trim(), self.surname.trim()]
            .iter()
            .filter(|s| !s.is_empty())
            .copied()
            .collect::<Vec<_>>()
            .join(" ");
        match (name.is_empty(), self.id.trim()) {
            (true, "") => String::new(),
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_author_is_name_surname_and_id() {
        let s = Student::default().with_overrides(Some("Ada"), Some("Lovelace"), Some("1815"));
        assert_eq!(s.author(), "Ada Lovelace, 1815");
        assert_eq!(Student::default().author(), "");
        let id_only = Student::default().with_overrides(None, None, Some("1815"));
        assert_eq!(id_only.author(), "1815");
    }

    #[test]
    fn options_override_and_values_stay_as_written() {
        let s = Student::default().with_overrides(Some("<b>|$x$ {{"), None, Some(" 123 "));
        assert_eq!(s.name, "<b>|$x$ {{");
        assert_eq!(s.surname, "");
        assert_eq!(s.id, "123");
        let json = serde_json::to_value(&s).unwrap();
        assert_eq!(json["name"], "<b>|$x$ {{");
    }
}

//! Tables of the report, written as Markdown.
//!
//! Every table the book shows from a computation (the learned parameters of
//! Problem 2.1 e, the model comparison, the per-variant tables of the DMP,
//! ProMP and pendulum chapters, the bench) is one [`Table`]: headings with
//! their alignment and rows of cells that are already Markdown (numbers
//! written by [`crate::exhibits::prose`], symbols as `$…$`). The preprocessor
//! numbers and captions it where a chapter places it.

/// How a column's cells line up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// Text: left, the Markdown default.
    Left,
    /// Numbers: right, so their digits line up.
    Right,
}

/// A table: an id (its file is `generated/<id>.md`), headings and rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Stable identifier, used for the file name.
    pub id: String,
    /// Heading and alignment of every column.
    pub columns: Vec<(String, Align)>,
    /// The cells, one row per entry, as many cells as columns.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// An empty table with the given id.
    pub fn new(id: &str) -> Self {
        Table {
            id: id.to_string(),
            columns: Vec::new(),
            rows: Vec::new(),
        }
    }

    /// Adds a column.
    pub fn column(mut self, heading: &str, align: Align) -> Self {
        self.columns.push((heading.to_string(), align));
        self
    }

    /// Adds a row; it has as many cells as the table has columns.
    pub fn push(&mut self, cells: Vec<String>) {
        debug_assert_eq!(cells.len(), self.columns.len(), "table `{}`", self.id);
        self.rows.push(cells);
    }

    /// The table as a GitHub-flavoured Markdown table; empty when it has no
    /// rows (a table that does not apply to these data).
    pub fn to_markdown(&self) -> String {
        if self.rows.is_empty() {
            return String::new();
        }
        let line = |cells: &mut dyn Iterator<Item = &str>| {
            let mut s = String::from("|");
            for c in cells {
                s.push(' ');
                s.push_str(c);
                s.push_str(if c.is_empty() { "|" } else { " |" });
            }
            s.push('\n');
            s
        };
        let mut out = line(&mut self.columns.iter().map(|(h, _)| h.as_str()));
        out.push_str(&line(&mut self.columns.iter().map(|(_, a)| match a {
            Align::Left => "---",
            Align::Right => "---:",
        })));
        for row in &self.rows {
            out.push_str(&line(&mut row.iter().map(String::as_str)));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_has_headings_alignment_and_rows() {
        let mut t = Table::new("t")
            .column("name", Align::Left)
            .column("value", Align::Right);
        t.push(vec!["a".into(), "1.5".into()]);
        t.push(vec!["b".into(), String::new()]);
        assert_eq!(
            t.to_markdown(),
            "| name | value |\n| --- | ---: |\n| a | 1.5 |\n| b | |\n"
        );
    }

    #[test]
    fn a_table_without_rows_writes_nothing() {
        assert_eq!(Table::new("t").column("x", Align::Left).to_markdown(), "");
    }
}

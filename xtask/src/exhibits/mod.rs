//! What the book shows besides its chapters' words: each topic's figures
//! and tables, made from the library's typed results.
//!
//! Each topic module ([`dmp`], …) has an `exhibits` function, the figures
//! and tables of its chapter in chapter order, and, where its chapter needs
//! them, a `prose` function: the short names and labels (a variant's goal,
//! an effect's name) its chapter takes from `results.json`, laid over the
//! serialized results with [`overlay`]. Every sentence is the chapter's own,
//! chosen there by conditions on the results' facts. The means of presentation are shared: [`plot`]
//! draws figures as SVG and CSV, [`table`] writes tables, [`prose`] writes
//! numbers the way the sentences print them, and [`Exhibits`] holds what a
//! chapter shows, in its order.

pub mod dmp;
pub mod pendulum;
pub mod plot;
pub mod promp;
pub mod prose;
pub mod spinbot;
pub mod table;

use plot::Figure;
use serde_json::Value;
use table::Table;

/// A figure whose picture is drawn by other means than [`Figure::to_svg`]
/// (the pendulum's stick figures and animations): the SVG, and the data
/// behind it as a figure without layers, for its id, caption and CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct Drawing {
    /// Id, caption and the columns written as CSV; draws nothing itself.
    pub data: Figure,
    /// The picture.
    pub svg: String,
    /// For an animation: the strip of still frames that print shows instead.
    pub frames: Option<String>,
}

/// What a chapter shows besides its numbers: figures, drawings and tables,
/// in the order the chapter shows them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Exhibits {
    /// Line plots, drawn by [`Figure::to_svg`].
    pub figures: Vec<Figure>,
    /// Pictures drawn otherwise.
    pub drawings: Vec<Drawing>,
    /// Tables, written as Markdown.
    pub tables: Vec<Table>,
}

impl Exhibits {
    /// Adds the exhibits of `other` after those of `self`.
    pub fn extend(&mut self, other: Exhibits) {
        self.figures.extend(other.figures);
        self.drawings.extend(other.drawings);
        self.tables.extend(other.tables);
    }

    /// The figure with this id.
    pub fn figure(&self, id: &str) -> Option<&Figure> {
        self.figures.iter().find(|f| f.id == id)
    }
}

/// Lays `top` over `base`: objects key by key (recursively), arrays item by
/// item, anything else replaced. The words a topic adds to its results go
/// where the results put the numbers they speak of.
pub fn overlay(base: &mut Value, top: Value) {
    match (base, top) {
        (Value::Object(base), Value::Object(top)) => {
            for (key, value) in top {
                match base.get_mut(&key) {
                    Some(slot) => overlay(slot, value),
                    None => {
                        base.insert(key, value);
                    }
                }
            }
        }
        (Value::Array(base), Value::Array(top)) => {
            for (i, value) in top.into_iter().enumerate() {
                match base.get_mut(i) {
                    Some(slot) => overlay(slot, value),
                    None => base.push(value),
                }
            }
        }
        (base, top) => *base = top,
    }
}

#[cfg(test)]
mod tests {
    use super::overlay;
    use serde_json::json;

    #[test]
    fn an_overlay_adds_keys_at_every_depth_and_keeps_the_rest() {
        let mut base = json!({"a": 1, "rows": [{"x": 1}, {"x": 2}], "n": {"k": true}});
        overlay(
            &mut base,
            json!({"v": "s", "rows": [{"label": "one"}, {"label": "two"}], "n": {"k": false}}),
        );
        assert_eq!(
            base,
            json!({
                "a": 1, "v": "s", "n": {"k": false},
                "rows": [{"x": 1, "label": "one"}, {"x": 2, "label": "two"}]
            })
        );
    }
}

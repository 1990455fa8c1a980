//! The presentation layer: figures, numbers in prose, and the short answers.
//!
//! Every homework question (2.1 a–g, 2.2 a–i) is answered in the book by a
//! short answer, figures and sentences that judge a result. The topic
//! modules compute; this module turns their numbers into what the reader
//! sees: [`plot`] draws figures as SVG and CSV, [`table`] writes tables,
//! [`prose`] writes numbers the way the sentences print them, and
//! [`answers`] chooses the sentence that opens each question. Each topic's
//! report hands the book its [`Exhibits`]: the figures, drawings and tables
//! it built from its own results.

pub mod plot;
pub mod prose;
pub mod table;

use plot::Figure;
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

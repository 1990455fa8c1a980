//! The presentation layer: figures, numbers in prose, and the short answers.
//!
//! Every homework question (2.1 a–g, 2.2 a–i) is answered in the book by a
//! short answer, figures and sentences that judge a result. The topic
//! modules compute; this module turns their numbers into what the reader
//! sees: [`plot`] draws figures as SVG and CSV, [`prose`] writes numbers the
//! way the sentences print them, and [`answers`] chooses the sentence that
//! opens each question.

pub mod answers;
pub mod plot;
pub mod prose;

//! The ProMP chapter's exhibits (Problem 2.2 f–i): the basis, the three
//! fits and the conditioning as figures, and the fits' table
//! ([`figures`]), all from [`rlbook::promp::homework`]'s results. The
//! chapter's words, and the facts of the results that choose among them,
//! are in `book/src/promp.md` and [`rlbook::promp::results`].

mod figures;

use super::Exhibits;
use rlbook::promp::ProMpResults;

/// The figures and the table of the chapter, in chapter order.
pub fn exhibits(report: &ProMpResults) -> Exhibits {
    figures::exhibits(report)
}

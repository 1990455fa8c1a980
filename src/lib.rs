//! # rlbook
//!
//! The mathematics behind the report on Robot Learning homework 2: least-squares
//! learning of the Spinbot's inverse dynamics (Problem 2.1), Dynamic Movement
//! Primitives on the double-link pendulum (Problem 2.2 a–e) and Probabilistic
//! Movement Primitives (Problem 2.2 f–i). The crate does no I/O beyond parsing
//! text it is handed, and it returns numbers, series and facts, never
//! words of the book: the `xtask` crate runs it, draws the figures and
//! tables, writes the sentences and builds the book.
//!
//! The modules follow the homework: [`spinbot`] for Problem 2.1, [`dmp`],
//! [`promp`] and [`pendulum`] for Problem 2.2 and beyond; [`course`] holds
//! the bit-faithful reproductions of the course's Python that make the
//! demonstrations, [`linalg`] the decompositions and least squares they all
//! share, [`error`] the shape and parameter errors they share, [`stats`]
//! the statistics they measure with, and [`parallel`] the one budget of
//! threads every parallel section draws from.

pub mod course;
pub mod dmp;
pub mod error;
pub mod linalg;
pub mod parallel;
pub mod pendulum;
pub mod promp;
pub mod spinbot;
pub mod stats;

/// Problem 2.1, model learning; the chapter's code blocks run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../book/src/model-learning.md")]
pub struct ModelLearningChapter;

/// Beyond 2.1 f–g, the model comparison; the chapter's code blocks run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../book/src/model-comparison.md")]
pub struct ModelComparisonChapter;

/// Problem 2.2 a–e, DMPs; the chapter's code blocks run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../book/src/dmp.md")]
pub struct DmpChapter;

/// Problem 2.2 f–i, ProMPs; the chapter's code blocks run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../book/src/promp.md")]
pub struct PrompChapter;

/// Beyond 2.2, the DMPs on the simulated pendulum; the chapter's code blocks run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../book/src/pendulum.md")]
pub struct PendulumChapter;

/// The appendix on the demonstrations; its code blocks run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../book/src/demonstrations.md")]
pub struct DemonstrationsChapter;

/// The appendix on how the cost grows; its code blocks run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../book/src/bench.md")]
pub struct BenchChapter;

//! Independent pieces of work spread over the machine's cores: the book's
//! pages are checked, its chapters processed and the report's stages run
//! through the library's one budget of threads ([`rlbook::parallel`]), the
//! same the stages' own simulations and fits draw from, so that together
//! they never run more busy threads than there are cores.

pub use rlbook::parallel::{Task, map, run};

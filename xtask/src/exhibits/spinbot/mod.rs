//! The Spinbot chapters' exhibits and words: Problem 2.1's figures, tables
//! and judging sentences ([`learning`]) and those of the model comparison
//! and the forward model ([`comparison`]), from the typed results of
//! [`rlbook::spinbot`], and what its topics share: the symbols and units of
//! the forces and accelerations, and the figure of a logged signal against
//! a model's prediction.

pub mod comparison;
pub mod learning;

use crate::exhibits::plot::{Figure, Style};

/// The forces and torques u1, u2, u3 in the chapters' TeX, and their units.
pub const FORCE_SYMBOLS: [&str; 3] = ["$u_1$", "$u_2$", "$u_3$"];
pub const FORCE_UNITS: [&str; 3] = ["N", "N\u{a0}m", "N"];
/// The joint accelerations in TeX, and their units.
pub const ACCELERATION_SYMBOLS: [&str; 3] = ["$\\ddot q_1$", "$\\ddot q_2$", "$\\ddot q_3$"];
pub const ACCELERATION_UNITS: [&str; 3] = ["m/s²", "rad/s²", "m/s²"];

/// A figure of one joint: a logged signal (solid) and a model's prediction
/// of it (dashed), over the samples' times. "Logged", not "measured": the
/// shipped file is a simulation's log. The forces of Problem 2.1 f and
/// the forward model's accelerations are drawn this way.
pub fn measured_vs_predicted(
    id: &str,
    title: &str,
    y_label: &str,
    t: Vec<f64>,
    (measured, predicted): (Vec<f64>, Vec<f64>),
    model: &str,
) -> Figure {
    Figure::new(id, title, "t [s]", y_label, t)
        .line("logged", measured, "logged", Style::solid(0))
        .line("predicted", predicted, model, Style::dashed(2))
}

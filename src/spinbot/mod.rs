//! The Spinbot 2000 of Problem 2.1: its logged data, our simulation of it,
//! and the models learned from it.
//!
//! Problem 2.1 asks for a model of the robot's inverse dynamics learned by
//! least squares from 100 logged samples (2.1 c–f) and for ideas that improve
//! on it (2.1 f–g). [`data`] parses the log, [`sim`] simulates the robot that
//! makes the data file we ship, [`learning`] answers 2.1 c–f, and
//! [`comparison`] scores better inverse models and a forward model by
//! cross-validation.
//!
//! # References
//!
//! * *Robot Learning*, homework 2, TU Darmstadt, winter semester 2017/18
//!   (the Spinbot and its model).
//! * C. H. An, C. G. Atkeson and J. M. Hollerbach, *Model-Based Control of a
//!   Robot Manipulator*, MIT Press, 1988 (identifying inertial parameters by
//!   least squares).
//! * D. Nguyen-Tuong and J. Peters, "Model learning for robot control: a
//!   survey", Cognitive Processing 12(4), 2011 (inverse and forward models).

pub mod comparison;
pub mod data;
pub mod learning;
pub mod sim;

use crate::report::plot::{Figure, Style};

/// The forces and torques u1, u2, u3 in the chapters' TeX, and their units.
pub(crate) const FORCE_SYMBOLS: [&str; 3] = ["$u_1$", "$u_2$", "$u_3$"];
pub(crate) const FORCE_UNITS: [&str; 3] = ["N", "N m", "N"];
/// The joint accelerations in TeX, and their units.
pub(crate) const ACCELERATION_SYMBOLS: [&str; 3] = ["$\\ddot q_1$", "$\\ddot q_2$", "$\\ddot q_3$"];
pub(crate) const ACCELERATION_UNITS: [&str; 3] = ["m/s²", "rad/s²", "m/s²"];

/// A figure of one joint: a logged signal (solid) and a model's prediction
/// of it (dashed), over the samples' times. The forces of Problem 2.1 f and
/// the forward model's accelerations are drawn this way.
pub(crate) fn measured_vs_predicted(
    id: &str,
    title: &str,
    y_label: &str,
    t: Vec<f64>,
    (measured, predicted): (Vec<f64>, Vec<f64>),
    model: &str,
) -> Figure {
    Figure::new(id, title, "t [s]", y_label, t)
        .line("measured", measured, "measured", Style::solid(0))
        .line("predicted", predicted, model, Style::dashed(2))
}

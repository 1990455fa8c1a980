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

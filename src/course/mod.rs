//! Bit-faithful reproductions of the course's Python support code.
//!
//! Problem 2.2 trains DMPs and ProMPs on demonstrations that the course makes
//! with NumPy and SciPy. So that every figure is the one a grader expects,
//! this module reproduces, bit for bit, the pieces those generators use:
//! NumPy's `arange` and legacy random generator ([`numpy`]), SciPy's
//! not-a-knot cubic spline ([`spline`]), and the demonstrations themselves
//! ([`imitation`]). Nothing here is a method of the homework; it is the
//! homework's input.
//!
//! # References
//!
//! * C. de Boor, *A Practical Guide to Splines*, Springer, 1978 (the
//!   not-a-knot condition).
//! * M. Matsumoto and T. Nishimura, "Mersenne Twister", ACM TOMACS 8(1),
//!   1998 (NumPy's legacy generator).

pub mod imitation;
pub mod numpy;
pub mod spline;

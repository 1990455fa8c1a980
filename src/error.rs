//! The errors several topics share: a length that differs from the one
//! required ([`ShapeError`]) and a scalar parameter outside its range
//! ([`ParameterError`]). The DMP, pendulum and model-comparison errors wrap
//! them transparently (`#[error(transparent)]`, `#[from]`), so a shape or a
//! parameter is reported in the same words whichever topic checks it. Each
//! topic keeps its own variants for what only it can get wrong. No homework
//! question of its own.

/// The rule of [`ParameterError::positive`].
pub const POSITIVE: &str = "positive and finite";

/// Two things that must have the same length do not.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{what}: expected length {expected}, found {found}")]
pub struct ShapeError {
    /// What was measured, in words.
    pub what: &'static str,
    /// Required length.
    pub expected: usize,
    /// Actual length.
    pub found: usize,
}

/// A scalar parameter is non-finite or outside its range.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("parameter `{name}` = {value} is not valid: it must be {rule}")]
pub struct ParameterError {
    /// Which parameter.
    pub name: &'static str,
    /// Its value.
    pub value: f64,
    /// What it must be, completing "it must be …" ([`POSITIVE`], say).
    pub rule: &'static str,
}

impl ParameterError {
    /// Accepts a finite, strictly positive parameter ([`POSITIVE`]) and gives it back.
    pub fn positive(name: &'static str, value: f64) -> Result<f64, Self> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(Self {
                name,
                value,
                rule: POSITIVE,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dmp::DmpError;
    use crate::linalg::LinalgError;
    use crate::pendulum::PendulumError;
    use crate::promp::ProMpError;
    use crate::spinbot::comparison::ComparisonError;
    use crate::spinbot::data::{DataError, DataErrorKind, TooLarge};
    use crate::spinbot::learning::ModelError;
    use std::error::Error;

    /// The messages of `e` and of every source below it, outermost first:
    /// what anyhow's alternate format (`{:#}`) joins with ": ".
    fn chain(e: &(dyn Error + 'static)) -> Vec<String> {
        std::iter::successors(Some(e), |&e| e.source())
            .map(|e| e.to_string())
            .collect()
    }

    fn linalg() -> LinalgError {
        LinalgError::NonFinite {
            what: "the test matrix",
            row: 0,
            column: 1,
            value: f64::NAN,
        }
    }

    const SHAPE: ShapeError = ShapeError {
        what: "q",
        expected: 2,
        found: 1,
    };

    fn parameter() -> ParameterError {
        ParameterError::positive("tau", -1.0).unwrap_err()
    }

    #[test]
    fn the_shared_errors_say_what_is_wrong() {
        assert_eq!(SHAPE.to_string(), "q: expected length 2, found 1");
        assert_eq!(
            parameter().to_string(),
            "parameter `tau` = -1 is not valid: it must be positive and finite"
        );
        assert_eq!(ParameterError::positive("tau", 0.5), Ok(0.5));
        for bad in [0.0, f64::NAN, f64::INFINITY] {
            assert!(ParameterError::positive("tau", bad).is_err());
        }
    }

    /// A transparent variant's chain is the inner error's message alone.
    #[test]
    fn transparent_wrappers_print_the_inner_message_once() {
        let too_large = TooLarge {
            row: "q1",
            sample: 3,
            value: 1e60,
        };
        let wrapped: Vec<(Box<dyn Error>, String)> = vec![
            (Box::new(DmpError::from(SHAPE)), SHAPE.to_string()),
            (
                Box::new(DmpError::from(parameter())),
                parameter().to_string(),
            ),
            (Box::new(DmpError::Numerics(linalg())), linalg().to_string()),
            (Box::new(PendulumError::from(SHAPE)), SHAPE.to_string()),
            (
                Box::new(PendulumError::from(parameter())),
                parameter().to_string(),
            ),
            (
                Box::new(ProMpError::Numerics(linalg())),
                linalg().to_string(),
            ),
            (
                Box::new(ModelError::Numerics(linalg())),
                linalg().to_string(),
            ),
            (
                Box::new(ModelError::TooLarge(too_large.clone())),
                too_large.to_string(),
            ),
            (
                Box::new(ComparisonError::TooLarge(too_large.clone())),
                too_large.to_string(),
            ),
            (Box::new(ComparisonError::from(SHAPE)), SHAPE.to_string()),
        ];
        for (e, inner) in &wrapped {
            assert_eq!(chain(e.as_ref()), std::slice::from_ref(inner));
        }
    }

    /// A variant with context prints only the context; the inner message
    /// follows once, as its source.
    #[test]
    fn a_wrapper_with_context_gives_the_inner_error_as_its_source() {
        let dmp = PendulumError::from(DmpError::Numerics(linalg()));
        assert_eq!(
            chain(&dmp),
            ["DMP reference".to_string(), linalg().to_string()]
        );
        let nested = PendulumError::from(DmpError::from(SHAPE));
        assert_eq!(
            chain(&nested),
            ["DMP reference".to_string(), SHAPE.to_string()]
        );
        let numerics = ComparisonError::Numerics {
            model: "Gaussian process",
            error: linalg(),
        };
        assert_eq!(
            chain(&numerics),
            [
                "the Gaussian process cannot be fitted".to_string(),
                linalg().to_string()
            ]
        );
        // A data error's kind is part of its message, not a source.
        let data = DataError {
            file: "f.txt".to_string(),
            line: 2,
            column: 3,
            kind: DataErrorKind::WrongRowCount { found: 11 },
        };
        assert_eq!(chain(&data).len(), 1);
    }
}

//! The few pieces of NumPy the course's generators rely on, reproduced bit
//! for bit: `arange` for the time grids and the legacy `RandomState`
//! (MT19937 with NumPy's integer seeding, 53-bit doubles and the polar
//! Gaussian method with its cached second value).

use rand_mt::Mt;

/// Time step of both course grids, s.
pub const DT: f64 = 0.002;

/// `numpy.arange(start, stop, step)` for floats, as NumPy computes it.
///
/// The length is `ceil((stop - start) / step)` (empty when that is not
/// positive). NumPy writes element 0 as `start`, element 1 as
/// `start + step`, and then fills element k ≥ 2 as `start + k * delta` with
/// `delta = (start + step) - start`, which can differ from `step` in the last
/// bit. This function does the same, so it agrees with NumPy element by
/// element, not just to rounding.
///
/// # Panics
///
/// If `step` is zero or any argument is not finite (NumPy raises there too).
#[must_use]
pub fn arange(start: f64, stop: f64, step: f64) -> Vec<f64> {
    assert!(
        start.is_finite() && stop.is_finite() && step.is_finite() && step != 0.0,
        "arange needs finite arguments and a non-zero step"
    );
    let len = ((stop - start) / step).ceil();
    if len <= 0.0 {
        return Vec::new();
    }
    // Lengths are small here; `as` saturates for absurd values, and `collect`
    // would then fail to allocate rather than misbehave.
    let len = len as usize;
    let second = start + step;
    let delta = second - start;
    (0..len)
        .map(|k| match k {
            0 => start,
            1 => second,
            _ => start + (k as f64) * delta,
        })
        .collect()
}

/// The DMP part's grid, `arange(dt, 3.0 - dt, dt)`: 1499 points,
/// 0.002 … 2.998 s (the last one is 1 ulp below 2.998). Its length comes from `ceil(1498.0000000000002)`.
#[must_use]
pub fn dmp_time_grid() -> Vec<f64> {
    arange(DT, 3.0 - DT, DT)
}

/// The ProMP part's grid, `arange(dt, 3.0, dt)`: 1499 points,
/// 0.002 … 2.998 s (here `(3.0 - dt) / dt` is exactly 1499).
#[must_use]
pub fn promp_time_grid() -> Vec<f64> {
    arange(DT, 3.0, DT)
}

/// Rejected pairs after which [`RandomState::standard_normal`] gives up.
pub const GAUSS_ATTEMPTS: usize = 1000;

/// NumPy's legacy generator `numpy.random.RandomState`, for the two draws
/// the course makes.
#[derive(Debug, Clone)]
pub struct RandomState {
    mt: Mt,
    /// The second value of the last polar pair, when not yet handed out.
    cached_gauss: Option<f64>,
}

impl RandomState {
    /// `RandomState(seed)` / `numpy.random.seed(seed)` with an integer seed.
    ///
    /// NumPy's legacy integer seeding is MT19937's `init_genrand` (Knuth's
    /// linear recurrence over the 624 words; not `init_by_array`), which is
    /// what `rand_mt::Mt::new` does. Seeding clears the cached Gaussian.
    #[must_use]
    pub fn new(seed: u32) -> Self {
        Self {
            mt: Mt::new(seed),
            cached_gauss: None,
        }
    }

    /// `random_sample()`: a double in [0, 1) with 53 random bits, made as
    /// NumPy makes it from two 32-bit outputs `a`, `b`:
    /// `((a >> 5) * 2^26 + (b >> 6)) / 2^53`.
    pub fn random_sample(&mut self) -> f64 {
        let a = f64::from(self.mt.next_u32() >> 5);
        let b = f64::from(self.mt.next_u32() >> 6);
        (a * 67_108_864.0 + b) / 9_007_199_254_740_992.0
    }

    /// `standard_normal()` / one value of `randn`: NumPy's legacy `gauss`.
    ///
    /// # Panics
    /// After [`GAUSS_ATTEMPTS`] rejected pairs in a row, which a working
    /// generator never produces.
    ///
    /// Polar (Marsaglia) method: draw `x1, x2` uniform in (-1, 1) until
    /// `0 < r2 = x1² + x2² < 1`, set `f = sqrt(-2 ln r2 / r2)`, return
    /// `f * x2` and keep `f * x1` for the next call.
    pub fn standard_normal(&mut self) -> f64 {
        if let Some(g) = self.cached_gauss.take() {
            return g;
        }
        // A pair is accepted with probability π/4; 1000 rejections in a row
        // (probability 10⁻⁶⁷²) would mean the generator itself is broken.
        for _ in 0..GAUSS_ATTEMPTS {
            let x1 = 2.0 * self.random_sample() - 1.0;
            let x2 = 2.0 * self.random_sample() - 1.0;
            let r2 = x1 * x1 + x2 * x2;
            if r2 < 1.0 && r2 != 0.0 {
                let f = (-2.0 * r2.ln() / r2).sqrt();
                self.cached_gauss = Some(f * x1);
                return f * x2;
            }
        }
        panic!("the Mersenne Twister gave {GAUSS_ATTEMPTS} points outside the unit disc in a row")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arange_lengths_and_values() {
        assert_eq!(arange(0.0, 1.0, 0.25), vec![0.0, 0.25, 0.5, 0.75]);
        assert!(arange(1.0, 1.0, 0.1).is_empty());
        assert!(arange(1.0, 0.0, 0.1).is_empty());
        assert_eq!(arange(3.0, 0.0, -1.0), vec![3.0, 2.0, 1.0]);
        // ceil: 0.5 / 0.2 = 2.5 gives 3 points.
        assert_eq!(arange(0.0, 0.5, 0.2).len(), 3);
    }

    #[test]
    fn arange_uses_recomputed_delta_like_numpy() {
        // np.arange(1.0, 2.0, 0.1): here (1.0 + 0.1) - 1.0 != 0.1, and NumPy's
        // element 5 is 1.0 + 5 * 0.10000000000000009 = 1.5000000000000004.
        let delta = (1.0_f64 + 0.1) - 1.0;
        assert_ne!(delta, 0.1);
        let a = arange(1.0, 2.0, 0.1);
        assert_eq!(a.len(), 10);
        assert_eq!(a[1], 1.0 + 0.1);
        assert_eq!(a[5], 1.0 + 5.0 * delta);
        assert_eq!(a[5], 1.500_000_000_000_000_4);
    }

    #[test]
    fn course_grids() {
        for t in [dmp_time_grid(), promp_time_grid()] {
            assert_eq!(t.len(), 1499);
            assert_eq!(t[0], 0.002);
            assert_eq!(t[1150], 2.302);
            // The last point prints as 2.998 but is 2.998 - 1 ulp.
            assert_eq!(t[1498], 2.997_999_999_999_999_8);
            // With start = step = 0.002 the recomputed delta is exactly dt,
            // so every element is dt + k * dt.
            for (k, &tk) in t.iter().enumerate() {
                assert_eq!(tk, DT + k as f64 * DT);
            }
        }
        assert_eq!((3.0 - DT - DT) / DT, 1_498.000_000_000_000_2);
        assert_eq!(dmp_time_grid(), promp_time_grid());
    }

    #[test]
    fn seed_10_first_normals() {
        // np.random.seed(10); np.random.randn(4)
        let mut rs = RandomState::new(10);
        let z: Vec<f64> = (0..4).map(|_| rs.standard_normal()).collect();
        assert_eq!(
            z,
            vec![
                1.331_586_504_129_518,
                0.715_278_974_398_405_5,
                -1.545_400_292_111_268_2,
                -0.008_383_849_928_522_256,
            ]
        );
    }

    #[test]
    fn random_sample_matches_numpy() {
        // np.random.RandomState(0).random_sample(3)
        let mut rs = RandomState::new(0);
        let u: Vec<f64> = (0..3).map(|_| rs.random_sample()).collect();
        assert_eq!(
            u,
            vec![
                0.548_813_503_927_324_8,
                0.715_189_366_372_419_5,
                0.602_763_376_071_643_9,
            ]
        );
    }
}

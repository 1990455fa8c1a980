//! Axis scales: the decimals a tick needs, the power of ten an axis is
//! counted in, tick labels, the thinning of long series to what a pixel
//! column shows, and the simplification of a drawn line to the points that
//! change it by more than a fraction of a pixel (Douglas and Peucker 1973).

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::{MAX_DRAWN_POINTS, Range, WIDTH};

/// Decimals that write every tick plotters puts on `range` (asking for
/// `ticks` of them) exactly: the fewest, up to 9, at which each tick value
/// reads as itself.
pub(super) fn decimals((lo, hi): Range, ticks: usize) -> usize {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return 0;
    }
    let points = RangedCoordf64::from(lo..hi).key_points(ticks);
    let step = points
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(hi - lo, f64::min);
    (0..9)
        .find(|&d| {
            let unit = 10f64.powi(d as i32);
            points
                .iter()
                .all(|p| ((p * unit).round() / unit - p).abs() <= 1e-6 * step)
        })
        .unwrap_or(9)
}

/// The power of ten in which to count an axis whose values are all tiny
/// (below 10⁻²) or huge (10⁵ and above); 0 otherwise.
pub(super) fn axis_exponent((lo, hi): Range) -> i32 {
    let top = lo.abs().max(hi.abs());
    if !(top.is_finite() && top > 0.0) || (1e-2..1e5).contains(&top) {
        0
    } else {
        top.log10().floor() as i32
    }
}

/// An axis title with its values counted in units of `10^exponent`:
/// `error [rad]` becomes `error [10⁻³ rad]`.
pub(super) fn scaled_label(label: &str, exponent: i32) -> String {
    if exponent == 0 {
        return label.to_string();
    }
    let power = format!("10{}", crate::exhibits::prose::superscript(exponent));
    match label.rsplit_once('[') {
        Some((name, unit)) if unit.ends_with(']') => {
            let unit = unit.trim_end_matches(']').trim();
            if unit.is_empty() || unit == "–" {
                format!("{name}[{power}]")
            } else {
                format!("{name}[{power} {unit}]")
            }
        }
        _ => format!("{label} [{power}]"),
    }
}

/// A tick label: fixed decimals, a true minus sign, and never "−0".
pub(super) fn tick(v: f64, decimals: usize) -> String {
    crate::exhibits::prose::fixed(v, decimals)
}

/// The points of a series to draw: all of them when there are few, else per
/// pixel column the first, lowest, highest and last (in order of `t`).
pub(super) fn thinned(t: &[f64], y: &[f64], (t0, t1): Range) -> Vec<(f64, f64)> {
    if t.len() <= MAX_DRAWN_POINTS {
        return t.iter().copied().zip(y.iter().copied()).collect();
    }
    let columns = WIDTH as f64;
    let column_of = |x: f64| (((x - t0) / (t1 - t0)) * columns).floor() as i64;
    let mut out = Vec::with_capacity(4 * WIDTH as usize);
    let mut start = 0;
    while start < t.len() {
        let c = column_of(t[start]);
        let mut end = start + 1;
        while end < t.len() && column_of(t[end]) == c {
            end += 1;
        }
        let bucket = start..end;
        let (lo, hi) = bucket.clone().fold((start, start), |(lo, hi), k| {
            (
                if y[k] < y[lo] { k } else { lo },
                if y[k] > y[hi] { k } else { hi },
            )
        });
        let mut keep = [start, lo, hi, end - 1];
        keep.sort_unstable();
        let mut last = None;
        for k in keep {
            if last != Some(k) {
                out.push((t[k], y[k]));
                last = Some(k);
            }
        }
        start = end;
    }
    out
}

/// Largest distance, px, of a point left out of a drawn line from the line
/// drawn instead: a quarter of the pixel to which the SVG backend rounds
/// every point down anyway, so the figure looks the same while a smooth
/// curve needs a few dozen points instead of one or more per pixel column.
pub(super) const SIMPLIFY_TOLERANCE_PX: f64 = 0.25;

/// The indices of `pixels` to keep so that every point left out lies within
/// `tolerance` of the segment between the kept points around it, first and
/// last always kept (Douglas–Peucker, with an explicit stack: each index is
/// split off at most once, so the loop ends after fewer than `n` splits).
pub(super) fn simplified(pixels: &[(f64, f64)], tolerance: f64) -> Vec<usize> {
    let n = pixels.len();
    if n <= 2 {
        return (0..n).collect();
    }
    let mut keep = vec![false; n];
    keep[0] = true;
    keep[n - 1] = true;
    let mut stack = vec![(0, n - 1)];
    while let Some((a, b)) = stack.pop() {
        let (ax, ay) = pixels[a];
        let (dx, dy) = (pixels[b].0 - ax, pixels[b].1 - ay);
        let length = dx.hypot(dy);
        let mut worst = (0.0, a);
        for (i, p) in pixels.iter().enumerate().take(b).skip(a + 1) {
            let (px, py) = (p.0 - ax, p.1 - ay);
            // Distance to the segment: to the line where the foot falls
            // inside, else to the nearer end.
            let along = px * dx + py * dy;
            let d = if length == 0.0 || along <= 0.0 {
                px.hypot(py)
            } else if along >= length * length {
                (px - dx).hypot(py - dy)
            } else {
                (px * dy - py * dx).abs() / length
            };
            if d > worst.0 {
                worst = (d, i);
            }
        }
        if worst.0 > tolerance {
            keep[worst.1] = true;
            stack.push((a, worst.1));
            stack.push((worst.1, b));
        }
    }
    (0..n).filter(|&i| keep[i]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exhibits::plot::TICKS;

    /// Every point of `pixels` lies within the tolerance of the segment
    /// between the kept points around it.
    fn within_tolerance(pixels: &[(f64, f64)], kept: &[usize]) {
        for w in kept.windows(2) {
            let (a, b) = (pixels[w[0]], pixels[w[1]]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let length2 = dx * dx + dy * dy;
            for p in &pixels[w[0]..=w[1]] {
                let (px, py) = (p.0 - a.0, p.1 - a.1);
                let s = if length2 > 0.0 {
                    ((px * dx + py * dy) / length2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let d = (px - s * dx).hypot(py - s * dy);
                assert!(d <= SIMPLIFY_TOLERANCE_PX + 1e-9, "{p:?} is {d} px off");
            }
        }
    }

    #[test]
    fn simplified_lines_stay_within_the_tolerance() {
        // A sine sampled densely: every dropped point within the tolerance
        // of the kept line, and far fewer points kept.
        let pixels: Vec<(f64, f64)> = (0..2000)
            .map(|k| (k as f64 / 4.0, 150.0 + 120.0 * (k as f64 / 300.0).sin()))
            .collect();
        let kept = simplified(&pixels, SIMPLIFY_TOLERANCE_PX);
        assert!(kept.len() < pixels.len() / 5, "{}", kept.len());
        assert_eq!((kept[0], *kept.last().unwrap()), (0, pixels.len() - 1));
        within_tolerance(&pixels, &kept);
        // A line that doubles back: the points past the turn are not on
        // the segment between its ends, though they are on its line.
        let back: Vec<(f64, f64)> = (0..=40_i32)
            .map(|k| ((20 - (k - 20).abs()) as f64 * 2.0 + k as f64 * 0.01, 5.0))
            .collect();
        let kept = simplified(&back, SIMPLIFY_TOLERANCE_PX);
        assert!(kept.contains(&20), "{kept:?}");
        within_tolerance(&back, &kept);
        // A spike of one sample is kept; straight runs and repeats are not.
        let mut spike: Vec<(f64, f64)> = (0..100).map(|k| (k as f64, 50.0)).collect();
        spike[40].1 = 10.0;
        assert_eq!(
            simplified(&spike, SIMPLIFY_TOLERANCE_PX),
            vec![0, 39, 40, 41, 99]
        );
        assert_eq!(
            simplified(&[(3.0, 3.0); 5], SIMPLIFY_TOLERANCE_PX),
            vec![0, 4]
        );
    }

    #[test]
    fn tick_labels_and_axis_scales() {
        assert_eq!(tick(-0.0001, 1), "0.0");
        assert_eq!(tick(-0.0, 0), "0");
        assert_eq!(tick(-0.25, 2), "\u{2212}0.25");
        assert_eq!(tick(3.0, 0), "3");
        assert_eq!(decimals((0.0, 3.0), TICKS), 1);
        assert_eq!(decimals((0.0, 100.0), TICKS), 0);
        assert_eq!(decimals((-0.004, 0.004), TICKS), 3);
        assert_eq!(axis_exponent((-0.0035, 0.0033)), -3);
        assert_eq!(axis_exponent((-3.0, 2.0)), 0);
        assert_eq!(axis_exponent((0.0, 4.2e6)), 6);
        assert_eq!(scaled_label("error [rad]", -3), "error [10⁻³ rad]");
        assert_eq!(scaled_label("ratio [–]", 6), "ratio [10⁶]");
    }

    #[test]
    fn long_series_are_thinned_without_losing_extremes() {
        let n = 100_000;
        let t: Vec<f64> = (0..n).map(|k| k as f64 / n as f64).collect();
        let mut y: Vec<f64> = t.iter().map(|t| (40.0 * t).sin()).collect();
        y[54_321] = 7.0;
        let drawn = thinned(&t, &y, (0.0, 1.0));
        assert!(drawn.len() <= 4 * WIDTH as usize, "{}", drawn.len());
        assert!(drawn.contains(&(t[54_321], 7.0)));
        assert_eq!(drawn.first(), Some(&(t[0], y[0])));
        assert_eq!(drawn.last(), Some(&(t[n - 1], y[n - 1])));
        assert!(drawn.windows(2).all(|w| w[0].0 <= w[1].0));
        let short: Vec<f64> = t[..10].to_vec();
        assert_eq!(thinned(&short, &y[..10], (0.0, 1.0)).len(), 10);
    }
}

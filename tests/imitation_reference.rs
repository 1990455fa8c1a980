//! Agreement with the course's own outputs in `../shared/reference/`
//! (written by NumPy/SciPy with 17 significant digits). Each test is skipped,
//! with a note on stderr, when its file is absent.

use rlbook::course::imitation::{demo_draws, multi_demos, single_demo};
use std::path::PathBuf;

/// Rows of numbers of a reference file, or `None` when it is absent.
fn reference(name: &str) -> Option<Vec<Vec<f64>>> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/reference")
        .join(name);
    let Ok(text) = std::fs::read_to_string(&path) else {
        eprintln!("skipped: {} is absent", path.display());
        return None;
    };
    let rows = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            l.split_whitespace()
                .map(|v| v.parse().expect("a number"))
                .collect()
        })
        .collect();
    Some(rows)
}

/// Largest |a - b| over column `col` of `rows` against `ours`.
fn max_dev(rows: &[Vec<f64>], col: usize, ours: &[f64]) -> f64 {
    assert_eq!(rows.len(), ours.len());
    rows.iter()
        .zip(ours)
        .map(|(r, o)| (r[col] - o).abs())
        .fold(0.0, f64::max)
}

/// Positions (and times, draws) must agree to this, absolutely.
const TOL_Q: f64 = 1e-12;
/// `qd = diff(q) / dt`: a position error of at most `TOL_Q` on both samples
/// moves a velocity by at most `2 TOL_Q / dt` = 1e-9.
const TOL_QD: f64 = 2.0 * TOL_Q / 0.002;
/// `qdd = diff(qd) / dt`, the same amplification once more: 1e-6.
const TOL_QDD: f64 = 2.0 * TOL_QD / 0.002;

// Measured (`cargo test --test imitation_reference -- --nocapture`):
// t 0, q1 3.0e-14, q2 4.6e-15, qd1 1.4e-12, qd2 2.2e-13, qdd1 1.1e-9,
// qdd2 1.9e-10; ProMP t 0, q 4.4e-14; draws 0. The reference was written by
// another SciPy build (SciPy 1.17 here misses it by 1.6e-14 too), so the
// positions differ in the last bits; the differences are smooth along t,
// which is why qd and qdd stay far below the worst-case amplification.

#[test]
fn single_demo_matches_reference() {
    let Some(rows) = reference("imitation_single_dmp_grid.txt") else {
        return;
    };
    let d = single_demo();
    let cols: [(&str, &[f64], f64); 7] = [
        ("t", &d.t, TOL_Q),
        ("q1", &d.q[0], TOL_Q),
        ("q2", &d.q[1], TOL_Q),
        ("qd1", &d.qd[0], TOL_QD),
        ("qd2", &d.qd[1], TOL_QD),
        ("qdd1", &d.qdd[0], TOL_QDD),
        ("qdd2", &d.qdd[1], TOL_QDD),
    ];
    for (c, (name, ours, tol)) in cols.iter().enumerate() {
        let dev = max_dev(&rows, c, ours);
        eprintln!("{name}: max |dev| = {dev:e}");
        assert!(dev <= *tol, "{name}: {dev:e} > {tol:e}");
    }
    // The repeated last column, exactly.
    for j in 0..2 {
        let n = d.t.len();
        assert_eq!(d.qd[j][n - 1], d.qd[j][n - 2]);
        assert_eq!(d.qdd[j][n - 1], d.qdd[j][n - 2]);
    }
}

#[test]
fn draws_match_reference() {
    let Some(rows) = reference("imitation_multi_random_draws.txt") else {
        return;
    };
    let draws = demo_draws();
    assert_eq!(rows.len(), draws.len());
    for (i, (r, d)) in rows.iter().zip(&draws).enumerate() {
        assert_eq!(r[0], (i + 1) as f64);
        for (k, v) in [d.z_freq, d.z_offset, d.freq, d.offset]
            .into_iter()
            .enumerate()
        {
            let dev = (r[k + 1] - v).abs();
            assert!(dev <= TOL_Q, "demo {}, column {}: {dev:e}", i + 1, k + 1);
        }
    }
}

#[test]
fn multi_demos_match_reference() {
    let Some(rows) = reference("imitation_multi_promp_q.txt") else {
        return;
    };
    let set = multi_demos();
    assert_eq!(set.q.len(), 45);
    assert_eq!(rows[0].len(), 46);
    let dev_t = max_dev(&rows, 0, &set.t);
    assert!(dev_t <= TOL_Q, "t: {dev_t:e}");
    let worst = (0..set.q.len())
        .map(|i| max_dev(&rows, i + 1, &set.q[i]))
        .fold(0.0, f64::max);
    eprintln!("ProMP q: max |dev| = {worst:e}");
    assert!(worst <= TOL_Q, "q: {worst:e}");
}

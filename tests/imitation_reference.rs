//! Agreement of the demonstrations with the course's own outputs, written by
//! its generators (NumPy/SciPy) with 17 significant digits and checked in
//! under `tests/fixtures/` (see the README there).

mod common;

use common::{assert_close, column, fixture};
use rlbook::course::imitation::{demo_draws, multi_demos, single_demo};

/// Positions (and draws) must agree to this, absolutely.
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
    let rows = fixture("imitation_single_dmp_grid.txt");
    let d = single_demo();
    // The grid is NumPy's `arange`, element k computed as dt + k dt: exactly.
    assert_eq!(column(&rows, 0), d.t);
    let cols: [(&str, &[f64], f64); 6] = [
        ("q1", &d.q[0], TOL_Q),
        ("q2", &d.q[1], TOL_Q),
        ("qd1", &d.qd[0], TOL_QD),
        ("qd2", &d.qd[1], TOL_QD),
        ("qdd1", &d.qdd[0], TOL_QDD),
        ("qdd2", &d.qdd[1], TOL_QDD),
    ];
    for (c, (name, ours, tol)) in cols.iter().enumerate() {
        let dev = assert_close(name, &column(&rows, c + 1), ours, *tol);
        eprintln!("{name}: max |dev| = {dev:e}");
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
    let rows = fixture("imitation_multi_random_draws.txt");
    let draws = demo_draws();
    assert_eq!(rows.len(), draws.len());
    let demos: Vec<f64> = (1..=draws.len()).map(|i| i as f64).collect();
    assert_eq!(column(&rows, 0), demos);
    let ours: [Vec<f64>; 4] = [
        draws.iter().map(|d| d.z_freq).collect(),
        draws.iter().map(|d| d.z_offset).collect(),
        draws.iter().map(|d| d.freq).collect(),
        draws.iter().map(|d| d.offset).collect(),
    ];
    for (k, (name, ours)) in ["z_freq", "z_offset", "freq", "offset"]
        .iter()
        .zip(&ours)
        .enumerate()
    {
        assert_close(name, &column(&rows, k + 1), ours, TOL_Q);
    }
}

#[test]
fn multi_demos_match_reference() {
    let rows = fixture("imitation_multi_promp_q.txt");
    let set = multi_demos();
    assert_eq!(set.q.len(), 45);
    assert_eq!(rows[0].len(), 46);
    assert_eq!(column(&rows, 0), set.t);
    let worst = (0..set.q.len())
        .map(|i| {
            let name = format!("demo {}", i + 1);
            assert_close(&name, &column(&rows, i + 1), &set.q[i], TOL_Q)
        })
        .fold(0.0, f64::max);
    eprintln!("ProMP q: max |dev| = {worst:e}");
}

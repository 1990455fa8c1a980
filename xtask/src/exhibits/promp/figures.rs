//! The ProMP figures and table of Problem 2.2 f–i: the basis
//! (`promp-basis`), the fits with their ±2σ bands over the demonstrations
//! (`promp-n30`, `promp-n20`, `promp-n10`) and their numbers (table
//! `promp-fits`), and the prior, the posterior and the samples of the
//! conditioning on the via point (`promp-conditioned`), with a magnified
//! window around the via point.

use crate::exhibits::Exhibits;
use crate::exhibits::plot::{Corner, Figure, Style};
use crate::exhibits::prose::{Notation, Place, number};
use crate::exhibits::table::{Align, Table};
use rlbook::promp::ProMpResults;

/// Label of the horizontal axis of every ProMP figure.
const TIME_LABEL: &str = "t [s]";
/// Label of the vertical axis of the trajectory figures.
const ANGLE_LABEL: &str = "q [rad]";
/// Width of the bands, in standard deviations.
const BAND_SIGMAS: f64 = 2.0;
/// Half-width of the magnified window around the via point, s and rad:
/// wide enough to show the samples converge on the via point, narrow enough
/// that its ±σ error bar (σ = √[`VIA_VARIANCE`](rlbook::promp::results::VIA_VARIANCE)) is plainly visible.
const VIA_INSET_SECONDS: f64 = 0.04;
const VIA_INSET_RAD: f64 = 0.08;
/// Colours cycled through by the basis functions.
const BASIS_COLOURS: usize = 6;

/// Every figure of the chapter, in chapter order.
pub(super) fn exhibits(report: &ProMpResults) -> Exhibits {
    let mut figures = vec![basis(report)];
    figures.extend([&report.n30, &report.n20, &report.n10].map(|fit| {
        let fig = Figure::new(
            &format!("promp-n{}", fit.n_basis),
            &format!(
                "ProMP with N = {}: mean ± {BAND_SIGMAS}σ and the {} demonstrations",
                fit.n_basis, report.n_demos
            ),
            TIME_LABEL,
            ANGLE_LABEL,
            report.t.clone(),
        )
        .data("mean", fit.mean.clone())
        .data("std", fit.std.clone());
        with_demos(fig, report)
            .band(
                "mean",
                "std",
                BAND_SIGMAS,
                &format!("mean ± {BAND_SIGMAS}σ"),
                1,
            )
            .draw("mean", Some("mean"), Style::solid(1))
    }));
    figures.push(conditioned(report));
    Exhibits {
        figures,
        drawings: Vec::new(),
        tables: vec![fits(report)],
    }
}

/// Table `promp-fits`: one row per basis size.
fn fits(report: &ProMpResults) -> Table {
    let mut t = Table::new("promp-fits");
    for heading in [
        "$N$",
        "centre spacing (s)",
        "$\\operatorname{cond}(\\Phi^\\top\\Phi)$",
        "RMSE (rad)",
        "worst demo (rad)",
        "largest error (rad)",
        "band vs. demos' σ (rad)",
    ] {
        t = t.column(heading, Align::Left);
    }
    let cell = |x: f64, notation| number(x, notation, Place::Text);
    for fit in [&report.n30, &report.n20, &report.n10] {
        t.push(vec![
            fit.n_basis.to_string(),
            cell(fit.centre_spacing, Notation::Decimals(3)),
            cell(fit.cond_normal_matrix, Notation::Scientific(1)),
            cell(fit.rmse, Notation::Scientific(2)),
            cell(fit.worst_demo_rmse, Notation::Scientific(2)),
            cell(fit.max_abs_error, Notation::Scientific(2)),
            cell(fit.max_std_gap, Notation::Scientific(1)),
        ]);
    }
    t
}

/// Figure `promp-basis`: the normalized Gaussians.
fn basis(report: &ProMpResults) -> Figure {
    let mut fig = Figure::new(
        "promp-basis",
        &format!(
            "Normalized Gaussian basis functions, N = {}, b = {} s",
            report.basis.n, report.bandwidth
        ),
        TIME_LABEL,
        "φⱼ(t) [–]",
        report.t.clone(),
    );
    for (j, phi) in report.basis.phi.iter().enumerate() {
        let name = format!("phi_{}", j + 1);
        fig = fig
            .data(&name, phi.clone())
            .draw(&name, None, Style::solid(1 + j % BASIS_COLOURS));
    }
    fig
}

/// Figure `promp-conditioned`: prior and posterior with their bands, the
/// samples, and the via point with its standard deviation.
fn conditioned(report: &ProMpResults) -> Figure {
    let c = &report.conditioning;
    let mut fig = Figure::new(
        "promp-conditioned",
        &format!(
            "Conditioning on y* = {} at t = {} s (N = {}): prior, posterior and {} samples",
            c.y_star, c.t, report.n30.n_basis, c.n_samples
        ),
        TIME_LABEL,
        ANGLE_LABEL,
        report.t.clone(),
    )
    .data("prior_mean", c.prior_mean.clone())
    .data("prior_std", c.prior_std.clone())
    .data("cond_mean", c.cond_mean.clone())
    .data("cond_std", c.cond_std.clone())
    .band(
        "prior_mean",
        "prior_std",
        BAND_SIGMAS,
        &format!("prior mean ± {BAND_SIGMAS}σ"),
        1,
    )
    .band(
        "cond_mean",
        "cond_std",
        BAND_SIGMAS,
        &format!("conditioned mean ± {BAND_SIGMAS}σ"),
        2,
    );
    for (i, s) in c.samples.iter().enumerate() {
        let name = format!("sample_{}", i + 1);
        let label = (i == 0).then_some("samples (conditioned)");
        fig = fig.data(&name, s.clone()).draw(
            &name,
            label,
            Style {
                width: 1,
                ..Style::solid(3)
            },
        );
    }
    fig.draw("prior_mean", Some("prior mean"), Style::dashed(1))
        .draw("cond_mean", Some("conditioned mean"), Style::solid(2))
        .marker_with_error(c.t, c.y_star, c.var.sqrt(), "via point y* ± σ", 0)
        .inset(
            (c.t - VIA_INSET_SECONDS, c.t + VIA_INSET_SECONDS),
            (c.y_star - VIA_INSET_RAD, c.y_star + VIA_INSET_RAD),
            Corner::LowerRight,
        )
}

/// Adds every demonstration as a faint line, one legend entry for all.
fn with_demos(mut fig: Figure, report: &ProMpResults) -> Figure {
    for (i, d) in report.demos.iter().enumerate() {
        let name = format!("demo_{}", i + 1);
        let label = (i == 0).then_some("demonstrations");
        fig = fig
            .data(&name, d.clone())
            .draw(&name, label, Style::faint());
    }
    fig
}

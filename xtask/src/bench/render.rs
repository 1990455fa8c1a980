//! The appendix's exhibits from a [`BenchAnalysis`]: the log–log [`figures`]
//! (time against size, one measured line per stage with a dashed line of the
//! theory's slope through its largest point, and the peak heap of the two
//! least-squares solvers), the [`summary_table`] of the fitted growths, the
//! [`measurement_table`] of every measurement, written with the units of
//! [`super::units`].

use super::analyse::{BenchAnalysis, FittedGrowth, ReportStage, StageGrowth, UPPER_SIZES};
use super::catalogue::{FIGURES, FigureInfo, Quantity, STAGES, stage_info};
use super::units::{bytes, count, duration, exponent};
use crate::exhibits::plot::{Figure, Style};
use crate::exhibits::prose::{Notation, Place, number, superscript};
use crate::exhibits::table::{Align, Table};

/// The figures, in the order of [`FIGURES`], then the whole report's
/// stages ([`report_stages_figure`]).
pub fn figures(report: &BenchAnalysis) -> Vec<Figure> {
    FIGURES
        .iter()
        .map(|info| figure(report, info))
        .chain(std::iter::once(report_stages_figure(report)))
        .collect()
}

/// Id of the figure and the table of the whole report's stages.
pub(super) const REPORT_STAGES_ID: &str = "bench-report-stages";

/// A report stage is drawn when it takes at least this long, s, at its
/// largest size: the shorter ones are flat lines near the bottom that hide
/// each other.
const DRAWN_STAGE_SECONDS: f64 = 0.05;

/// Figure `bench-report-stages`: log10 of each report stage's time against
/// log10 of the samples, with a dotted line of slope 1 through the largest
/// time measured.
fn report_stages_figure(report: &BenchAnalysis) -> Figure {
    let drawn: Vec<&ReportStage> = report
        .report_stages
        .iter()
        .filter(|s| {
            s.sizes.len() >= 2
                && s.seconds.iter().all(|&t| t > 0.0)
                && s.seconds.last().is_some_and(|&t| t >= DRAWN_STAGE_SECONDS)
        })
        .collect();
    let sizes: Vec<f64> = drawn.first().map_or_else(Vec::new, |first| {
        first
            .sizes
            .iter()
            .copied()
            .filter(|n| drawn.iter().all(|s| s.sizes.contains(n)))
            .collect()
    });
    let title = "The whole report's stages: time against Spinbot samples (log–log)";
    let title = if sizes.len() < 2 {
        format!("{title}: not measured yet")
    } else {
        title.to_string()
    };
    let x: Vec<f64> = sizes.iter().map(|n| n.log10()).collect();
    let mut fig = Figure::new(
        REPORT_STAGES_ID,
        &title,
        "log₁₀(samples n) [–]",
        "log₁₀(time / s) [–]",
        x.clone(),
    )
    .x_name("log10(samples n)");
    if sizes.len() < 2 {
        return fig;
    }
    let mut highest: Option<(f64, f64)> = None;
    for (i, s) in drawn.iter().enumerate() {
        let y: Vec<f64> = sizes
            .iter()
            .map(|n| s.seconds[s.sizes.iter().position(|m| m == n).unwrap_or(0)].log10())
            .collect();
        if let (Some(&xl), Some(&yl)) = (x.last(), y.last())
            && highest.is_none_or(|(_, h)| yl > h)
        {
            highest = Some((xl, yl));
        }
        fig = fig.line(&s.name, y, &s.name, Style::nth(i));
    }
    if let Some((xl, yl)) = highest {
        let reference = x.iter().map(|xi| yl + (xi - xl)).collect();
        fig = fig.line("slope_1", reference, "slope 1 (n¹)", Style::reference());
    }
    fig
}

/// Table `bench-report-stages`: each report stage's median time at every
/// number of samples and its exponent over the largest sizes; empty when
/// the bench has not timed them (the chapter says so in its place).
pub fn report_stages_table(report: &BenchAnalysis) -> String {
    if !report.report_stages_measured {
        return String::new();
    }
    let mut sizes: Vec<f64> = report
        .report_stages
        .iter()
        .flat_map(|s| s.sizes.iter().copied())
        .collect();
    sizes.sort_by(f64::total_cmp);
    sizes.dedup();
    let mut t = Table::new(REPORT_STAGES_ID).column("stage", Align::Left);
    for n in &sizes {
        t = t.column(&format!("n = {}", count(*n)), Align::Right);
    }
    t = t.column(&format!("exponent, {UPPER_SIZES} largest"), Align::Right);
    for s in &report.report_stages {
        let mut row = vec![s.name.clone()];
        for n in &sizes {
            row.push(
                s.sizes
                    .iter()
                    .position(|m| m == n)
                    .map_or("–".to_string(), |i| duration(s.seconds[i])),
            );
        }
        row.push(
            s.upper_exponent
                .map_or("–".to_string(), |e| exponent(e, Place::Text)),
        );
        t.push(row);
    }
    t.to_markdown()
}

/// One figure: log10 of its quantity against log10 of the size, at the
/// sizes every stage of the figure has.
fn figure(report: &BenchAnalysis, info: &FigureInfo) -> Figure {
    let ids = info.stages;
    let first = &report.stages[ids[0]];
    let symbol = stage_info(ids[0]).map_or("n", |s| s.symbol);
    let x_label = format!("log₁₀({}) [–]", first.size_name);
    let sizes: Vec<f64> = first
        .sizes
        .iter()
        .copied()
        .filter(|n| ids.iter().all(|s| report.stages[*s].sizes.contains(n)))
        .collect();
    let title = if sizes.is_empty() {
        format!("{}: not measured yet", info.title)
    } else {
        info.title.to_string()
    };
    let y_label = match info.quantity {
        Quantity::Time => "log₁₀(time / s) [–]",
        Quantity::PeakHeap => "log₁₀(peak heap / B) [–]",
    };
    let x: Vec<f64> = sizes.iter().map(|n| n.log10()).collect();
    let mut fig = Figure::new(info.id, &title, &x_label, y_label, x.clone());
    for (i, sid) in ids.iter().enumerate() {
        let g = &report.stages[*sid];
        let y: Vec<f64> = match info.quantity {
            Quantity::Time => at_sizes(g, &sizes, &g.seconds)
                .into_iter()
                .map(f64::log10)
                .collect(),
            // A peak of 0 bytes is drawn at 1 B (log10 = 0).
            Quantity::PeakHeap => at_sizes(g, &sizes, &g.peak_bytes)
                .into_iter()
                .map(|b| b.max(1.0).log10())
                .collect(),
        };
        let (Some(&xl), Some(&yl)) = (x.last(), y.last()) else {
            continue;
        };
        fig = fig.line(sid, y, sid, Style::solid(i + 1));
        if info.quantity == Quantity::Time {
            let reference: Vec<f64> = x
                .iter()
                .map(|xi| yl + g.theory_exponent * (xi - xl))
                .collect();
            let slope = number(g.theory_exponent, Notation::Shortest, Place::Plain);
            // The theory's exponents are whole numbers, written as powers.
            let power = format!("{symbol}{}", superscript(g.theory_exponent.round() as i32));
            fig = fig.line(
                &format!("{sid}_theory"),
                reference,
                &format!("slope {slope} ({power})"),
                Style::dashed(i + 1),
            );
        }
    }
    fig
}

/// A stage's `values` (one per size it measured) at each of `sizes`.
fn at_sizes(g: &StageGrowth, sizes: &[f64], values: &[f64]) -> Vec<f64> {
    sizes
        .iter()
        .map(|n| values[g.sizes.iter().position(|m| m == n).unwrap_or(0)])
        .collect()
}

/// The per-stage summary: the theory, the best fit `t = a + b·f` with its
/// residual and the runner-up's, and the growth found.
pub fn summary_table(report: &BenchAnalysis) -> String {
    let mut t = Table::new("bench-summary")
        .column("stage", Align::Left)
        .column("sizes", Align::Left)
        .column("theory", Align::Left)
        .column("best fit $f$: residual", Align::Left)
        .column("$a$", Align::Right)
        .column("$b$", Align::Right)
        .column("runner-up: residual", Align::Left)
        .column("growth found", Align::Left);
    let none = || "–".to_string();
    for s in STAGES.iter() {
        let g = &report.stages[s.id];
        let sizes = match (g.sizes.first(), g.sizes.last()) {
            (Some(a), Some(b)) => format!("{} = {} … {}", s.symbol, count(*a), count(*b)),
            _ => "not measured".into(),
        };
        let residual = |f: &FittedGrowth| {
            format!(
                "{} %",
                number(f.residual_percent, Notation::Decimals(1), Place::Text)
            )
        };
        let (best, runner_up) = (g.fits.first(), g.fits.get(1));
        let found = if !g.is_fitted {
            none()
        } else if g.does_not_grow {
            "none ($t = a$)".to_string()
        } else if g.cannot_tell {
            let tied: Vec<String> = g
                .fits
                .iter()
                .filter(|f| f.tied)
                .map(|f| format!("${}$", f.term))
                .collect();
            // The growths the times cannot tell apart.
            tied.join(" or ")
        } else {
            best.map_or_else(none, |f| format!("${}$", f.term))
        };
        t.push(vec![
            format!("`{}`", s.id),
            sizes,
            format!("${}$", s.theory),
            best.map_or_else(none, |f| format!("${}$: {}", f.term, residual(f))),
            best.map_or_else(none, |f| f.fixed_text.clone()),
            best.map_or_else(none, |f| f.rate_text.clone()),
            runner_up.map_or_else(none, |f| format!("${}$: {}", f.term, residual(f))),
            found,
        ]);
    }
    t.to_markdown()
}

/// Every measurement: stage, size, median time, peak heap.
pub fn measurement_table(report: &BenchAnalysis) -> String {
    if !report.ran {
        return "*No measurements: the bench has not been run.*\n".into();
    }
    let mut t = Table::new("bench-table")
        .column("stage", Align::Left)
        .column("size", Align::Right)
        .column("median time", Align::Right)
        .column("peak heap", Align::Right);
    for s in STAGES.iter() {
        let g = &report.stages[s.id];
        for k in 0..g.sizes.len() {
            t.push(vec![
                format!("`{}`", s.id),
                format!("{} = {}", s.symbol, count(g.sizes[k])),
                duration(g.seconds[k]),
                bytes(g.peak_bytes[k]),
            ]);
        }
    }
    t.to_markdown()
}

#[cfg(test)]
mod tests {
    use super::super::analyse::analyse;
    use super::super::catalogue::{LS_BATCH, LS_STREAMING, MEMORY_FIGURE};
    use super::super::file::fixtures::{file, power_law};
    use super::super::units::fitted_time;
    use super::*;

    #[test]
    fn figures_plot_log10_of_the_measurements() {
        let mut m = power_law(LS_STREAMING, 1.0, |_| 200.0);
        m.extend(power_law(LS_BATCH, 1.0, |n| 48.0 * n));
        let r = analyse(&file(m)).unwrap();
        let figs = figures(&r);
        let ls = figs.iter().find(|f| f.id == "bench-ls").unwrap();
        assert_eq!(ls.t, vec![2.0, 3.0, 4.0, 5.0, 6.0]);
        let y = ls.column(LS_STREAMING).unwrap();
        assert!((y[4] - 0.0).abs() < 1e-12); // 1e-6 · 1e6 = 1 s
        assert_eq!(ls.column("ls-streaming_theory").unwrap()[4], y[4]);
        let mem = figs.iter().find(|f| f.id == MEMORY_FIGURE).unwrap();
        assert!((mem.column(LS_BATCH).unwrap()[0] - 4800f64.log10()).abs() < 1e-12);
        for f in &figs {
            f.to_svg().unwrap();
        }
    }

    #[test]
    fn the_report_s_stages_are_drawn_and_tabulated_against_the_samples() {
        use super::super::file::StageTime;
        let mut f = file(Vec::new());
        for n in [100u64, 1_000, 10_000, 100_000, 1_000_000] {
            for (stage, seconds) in [("comparison", 1e-4 * n as f64), ("meta", 0.0)] {
                f.report_stages.push(StageTime {
                    stage: stage.into(),
                    size: n,
                    seconds,
                });
            }
        }
        let r = analyse(&f).unwrap();
        let fig = report_stages_figure(&r);
        assert_eq!(fig.t, vec![2.0, 3.0, 4.0, 5.0, 6.0]);
        // The stage of no measurable time is left out of the figure.
        assert!(fig.column("meta").is_err());
        let y = fig.column("comparison").unwrap();
        assert!((y[4] - 2.0).abs() < 1e-12);
        assert_eq!(fig.column("slope_1").unwrap(), y);
        fig.to_svg().unwrap();
        let table = report_stages_table(&r);
        assert_eq!(table.lines().count(), 2 + 2, "{table}");
        assert!(table.contains("1.00"), "{table}");
        let empty = report_stages_figure(&analyse(&file(Vec::new())).unwrap());
        assert!(empty.title.ends_with("not measured yet"));
        empty.to_svg().unwrap();
    }

    #[test]
    fn counts_bytes_durations_and_exponents() {
        assert_eq!(count(1_000_000.0), "1\u{202f}000\u{202f}000");
        assert_eq!(count(1000.0), "1000");
        assert_eq!(bytes(384.0), "384 B");
        assert_eq!(bytes(1536.0), "1.5 KiB");
        assert_eq!(duration(3.541), "3.54 s");
        assert_eq!(duration(0.0602), "60.20 ms");
        assert_eq!(duration(6.02e-5), "60.2 µs");
        assert_eq!(fitted_time(0.0), "0 s");
        assert_eq!(fitted_time(1.5), "1.50 s");
        assert_eq!(fitted_time(0.4), "400 ms");
        assert_eq!(fitted_time(6.171e-7), "617 ns");
        assert_eq!(fitted_time(7.3e-13), "0.730 ps");
        // Rounded to three digits, 999.6 µs is 1.00 ms.
        assert_eq!(fitted_time(9.996e-4), "1.00 ms");
        assert_eq!(exponent(-0.001, Place::Text), "0.00");
        assert_eq!(exponent(-0.001, Place::Math), "0.00");
        assert_eq!(exponent(-0.5, Place::Math), "-0.50");
        assert_eq!(exponent(-0.5, Place::Text), "\u{2212}0.50");
    }
}

//! The report's computations, one stage per chapter.
//!
//! Each stage calls the library for one homework problem, puts its numbers
//! under its key of `results.json`, and adds its figures and tables. The
//! long time series behind the figures go into the figures' CSV files only
//! (see [`Outputs::result`]).

use crate::ReportArgs;
use crate::outputs::Outputs;
use crate::stage;
use anyhow::{Context, Result};
use rlbook::model_learning::MeasuredVsPredicted;
use rlbook::numpy::RandomState;
use rlbook::plot::{Figure, Style};
use rlbook::promp::ProMpReport;
use rlbook::spinbot_data::SpinbotData;
use std::path::Path;

/// Seed of the NumPy-compatible generator that draws the ProMP samples of 2.2 i.
pub const PROMP_SAMPLE_SEED: u32 = 0;

/// One stage: its name for the timing line, and what it computes.
type Job<'a> = (
    &'static str,
    Box<dyn FnOnce(&mut Outputs) -> Result<()> + Send + 'a>,
);

/// Runs every stage. The stages are independent, so they run in parallel,
/// each into its own [`Outputs`]; these are merged in book order, so the
/// result does not depend on which thread finishes first.
pub fn run_all(args: &ReportArgs, out: &mut Outputs) -> Result<()> {
    let data = stage("spinbot data", || read_spinbot(&args.spinbot_data))?;
    let student = stage("student", || {
        crate::student::Student::from_file(Path::new("report.toml"))
    })?
    .with_overrides(
        args.name.as_deref(),
        args.surname.as_deref(),
        args.student_id.as_deref(),
    );
    let data = &data;
    let jobs: Vec<Job> = vec![
        (
            "model learning",
            Box::new(move |o| model_learning(o, data, &args.spinbot_data)),
        ),
        (
            "model comparison",
            Box::new(move |o| model_comparison(o, data)),
        ),
        ("dmp", Box::new(dmp)),
        ("promp", Box::new(promp)),
        ("pendulum", Box::new(pendulum)),
        (
            "demonstrations",
            Box::new(|o| o.result("imitation", rlbook::imitation::report())),
        ),
        ("bench", Box::new(bench)),
        (
            "meta",
            Box::new(move |o| {
                o.result(
                    "meta",
                    serde_json::json!({
                        "crate_version": env!("CARGO_PKG_VERSION"),
                        "promp_sample_seed": PROMP_SAMPLE_SEED,
                        "student": student.fields(),
                    }),
                )
            }),
        ),
    ];
    let finished: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = jobs
            .into_iter()
            .map(|(name, job)| {
                let handle = scope.spawn(move || {
                    let start = std::time::Instant::now();
                    let mut own = Outputs::default();
                    let result = job(&mut own);
                    (result, own, start.elapsed())
                });
                (name, handle)
            })
            .collect();
        handles
            .into_iter()
            .map(|(name, h)| (name, h.join().expect("a stage panicked")))
            .collect()
    });
    for (name, (result, own, elapsed)) in finished {
        result.with_context(|| format!("stage `{name}` failed"))?;
        crate::print_timing(name, elapsed);
        out.merge(own);
    }
    Ok(())
}

/// Reads and parses the Spinbot data; errors name the file, line and column.
fn read_spinbot(path: &Path) -> Result<SpinbotData> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the Spinbot data file {}", path.display()))?;
    Ok(SpinbotData::parse(&text, &path.display().to_string())?)
}

/// Problem 2.1: least-squares inverse dynamics, one figure per joint, θ table.
fn model_learning(out: &mut Outputs, data: &SpinbotData, path: &Path) -> Result<()> {
    let report = rlbook::model_learning::homework(data)
        .with_context(|| format!("learning the model from {}", path.display()))?;
    for s in &report.series {
        out.figure(&measured_vs_predicted(s, "predicted by the model"))?;
    }
    out.file(
        "spinbot-theta.md",
        rlbook::model_learning::theta_table(&report).into_bytes(),
    );
    out.result("spinbot", &report)?;
    out.section("spinbot")
        .insert("data_file".into(), path.display().to_string().into());
    Ok(())
}

/// A logged signal (solid) and a model's prediction of it (dashed).
fn measured_vs_predicted(s: &MeasuredVsPredicted, model: &str) -> Figure {
    Figure::new(&s.figure, &s.title, "t [s]", &s.y_label, s.t.clone())
        .line("measured", s.measured.clone(), "measured", Style::solid(0))
        .line("predicted", s.predicted.clone(), model, Style::dashed(2))
}

/// Beyond 2.1 f–g: cross-validated comparison of inverse models, and the
/// forward model. Runs after `model_learning`, whose `spinbot` section it
/// extends with `models`, `comparison` and `forward`.
fn model_comparison(out: &mut Outputs, data: &SpinbotData) -> Result<()> {
    let report = rlbook::model_comparison::report(data).context("comparing the Spinbot models")?;
    let index: Vec<f64> = (1..=report.models.len()).map(|i| i as f64).collect();
    let mut fig = Figure::new(
        "spinbot-models",
        "Cross-validated RMSE per joint relative to the signal's standard deviation (log10)",
        "model (1 homework, 2 per joint, 3 friction, 4 consistent, 5 GP)",
        "log10(CV RMSE / std(u_j)) [–]",
        index,
    );
    for j in 0..3 {
        let name = format!("u{}", j + 1);
        let values = report
            .models
            .iter()
            .map(|m| m.cv_nrmse[j].log10())
            .collect();
        fig = fig
            .line(&name, values, &name, Style::solid(j))
            .points(&name, j);
    }
    out.figure(&fig)?;
    for s in &report.forward_series {
        out.figure(&measured_vs_predicted(s, "forward model, held-out fold"))?;
    }
    out.file(
        "spinbot-models.md",
        rlbook::model_comparison::comparison_table(&report).into_bytes(),
    );
    let spinbot = out.section("spinbot");
    spinbot.insert("models".into(), serde_json::to_value(&report.models)?);
    spinbot.insert(
        "comparison".into(),
        serde_json::to_value(&report.comparison)?,
    );
    spinbot.insert("forward".into(), serde_json::to_value(&report.forward)?);
    Ok(())
}

/// Problem 2.2 a–e: DMP training, reproduction, goal and τ variants.
fn dmp(out: &mut Outputs) -> Result<()> {
    use rlbook::dmp::LineKind;
    let demo = rlbook::imitation::single_demo();
    let report = rlbook::dmp::homework(&demo)?;
    for f in &report.figures {
        let mut fig = Figure::new(&f.id, &f.title, &f.x_label, &f.y_label, f.t.clone());
        let mut rollouts = 1;
        let mut goals = 1;
        for line in &f.lines {
            let style = match line.kind {
                LineKind::Demonstration => Style::solid(0),
                LineKind::Rollout => {
                    rollouts += 1;
                    Style::dashed(rollouts - 1)
                }
                LineKind::Goal => {
                    goals += 1;
                    Style {
                        width: 1,
                        ..Style::dashed(goals - 1)
                    }
                }
            };
            fig = fig.line(&line.name, line.values.clone(), &line.label, style);
        }
        out.figure(&fig)?;
    }
    out.result("dmp", &report)
}

/// Problem 2.2 f–i: basis, fits for N = 30, 20, 10, and via-point conditioning.
fn promp(out: &mut Outputs) -> Result<()> {
    let demos = rlbook::imitation::multi_demos();
    let mut rng = RandomState::new(PROMP_SAMPLE_SEED);
    let report = rlbook::promp::homework(&demos, &mut || rng.standard_normal())?;
    let t = &report.t;

    let mut basis = Figure::new(
        "promp-basis",
        &format!(
            "Normalized Gaussian basis functions, N = {}, b = {} s",
            report.basis.n, report.bandwidth
        ),
        "t [s]",
        "φ_j(t) [–]",
        t.clone(),
    );
    for (j, phi) in report.basis.phi.iter().enumerate() {
        let name = format!("phi_{}", j + 1);
        basis = basis
            .data(&name, phi.clone())
            .draw(&name, None, Style::solid(1 + j % 6));
    }
    out.figure(&basis)?;

    for fit in [&report.n30, &report.n20, &report.n10] {
        let mut fig = Figure::new(
            &format!("promp-n{}", fit.n_basis),
            &format!(
                "ProMP with N = {}: mean ± 2σ and the {} demonstrations",
                fit.n_basis, report.n_demos
            ),
            "t [s]",
            "q [rad]",
            t.clone(),
        )
        .data("mean", fit.mean.clone())
        .data("std", fit.std.clone());
        fig = with_demos(fig, &report);
        fig = fig.band("mean", "std", 2.0, "mean ± 2σ", 1).draw(
            "mean",
            Some("mean"),
            Style::solid(1),
        );
        out.figure(&fig)?;
    }

    let c = &report.conditioning;
    let mut fig = Figure::new(
        "promp-conditioned",
        &format!(
            "Conditioning on y* = {} at t = {} s (N = {}): prior, posterior and {} samples",
            c.y_star, c.t, report.n30.n_basis, c.n_samples
        ),
        "t [s]",
        "q [rad]",
        t.clone(),
    )
    .data("prior_mean", c.prior_mean.clone())
    .data("prior_std", c.prior_std.clone())
    .data("cond_mean", c.cond_mean.clone())
    .data("cond_std", c.cond_std.clone())
    .band("prior_mean", "prior_std", 2.0, "prior mean ± 2σ", 1)
    .band("cond_mean", "cond_std", 2.0, "conditioned mean ± 2σ", 2);
    for (i, s) in c.samples.iter().enumerate() {
        let name = format!("sample_{}", i + 1);
        let label = (i == 0).then_some("samples (conditioned)");
        fig = fig
            .data(&name, s.clone())
            .draw(&name, label, Style::faint());
    }
    fig = fig
        .draw("prior_mean", Some("prior mean"), Style::dashed(1))
        .draw("cond_mean", Some("conditioned mean"), Style::solid(2))
        .marker(c.t, c.y_star, "via point y*", 0);
    out.figure(&fig)?;

    out.result("promp", &report)
}

/// Issue 6: the DMP variants tracked on the simulated double-link pendulum.
fn pendulum(out: &mut Outputs) -> Result<()> {
    use rlbook::pendulum::{DoubleLink, anim};
    let report = rlbook::pendulum::homework(&rlbook::imitation::single_demo())?;
    let t = &report.t;
    for (joint, name) in [(0, "q1"), (1, "q2")] {
        let mut fig = Figure::new(
            &format!("pendulum-tracking-{name}"),
            &format!(
                "Joint {}: the simulated arm (solid) and its DMP reference (dashed, same colour), ±{} N m",
                joint + 1,
                report.arm.arm.torque_limit[joint]
            ),
            "t [s]",
            &format!("{name} [rad]"),
            t.clone(),
        );
        for (i, (v, s)) in report.variants.iter().zip(&report.series).enumerate() {
            let reference = format!("{}_ref", v.name);
            fig = fig
                .data(&reference, s.q_ref[joint].clone())
                .draw(
                    &reference,
                    None,
                    Style {
                        width: 1,
                        ..Style::dashed(i + 1)
                    },
                )
                .line(&v.name, s.q[joint].clone(), &v.label, Style::solid(i + 1));
        }
        out.figure(&fig)?;
    }
    let (plain_label, plain) = (&report.variants[0].label, &report.series[0]);
    let limit = report.arm.arm.torque_limit[0];
    let torques = Figure::new(
        "pendulum-torques",
        "Applied torques of the plain variant and the ±20 N m limit",
        "t [s]",
        "τ [N m]",
        t.clone(),
    )
    .line(
        "tau1",
        plain.tau_applied[0].clone(),
        "τ1 (shoulder)",
        Style::solid(1),
    )
    .line(
        "tau2",
        plain.tau_applied[1].clone(),
        "τ2 (elbow)",
        Style::solid(2),
    )
    .level(limit, "+20 N m", Style::dashed(0))
    .level(-limit, "−20 N m", Style::dashed(0));
    out.figure(&torques)?;

    let arm = DoubleLink::COURSE;
    let angles = |id: &str, title: &str, v: &rlbook::pendulum::VariantSeries| {
        Figure::new(id, title, "t [s]", "q [rad]", t.clone())
            .data("q1", v.q[0].clone())
            .data("q2", v.q[1].clone())
            .data("q1_ref", v.q_ref[0].clone())
            .data("q2_ref", v.q_ref[1].clone())
    };
    let frames = 10;
    let every = (t[t.len() - 1] - t[0]) / (frames - 1) as f64;
    let title = format!("The simulated arm (plain variant, {plain_label}) every {every:.2} s");
    let strip = anim::strip_svg(&arm, &title, t, &plain.q, Some(&plain.q_ref), frames);
    out.svg_figure(&angles("pendulum-strip", &title, plain), strip)?;
    for (v, s) in report.variants.iter().zip(&report.series) {
        let id = format!("pendulum-anim-{}", v.name);
        let title = format!("Animation: {} on the simulated arm", v.label);
        let a = anim::animation(&arm, &title, t, &s.q, Some(&s.q_ref), 50.0);
        out.animation(&angles(&id, &title, s), a.svg, a.frames)?;
    }
    out.result("pendulum", &report)
}

/// Adds every demonstration as a faint line, one legend entry for all.
fn with_demos(mut fig: Figure, report: &ProMpReport) -> Figure {
    for (i, d) in report.demos.iter().enumerate() {
        let name = format!("demo_{}", i + 1);
        let label = (i == 0).then_some("demonstrations");
        fig = fig
            .data(&name, d.clone())
            .draw(&name, label, Style::faint());
    }
    fig
}

/// Appendix "How the cost grows": reads the committed measurements of
/// `cargo xtask bench` (never measures: the report stays quick and
/// deterministic), fits the growth exponents, draws the log–log figures.
fn bench(out: &mut Outputs) -> Result<()> {
    let path = Path::new(crate::bench::BENCH_FILE);
    let report = crate::bench::read_report(path)?;
    if report.ran {
        // The measurements ({stage, size, seconds, peak_bytes}, with the
        // machine and date) are published beside the book's other data.
        out.file("bench.json", std::fs::read(path)?);
    }
    for fig in crate::bench::figures(&report) {
        out.figure(&fig)?;
    }
    out.file(
        "bench-summary.md",
        crate::bench::summary_table(&report).into_bytes(),
    );
    out.file(
        "bench-table.md",
        crate::bench::measurement_table(&report).into_bytes(),
    );
    out.result("bench", &report)
}

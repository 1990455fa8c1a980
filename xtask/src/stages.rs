//! The report's computations, one stage per chapter.
//!
//! Each stage calls the library for one homework problem, puts its numbers
//! under its key of `results.json`, and adds its figures and tables. The
//! long time series behind the figures go into the figures' CSV files only
//! (see [`Outputs::result`]).
//!
//! A stage of the homework that fails (an error or a panic) fails the run.
//! A stage beyond the homework that fails leaves `{"unavailable": REASON}`
//! under each of its keys instead of results, and its chapter shows the
//! reason (`{{needs KEY}}`, see the preprocessor): the homework's answers
//! never wait on it.

use crate::config::Config;
use crate::outputs::Outputs;
use crate::student::Student;
use crate::{ReportArgs, stage};
use anyhow::{Context, Result, anyhow};
use rlbook::course::numpy::RandomState;
use rlbook::promp::ProMpReport;
use rlbook::report::plot::{Corner, Figure, Style};
use rlbook::spinbot::data::SpinbotData;
use rlbook::spinbot::learning::MeasuredVsPredicted;
use std::path::{Path, PathBuf};

/// Seed of the NumPy-compatible generator that draws the ProMP samples of 2.2 i.
pub const PROMP_SAMPLE_SEED: u32 = 0;

/// Half-width of the magnified window around the via point of 2.2 i, s and
/// rad: wide enough to show the samples converge on the via point, narrow
/// enough that its ±σ error bar (σ = √0.0002 ≈ 0.014 rad) is plainly visible.
const VIA_INSET_SECONDS: f64 = 0.04;
const VIA_INSET_RAD: f64 = 0.08;

/// The Spinbot data file the project ships, relative to the workspace root.
pub const SHIPPED_SPINBOT_DATA: &str = "data/spinbotdata.txt";

/// What a report run computes from, resolved before any stage runs.
pub struct Inputs {
    /// The workspace root (for the bench measurements).
    pub root: PathBuf,
    /// The Spinbot data file, as it is opened.
    pub spinbot_path: PathBuf,
    /// The same file as the book names it: as given on the command line or
    /// in `report.toml`, or relative to the workspace root for the default.
    pub spinbot_display: String,
    /// The shipped data file, to tell whether this build uses it.
    pub shipped_spinbot: PathBuf,
    /// Who hands the report in.
    pub student: Student,
}

impl Inputs {
    /// `--spinbot-data` (relative to the caller's directory), else
    /// `[data] spinbot` of `report.toml` (relative to that file), else the
    /// shipped file; the student from `report.toml` and the options.
    pub fn resolve(root: &Path, args: &ReportArgs, config: &Config) -> Inputs {
        let shipped_spinbot = root.join(SHIPPED_SPINBOT_DATA);
        let (spinbot_path, spinbot_display) = match (&args.spinbot_data, config.spinbot_data()) {
            (Some(given), _) => (given.clone(), given.display().to_string()),
            (None, Some((resolved, written))) => (resolved, written.display().to_string()),
            (None, None) => (shipped_spinbot.clone(), SHIPPED_SPINBOT_DATA.to_string()),
        };
        Inputs {
            root: root.to_path_buf(),
            spinbot_path,
            spinbot_display,
            shipped_spinbot,
            student: config.student.clone().with_overrides(
                args.name.as_deref(),
                args.surname.as_deref(),
                args.student_id.as_deref(),
            ),
        }
    }
}

/// Test hook: the stage of this name panics (see [`crate::panics`]).
const PANIC_HOOK: &str = "RLBOOK_TEST_PANIC_IN_STAGE";

/// Whether the book can do without a stage.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Need {
    /// It answers the homework: the run fails without it.
    Homework,
    /// A chapter beyond the homework: without it, these result keys (dotted)
    /// hold the reason, and the chapter shows it.
    Beyond(&'static [&'static str]),
}

/// What a stage computes, into its own [`Outputs`].
type Run<'a> = Box<dyn FnOnce(&mut Outputs) -> Result<()> + Send + 'a>;

/// One stage: its name for the timing line, whether the book needs it, and
/// what it computes.
struct Job<'a> {
    name: &'static str,
    need: Need,
    run: Run<'a>,
}

impl<'a> Job<'a> {
    fn new(
        name: &'static str,
        need: Need,
        run: impl FnOnce(&mut Outputs) -> Result<()> + Send + 'a,
    ) -> Self {
        Job {
            name,
            need,
            run: Box::new(run),
        }
    }
}

/// Runs every stage. The stages are independent, so they run in parallel,
/// each into its own [`Outputs`]; these are merged in book order, so the
/// result does not depend on which thread finishes first.
pub fn run_all(inputs: &Inputs, out: &mut Outputs) -> Result<()> {
    let path = &inputs.spinbot_path;
    let (data, bytes) = stage("spinbot data", || read_spinbot(path))?;
    let source = DataSource::new(inputs, &data, &bytes);
    let (data, source) = (&data, &source);
    let student = &inputs.student;
    let bench_file = inputs.root.join(crate::bench::BENCH_FILE);
    let bench_file = &bench_file;
    let jobs = vec![
        Job::new("model learning", Need::Homework, move |o| {
            model_learning(o, data, source)
        }),
        Job::new(
            "model comparison",
            Need::Beyond(&["spinbot.models", "spinbot.comparison"]),
            move |o| model_comparison(o, data, source),
        ),
        Job::new(
            "forward model",
            Need::Beyond(&["spinbot.forward"]),
            move |o| forward_model(o, data, source),
        ),
        Job::new("dmp", Need::Homework, dmp),
        Job::new("promp", Need::Homework, promp),
        Job::new("pendulum", Need::Beyond(&["pendulum"]), pendulum),
        Job::new("demonstrations", Need::Beyond(&["imitation"]), |o| {
            o.result("imitation", rlbook::course::imitation::report())
        }),
        Job::new("bench", Need::Beyond(&["bench"]), move |o| {
            bench(o, bench_file)
        }),
        Job::new("meta", Need::Homework, move |o| {
            o.result(
                "meta",
                serde_json::json!({
                    "crate_version": env!("CARGO_PKG_VERSION"),
                    "promp_sample_seed": PROMP_SAMPLE_SEED,
                    "student": student,
                }),
            )
        }),
    ];
    crate::panics::capture_in_this_process();
    let finished: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = jobs
            .into_iter()
            .map(|job| {
                let (name, need, run) = (job.name, job.need, job.run);
                let handle = scope.spawn(move || {
                    let start = std::time::Instant::now();
                    let mut own = Outputs::default();
                    let result = crate::panics::catching(|| {
                        // Test hook: a stage that panics, as a bug would make it.
                        if std::env::var(PANIC_HOOK).is_ok_and(|stage| stage == name) {
                            panic!("{PANIC_HOOK}={name}");
                        }
                        run(&mut own)
                    });
                    (result, own, start.elapsed())
                });
                (name, need, handle)
            })
            .collect();
        handles
            .into_iter()
            .map(|(name, need, h)| {
                // `catching` leaves no panic to propagate; a failed join
                // would be a panic in the bookkeeping around it.
                let joined = h.join().unwrap_or_else(|_| {
                    (
                        Err(anyhow!("panicked")),
                        Outputs::default(),
                        Default::default(),
                    )
                });
                (name, need, joined)
            })
            .collect()
    });
    let mut failed = None;
    let mut notes = Vec::new();
    for (name, need, (result, own, elapsed)) in finished {
        match (result, need) {
            (Ok(()), _) => {
                crate::print_timing(name, elapsed);
                out.merge(own);
            }
            (Err(e), Need::Homework) => {
                failed.get_or_insert(e.context(format!("stage `{name}` failed")));
            }
            (Err(e), Need::Beyond(keys)) => {
                let reason = format!("{e:#}");
                for key in keys {
                    out.mark_unavailable(key, &reason);
                }
                notes.push(format!(
                    "note: stage `{name}` could not run, its chapter says why: {reason}"
                ));
            }
        }
    }
    match failed {
        Some(e) => Err(e),
        None => {
            notes.iter().for_each(|n| eprintln!("{n}"));
            Ok(())
        }
    }
}

/// Reads and parses the Spinbot data; errors name the file, line and column.
/// Returns the bytes too, to compare them with the shipped file.
fn read_spinbot(path: &Path) -> Result<(SpinbotData, Vec<u8>)> {
    let bytes = std::fs::read(path)
        .with_context(|| format!("cannot read the Spinbot data file {}", path.display()))?;
    let data = SpinbotData::parse_bytes(&bytes, &path.display().to_string())?;
    Ok((data, bytes))
}

/// Which data file this build uses, as the book says it.
#[derive(Debug, Clone, serde::Serialize)]
struct DataSource {
    /// The file as the user named it (`spinbot.data_file`).
    data_file: String,
    /// It is byte for byte the simulation the project ships.
    data_is_shipped: bool,
    /// The sentence that says so, Markdown.
    data_source_sentence: String,
}

impl DataSource {
    fn new(inputs: &Inputs, data: &SpinbotData, bytes: &[u8]) -> DataSource {
        let data_is_shipped = std::fs::read(&inputs.shipped_spinbot).is_ok_and(|s| s == bytes);
        let file = crate::escape::code_span(&inputs.spinbot_display);
        let data_source_sentence = if data_is_shipped {
            format!(
                "This build uses the project's simulated Spinbot data, {file}, not a recording \
                 of the real robot: its answers to Problem 2.1 describe the simulation. Name \
                 another file in `report.toml` (`[data] spinbot = \"…\"`) or with \
                 `--spinbot-data` to answer on it."
            )
        } else if data.truth().is_some() {
            format!(
                "This build uses the Spinbot data file {file}, a simulation whose header states \
                 the true constants (not the one the project ships)."
            )
        } else {
            format!(
                "This build uses the Spinbot data file {file}, not the simulation the project \
                 ships."
            )
        };
        DataSource {
            data_file: inputs.spinbot_display.clone(),
            data_is_shipped,
            data_source_sentence,
        }
    }

    /// Adds the three keys to the `spinbot` section.
    fn add_to(&self, out: &mut Outputs) -> Result<()> {
        out.section_field("spinbot", "data_file", &self.data_file)?;
        out.section_field("spinbot", "data_is_shipped", self.data_is_shipped)?;
        out.section_field(
            "spinbot",
            "data_source_sentence",
            &self.data_source_sentence,
        )
    }
}

/// Problem 2.1: least-squares inverse dynamics, one figure per joint, θ table.
fn model_learning(out: &mut Outputs, data: &SpinbotData, source: &DataSource) -> Result<()> {
    let report = rlbook::spinbot::learning::homework(data)
        .with_context(|| format!("learning the model from {}", source.data_file))?;
    for s in &report.series {
        out.figure(&measured_vs_predicted(s, "predicted by the model"))?;
    }
    out.file(
        "spinbot-theta.md",
        rlbook::spinbot::learning::theta_table(&report).into_bytes(),
    );
    out.file(
        "spinbot-bias.md",
        rlbook::spinbot::learning::bias_table(&report).into_bytes(),
    );
    out.result("spinbot", &report)?;
    source.add_to(out)?;
    answers(out, rlbook::report::answers::model_learning(&report))
}

/// A logged signal (solid) and a model's prediction of it (dashed).
fn measured_vs_predicted(s: &MeasuredVsPredicted, model: &str) -> Figure {
    Figure::new(&s.figure, &s.title, "t [s]", &s.y_label, s.t.clone())
        .line("measured", s.measured.clone(), "measured", Style::solid(0))
        .line("predicted", s.predicted.clone(), model, Style::dashed(2))
}

/// Beyond 2.1 f: cross-validated comparison of inverse models. Extends the
/// `spinbot` section of `model_learning` with `models` and `comparison`.
fn model_comparison(out: &mut Outputs, data: &SpinbotData, source: &DataSource) -> Result<()> {
    let report = rlbook::spinbot::comparison::report(data)
        .with_context(|| format!("comparing the Spinbot models on {}", source.data_file))?;
    let index: Vec<f64> = (1..=report.models.len()).map(|i| i as f64).collect();
    let numbered: Vec<String> = report
        .models
        .iter()
        .enumerate()
        .map(|(i, m)| format!("{} {}", i + 1, m.name))
        .collect();
    let mut fig = Figure::new(
        "spinbot-models",
        &format!(
            "Cross-validated RMSE on held-out blocks per joint, relative to the signal's \
             standard deviation (log10); models {}",
            numbered.join(", ")
        ),
        "model (numbered as in the tables)",
        "log₁₀(CV RMSE / std(uⱼ)) [–]",
        index,
    )
    .x_name("model");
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
    out.file(
        "spinbot-models.md",
        rlbook::spinbot::comparison::comparison_table(&report).into_bytes(),
    );
    out.file(
        "spinbot-models-r2.md",
        rlbook::spinbot::comparison::r2_table(&report).into_bytes(),
    );
    out.section_field("spinbot", "models", &report.models)?;
    out.section_field("spinbot", "comparison", &report.comparison)
}

/// Beyond 2.1 g: the forward model, under `spinbot.forward`.
fn forward_model(out: &mut Outputs, data: &SpinbotData, source: &DataSource) -> Result<()> {
    let (forward, series) = rlbook::spinbot::comparison::forward_model(data)
        .with_context(|| format!("the forward model on {}", source.data_file))?;
    for s in &series {
        out.figure(&measured_vs_predicted(s, "forward model, held-out fold"))?;
    }
    out.section_field("spinbot", "forward", &forward)
}

/// Problem 2.2 a–e: DMP training, reproduction, goal and τ variants.
fn dmp(out: &mut Outputs) -> Result<()> {
    use rlbook::dmp::LineKind;
    use rlbook::report::plot::Panel;
    let demo = rlbook::course::imitation::single_demo();
    let report = rlbook::dmp::homework(&demo)?;
    for f in &report.figures {
        let mut fig = Figure::new(&f.id, &f.title, &f.x_label, &f.y_label, f.t.clone());
        let mut panel: Option<Panel> = None;
        let mut rollouts = 0;
        for line in &f.lines {
            match line.kind {
                LineKind::Demonstration => {
                    fig = fig.line(
                        &line.name,
                        line.values.clone(),
                        &line.label,
                        Style::solid(0),
                    );
                }
                LineKind::Rollout => {
                    rollouts += 1;
                    let style = Style::dashed(rollouts);
                    fig = fig.line(&line.name, line.values.clone(), &line.label, style);
                }
                LineKind::Goal => {
                    fig = fig.line(
                        &line.name,
                        line.values.clone(),
                        &line.label,
                        Style::reference(),
                    );
                }
                LineKind::Error => {
                    fig = fig.data(&line.name, line.values.clone());
                    let unit = f.y_label.rsplit_once(' ').map_or("", |(_, u)| u);
                    panel = Some(
                        Panel::new(&format!("error {unit}"))
                            .level(0.0, None, Style::reference())
                            .draw(&line.name, Some(&line.label), Style::solid(2)),
                    );
                }
            }
        }
        if let Some(panel) = panel {
            fig = fig.panel(panel);
        }
        out.figure(&fig)?;
    }
    answers(out, rlbook::report::answers::dmp(&report))?;
    out.result("dmp", &report)
}

/// Problem 2.2 f–i: basis, fits for N = 30, 20, 10, and via-point conditioning.
fn promp(out: &mut Outputs) -> Result<()> {
    let demos = rlbook::course::imitation::multi_demos();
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
        "φⱼ(t) [–]",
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
        fig = fig.data(&name, s.clone()).draw(
            &name,
            label,
            Style {
                width: 1,
                ..Style::solid(3)
            },
        );
    }
    fig = fig
        .draw("prior_mean", Some("prior mean"), Style::dashed(1))
        .draw("cond_mean", Some("conditioned mean"), Style::solid(2))
        .marker_with_error(c.t, c.y_star, c.var.sqrt(), "via point y* ± σ", 0)
        .inset(
            (c.t - VIA_INSET_SECONDS, c.t + VIA_INSET_SECONDS),
            (c.y_star - VIA_INSET_RAD, c.y_star + VIA_INSET_RAD),
            Corner::LowerRight,
        );
    out.figure(&fig)?;

    answers(out, rlbook::report::answers::promp(&report))?;
    out.result("promp", &report)
}

/// Adds a chapter's answer sentences to the `answers` section (each stage
/// adds its own questions' keys; the sections merge).
fn answers(out: &mut Outputs, answers: impl serde::Serialize) -> Result<()> {
    let serde_json::Value::Object(map) = serde_json::to_value(answers)? else {
        anyhow::bail!("answers serialize to an object");
    };
    out.section("answers").extend(map);
    Ok(())
}

/// Issue 6: the DMP variants tracked on the simulated double-link pendulum.
fn pendulum(out: &mut Outputs) -> Result<()> {
    use rlbook::pendulum::{DoubleLink, anim};
    let report = rlbook::pendulum::homework(&rlbook::course::imitation::single_demo())?;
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
            &format!("q{} [rad]", rlbook::report::prose::subscript(joint + 1)),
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
        "Applied torques of the plain variant and the torque limits",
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
    .level(limit, "torque limit", Style::reference())
    .level(-limit, "torque limit", Style::reference());
    out.figure(&torques)?;

    if let Some(f) = &report.feasible_series {
        let run = report
            .feasible
            .iter()
            .find(|r| r.name == f.name)
            .context("the feasible series has a run")?;
        let tau = run.tau.map_or("–".to_string(), |t| format!("{t:.3}"));
        let mut fig = Figure::new(
            "pendulum-feasible",
            &format!(
                "The {} slowed to τ = {tau}: the simulated arm (solid) and its DMP reference \
                 (dashed), torques limited to ±{limit} N m",
                run.label
            ),
            "t [s]",
            "q [rad]",
            f.t.clone(),
        );
        for (j, name) in ["q1", "q2"].iter().enumerate() {
            let reference = format!("{name}_ref");
            fig = fig
                .data(&reference, f.q_ref[j].clone())
                .draw(
                    &reference,
                    Some(&format!("{name} reference")),
                    Style::dashed(j + 1),
                )
                .line(
                    name,
                    f.q[j].clone(),
                    &format!("{name} arm"),
                    Style::solid(j + 1),
                );
        }
        out.figure(&fig)?;
        let torques = Figure::new(
            "pendulum-feasible-torques",
            &format!(
                "Applied torques of the {} at τ = {tau} and the limits",
                run.label
            ),
            "t [s]",
            "τ [N m]",
            f.t.clone(),
        )
        .line(
            "tau1",
            f.tau_applied[0].clone(),
            "τ1 (shoulder)",
            Style::solid(1),
        )
        .line(
            "tau2",
            f.tau_applied[1].clone(),
            "τ2 (elbow)",
            Style::solid(2),
        )
        .level(limit, "torque limit", Style::reference())
        .level(-limit, "torque limit", Style::reference());
        out.figure(&torques)?;
    }
    out.file(
        "pendulum-feasible.md",
        rlbook::pendulum::feasible_table(&report).into_bytes(),
    );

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
    let strip = anim::strip_svg(&arm, t, &plain.q, Some(&plain.q_ref), frames);
    out.svg_figure(&angles("pendulum-strip", &title, plain), strip)?;
    for (v, s) in report.variants.iter().zip(&report.series) {
        let id = format!("pendulum-anim-{}", v.name);
        let title = format!("Animation: {} on the simulated arm", v.label);
        let a = anim::animation(&arm, t, &s.q, Some(&s.q_ref), 50.0);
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
fn bench(out: &mut Outputs, path: &Path) -> Result<()> {
    let report = crate::bench::read_report(path)?;
    if report.ran {
        // The measurements ({stage, size, seconds, peak_bytes}, with the
        // machine and date) are published beside the book's other data.
        out.file(
            "bench.json",
            std::fs::read(path).with_context(|| format!("reading {}", path.display()))?,
        );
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

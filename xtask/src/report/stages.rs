//! The report's computations, one stage per chapter.
//!
//! Each stage calls the library for one homework problem and writes what
//! its report returns: the figures, drawings and tables of its
//! [`Exhibits`](crate::exhibits::Exhibits), and its numbers under its key of
//! `results.json` (the time series behind the figures stay in the figures'
//! CSV files). The section that several stages fill, `spinbot`, is built
//! in one place once all stages are done.
//!
//! A stage of the homework that fails (an error or a panic) fails the run.
//! A stage beyond the homework that fails leaves `{"unavailable": REASON}`
//! under each of its keys instead of results, and its chapter shows the
//! reason (`{{needs KEY}}`, see the preprocessor): the homework's answers
//! never wait on it.
//!
//! A stage that succeeds keeps its outputs for the next run (all but
//! `bench` and `meta`, which are always computed) under a key of the code
//! and the inputs it declares ([`Kept`], [`crate::report::cache`]); a run
//! with the same key loads them and says so on the stage's timing line.
//! Failures are never kept.

use crate::exhibits;
use crate::report::config::Config;
use crate::report::outputs::{Outputs, merged_objects};
use crate::report::student::Student;
use crate::report::{Options, stage};
use anyhow::{Context, Result, anyhow};
use rlbook::course::numpy::RandomState;
use rlbook::spinbot::data::SpinbotData;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Seed of the NumPy-compatible generator that draws the ProMP samples of 2.2 i.
pub const PROMP_SAMPLE_SEED: u32 = 0;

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
    /// How the run uses the outputs earlier runs kept.
    pub cache: crate::report::cache::Use,
}

impl Inputs {
    /// `--spinbot-data` (relative to the caller's directory), else
    /// `[data] spinbot` of `report.toml` (relative to that file), else the
    /// shipped file; the student from `report.toml` and the options.
    pub fn resolve(root: &Path, args: &Options, config: &Config) -> Inputs {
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
            cache: if args.cache_off {
                crate::report::cache::Use::Off
            } else if args.recompute {
                crate::report::cache::Use::StoreOnly
            } else {
                crate::report::cache::Use::LoadAndStore
            },
        }
    }
}

/// Test hook (the `test-hooks` feature only): the stage of this name
/// panics (see [`crate::report::panics`]).
#[cfg(feature = "test-hooks")]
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

/// Whether a stage's outputs are kept between runs ([`crate::report::cache`]).
enum Kept<'a> {
    /// They follow from the code and these inputs alone (none: from the
    /// code alone), so they are kept under a key of both.
    By(Vec<&'a [u8]>),
    /// Computed on every run: the stage reads a file of its own (`bench`)
    /// or settings that are not declared inputs (`meta`, the student), in a
    /// few milliseconds at most.
    Never,
}

/// One stage: its name for the timing line, whether the book needs it,
/// whether its outputs are kept, and what it computes.
struct Job<'a> {
    name: &'static str,
    /// Its work relative to the others' (its share of a run's CPU time, in
    /// percent), so that the longest stages start first.
    size: usize,
    need: Need,
    kept: Kept<'a>,
    run: Run<'a>,
}

impl<'a> Job<'a> {
    fn new(
        name: &'static str,
        need: Need,
        kept: Kept<'a>,
        run: impl FnOnce(&mut Outputs) -> Result<()> + Send + 'a,
    ) -> Self {
        Job {
            name,
            size: share_of_work(name),
            need,
            kept,
            run: Box::new(run),
        }
    }
}

/// A stage's share of a run's CPU time, in percent, as the stages' timing
/// lines show it: the order the stages start in. A stage not named here is
/// quick.
fn share_of_work(name: &str) -> usize {
    match name {
        "pendulum" => 30,
        "promp" => 25,
        "model comparison" => 25,
        "dmp" => 10,
        _ => 1,
    }
}

/// The parts of the section of `results.json` that several stages fill,
/// `spinbot`: each stage leaves its part in its [`Outputs`]
/// ([`Outputs::part`]), and [`run_all`] builds the sections from them in one
/// place once every stage has finished.
#[derive(Debug, Clone, Copy)]
enum Part {
    /// Problem 2.1's report (`spinbot`).
    Learning,
    /// The models beyond the homework, `models` and `comparison` (`spinbot`).
    Comparison,
    /// The forward model (`spinbot.forward`).
    Forward,
}

impl Part {
    /// Its name among the parts.
    fn name(self) -> &'static str {
        match self {
            Part::Learning => "learning",
            Part::Comparison => "comparison",
            Part::Forward => "forward",
        }
    }

    /// The dotted key of `results.json` its fields stand under.
    fn section(self) -> &'static str {
        match self {
            Part::Learning | Part::Comparison => "spinbot",
            Part::Forward => "spinbot.forward",
        }
    }

    /// Leaves `value` as this part of its section.
    fn leave(self, out: &mut Outputs, value: impl serde::Serialize) -> Result<()> {
        out.part(self.name(), self.section(), value)
    }

    /// Takes this part out of the run's outputs (`None`: its stage did not run).
    fn take(self, out: &mut Outputs) -> Option<Value> {
        out.take_part(self.name())
    }

    /// Takes a part of the homework, which its stage always leaves.
    fn required(self, out: &mut Outputs) -> Result<Value> {
        self.take(out)
            .with_context(|| format!("no stage left the part `{}`", self.name()))
    }
}

/// Runs every stage. The stages are independent, so they run in parallel,
/// each into its own [`Outputs`]; these are merged in book order, so the
/// result does not depend on which thread finishes first. `bytes` are the
/// Spinbot data file's, read by [`read_spinbot_file`].
pub fn run_all(inputs: &Inputs, bytes: Vec<u8>, out: &mut Outputs) -> Result<()> {
    let path = &inputs.spinbot_path;
    let data = stage("spinbot data", || parse_spinbot(path, &bytes))?;
    let source = DataSource::new(inputs, &data, &bytes);
    let (data, source) = (&data, &source);
    let student = &inputs.student;
    let bench_file = inputs.root.join(crate::bench::file::BENCH_FILE);
    let bench_file = &bench_file;
    // The Spinbot stages are computed from the data file's bytes alone
    // (hashed only for a run that uses the cache).
    let data_digest = match inputs.cache {
        crate::report::cache::Use::Off => [0; 8],
        _ => crate::report::cache::Digest::default()
            .piece(&bytes)
            .finish()
            .to_le_bytes(),
    };
    // The file's text is as large as the data again: gone before any stage runs.
    drop(bytes);
    let by_data = || Kept::By(vec![&data_digest]);
    let jobs = vec![
        Job::new("model learning", Need::Homework, by_data(), move |o| {
            let report = rlbook::spinbot::learning::homework(data)
                .with_context(|| format!("learning the model from {}", source.data_file))?;
            o.exhibits(&exhibits::spinbot::learning::exhibits(&report, data))?;
            let mut results = serde_json::to_value(&report)?;
            exhibits::overlay(&mut results, exhibits::spinbot::learning::prose(&report));
            Part::Learning.leave(o, results)
        }),
        Job::new(
            "model comparison",
            Need::Beyond(&["spinbot.models", "spinbot.comparison"]),
            by_data(),
            move |o| {
                let report = rlbook::spinbot::comparison::evaluate(data).with_context(|| {
                    format!("comparing the Spinbot models on {}", source.data_file)
                })?;
                o.exhibits(&exhibits::spinbot::comparison::exhibits(&report))?;
                let mut results = serde_json::to_value(&report)?;
                exhibits::overlay(&mut results, exhibits::spinbot::comparison::prose(&report));
                Part::Comparison.leave(o, results)
            },
        ),
        Job::new(
            "forward model",
            Need::Beyond(&["spinbot.forward"]),
            by_data(),
            move |o| {
                let forward = rlbook::spinbot::comparison::forward_model(data)
                    .with_context(|| format!("the forward model on {}", source.data_file))?;
                o.exhibits(&exhibits::spinbot::comparison::forward_exhibits(
                    &forward, data,
                ))?;
                Part::Forward.leave(o, &forward)
            },
        ),
        Job::new("dmp", Need::Homework, Kept::By(vec![]), move |o| {
            let demo = rlbook::course::imitation::single_demo();
            let report = rlbook::dmp::homework(&demo)?;
            o.exhibits(&exhibits::dmp::exhibits(&report, &demo))?;
            let explorer = exhibits::dmp::explorer::explorer(&report, &demo);
            o.file(
                exhibits::dmp::explorer::FILE,
                serde_json::to_vec(&explorer)?,
            );
            o.result_with_words("dmp", &report, exhibits::dmp::prose(&report))
        }),
        Job::new("promp", Need::Homework, Kept::By(vec![]), move |o| {
            let demos = rlbook::course::imitation::multi_demos();
            let mut rng = RandomState::new(PROMP_SAMPLE_SEED);
            let report = rlbook::promp::homework(&demos, &mut || rng.standard_normal())?;
            o.exhibits(&exhibits::promp::exhibits(&report))?;
            o.result("promp", &report)
        }),
        Job::new(
            "pendulum",
            Need::Beyond(&["pendulum"]),
            Kept::By(vec![]),
            |o| {
                let report = rlbook::pendulum::homework(&rlbook::course::imitation::single_demo())?;
                o.exhibits(&exhibits::pendulum::exhibits(&report))?;
                o.result_with_words("pendulum", &report, exhibits::pendulum::prose(&report))
            },
        ),
        Job::new(
            "demonstrations",
            Need::Beyond(&["imitation"]),
            Kept::By(vec![]),
            |o| o.result("imitation", rlbook::course::imitation::summary()),
        ),
        Job::new("bench", Need::Beyond(&["bench"]), Kept::Never, move |o| {
            bench(o, bench_file)
        }),
        Job::new("meta", Need::Homework, Kept::Never, move |o| {
            o.result(
                "meta",
                serde_json::json!({
                    "crate_version": env!("CARGO_PKG_VERSION"),
                    "promp_sample_seed": PROMP_SAMPLE_SEED,
                    "student": student,
                    // The submission's build sets it (`publish::SUBMISSION_KEY`).
                    "submission": false,
                }),
            )
        }),
    ];
    crate::report::panics::capture_in_this_process();
    let cache = match inputs.cache {
        crate::report::cache::Use::Off => None,
        _ => match crate::report::cache::Cache::of_this_exe() {
            Ok(cache) => Some(cache),
            Err(e) => {
                eprintln!("note: no stage's outputs are kept for the next run: {e:#}");
                None
            }
        },
    };
    let load = inputs.cache == crate::report::cache::Use::LoadAndStore;
    // A cache that cannot be written says so once, not once per stage.
    let store_failed = std::sync::Once::new();
    let (cache, store_failed) = (&cache, &store_failed);
    // Each stage leaves what it did in its own slot; the stages run on the
    // process's one budget of threads, the longest first.
    type Finished = (Result<bool>, Outputs, std::time::Duration);
    let mut slots: Vec<Option<Finished>> = jobs.iter().map(|_| None).collect();
    let labels: Vec<(&'static str, Need)> = jobs.iter().map(|j| (j.name, j.need)).collect();
    let sizes: Vec<usize> = jobs.iter().map(|j| j.size).collect();
    let tasks: Vec<crate::parallel::Task<'_>> = jobs
        .into_iter()
        .zip(slots.iter_mut())
        .map(|(job, slot)| {
            let Job {
                name, kept, run, ..
            } = job;
            let task = move || {
                let start = std::time::Instant::now();
                let key = match (cache, kept) {
                    (Some(cache), Kept::By(inputs)) => Some((cache, cache.key(name, &inputs))),
                    _ => None,
                };
                let mut own = Outputs::default();
                let result = crate::report::panics::catching(|| {
                    // Test hook: a stage that panics, as a bug would make it.
                    #[cfg(feature = "test-hooks")]
                    if std::env::var(PANIC_HOOK).is_ok_and(|stage| stage == name) {
                        panic!("{PANIC_HOOK}={name}");
                    }
                    if let Some(kept) = key
                        .as_ref()
                        .filter(|_| load)
                        .and_then(|(cache, key)| cache.load(key))
                    {
                        own = kept;
                        return Ok(true);
                    }
                    run(&mut own).map(|()| false)
                });
                // The timing line is the stage's own work: the
                // computation or the load, not the store after it.
                let elapsed = start.elapsed();
                if let (Ok(false), Some((cache, key))) = (&result, &key)
                    && let Err(e) = cache.store(key, &own)
                {
                    store_failed.call_once(|| {
                        eprintln!(
                            "note: the stages' outputs are not kept for the next run \
                             (stage `{name}`: {e:#})"
                        )
                    });
                }
                *slot = Some((result, own, elapsed));
            };
            Box::new(task) as crate::parallel::Task<'_>
        })
        .collect();
    crate::parallel::run(tasks, &sizes);
    let finished = labels.into_iter().zip(slots).map(|((name, need), slot)| {
        // `catching` leaves no panic to propagate: every slot is filled.
        let done = slot.unwrap_or_else(|| {
            (
                Err(anyhow!("panicked")),
                Outputs::default(),
                Default::default(),
            )
        });
        (name, need, done)
    });
    let mut failed = None;
    let mut unavailable = Vec::new();
    for (name, need, (result, own, elapsed)) in finished {
        match (result, need) {
            (Ok(loaded), _) => {
                let note = if loaded {
                    crate::report::cache::LOADED_NOTE
                } else {
                    ""
                };
                crate::report::print_timing_with(name, elapsed, note);
                out.merge(own);
            }
            (Err(e), Need::Homework) => {
                failed.get_or_insert(e.context(format!("stage `{name}` failed")));
            }
            (Err(e), Need::Beyond(keys)) => unavailable.push((name, keys, format!("{e:#}"))),
        }
    }
    if let Some(e) = failed {
        return Err(e);
    }
    // `spinbot`: Problem 2.1's report, the data file it was computed from,
    // and the models beyond the homework (absent when their stage could not
    // run, which then marks them unavailable).
    let learning = Part::Learning.required(out)?;
    let source = serde_json::to_value(source).context("serializing the data source")?;
    let comparison = Part::Comparison.take(out);
    let spinbot = merged_objects("spinbot", [learning, source].into_iter().chain(comparison))?;
    out.result_value("spinbot", spinbot);
    if let Some(forward) = Part::Forward.take(out) {
        out.section("spinbot")
            .insert("forward".to_string(), forward);
    }
    for (name, keys, reason) in &unavailable {
        for key in *keys {
            out.mark_unavailable(key, reason);
        }
        eprintln!("note: stage `{name}` could not run, its chapter says why: {reason}");
    }
    Ok(())
}

/// What errors call the Spinbot data file.
const SPINBOT_DATA_FILE: &str = "the Spinbot data file";

/// The bytes of the Spinbot data file `path`, read as an input must be
/// ([`crate::report::input::read`]: a regular file within
/// [`crate::report::input::DATA_LIMIT`]).
pub fn read_spinbot_file(path: &Path) -> Result<Vec<u8>> {
    Ok(crate::report::input::read(
        path,
        SPINBOT_DATA_FILE,
        crate::report::input::DATA_LIMIT,
    )?)
}

/// Parses the Spinbot data read from `path`; errors name the file, line and
/// column.
fn parse_spinbot(path: &Path, bytes: &[u8]) -> Result<SpinbotData> {
    Ok(SpinbotData::parse_bytes(
        bytes,
        &path.display().to_string(),
    )?)
}

/// Which data file this build uses: the facts the book's wording about it
/// is chosen by (`book/src/model-learning.md` and the introduction).
#[derive(Debug, Clone, serde::Serialize)]
struct DataSource {
    /// The file as the user named it (`spinbot.data_file`).
    data_file: String,
    /// Its file name alone, which the submission gives instead of a path.
    data_file_name: String,
    /// It is byte for byte the simulation the project ships.
    data_is_shipped: bool,
    /// Its header states the true constants of the robot that made it (a
    /// simulation).
    data_declares_truth: bool,
}

impl DataSource {
    fn new(inputs: &Inputs, data: &SpinbotData, bytes: &[u8]) -> DataSource {
        DataSource {
            data_file: inputs.spinbot_display.clone(),
            data_file_name: Path::new(&inputs.spinbot_display)
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
            data_is_shipped: read_spinbot_file(&inputs.shipped_spinbot).is_ok_and(|s| s == bytes),
            data_declares_truth: data.truth().is_some(),
        }
    }
}

/// Appendix "How the cost grows": reads the committed measurements of
/// `cargo xtask bench` (never measures: the report stays quick and
/// deterministic), fits the growth exponents, draws the log–log figures.
fn bench(out: &mut Outputs, path: &Path) -> Result<()> {
    let report = crate::bench::appendix::read_report(path)?;
    if report.ran {
        // The measurements ({stage, size, seconds, peak_bytes}, with the
        // machine and date) are published beside the book's other data.
        out.file(
            "bench.json",
            std::fs::read(path).with_context(|| format!("reading {}", path.display()))?,
        );
    }
    for fig in crate::bench::appendix::figures(&report) {
        out.figure(&fig)?;
    }
    out.file(
        "bench-summary.md",
        crate::bench::appendix::summary_table(&report).into_bytes(),
    );
    out.file(
        "bench-table.md",
        crate::bench::appendix::measurement_table(&report).into_bytes(),
    );
    out.file(
        "bench-report-stages.md",
        crate::bench::appendix::report_stages_table(&report).into_bytes(),
    );
    out.result("bench", &report)
}

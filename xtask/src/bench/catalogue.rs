//! What the bench measures: every timed computation as a [`StageInfo`] (what
//! one call computes, the size that varies, the theory's cost and how its
//! leading term grows) and the
//! appendix's figures, each
//! a set of stages drawn against their shared size. The costs are the
//! operation counts the appendix derives for least squares (Problem 2.1 d),
//! DMP training (2.2 c) and ProMP fitting and conditioning (2.2 g, i).

use rlbook::course::numpy::promp_time_grid;
use rlbook::dmp::DmpConfig;
use rlbook::spinbot::learning::PARAMETERS;
use rlbook::stats::growth::Growth;
use std::sync::LazyLock;

/// ProMP basis functions in the sweep over demonstrations (the homework's N).
pub(super) const PROMP_BASIS: usize = 30;

/// Steps of the DMP basis sweep: well above the largest N, so that the
/// QR's `2TN² − 2N³/3` flops stay close to their leading term `2TN²`.
pub(super) const DMP_BASIS_STEPS: usize = 5000;

/// Joints of the Spinbot: each sample gives this many rows of Φ.
pub(super) const SPINBOT_JOINTS: usize = 3;

/// Stage id of the batch least-squares solver.
pub(super) const LS_BATCH: &str = "ls-batch";
/// Stage id of the streaming least-squares solver.
pub(super) const LS_STREAMING: &str = "ls-streaming";
/// Stage id of DMP training against the number of basis functions.
pub(super) const DMP_TRAIN_BASIS: &str = "dmp-train-basis";
/// Stage id of DMP training against the number of time steps.
pub(super) const DMP_TRAIN_STEPS: &str = "dmp-train-steps";
/// Stage id of fitting a ProMP.
pub(super) const PROMP_FIT: &str = "promp-fit";
/// Stage id of conditioning a ProMP on a via point.
pub(super) const PROMP_CONDITION: &str = "promp-condition";
/// Stage id of the whole report.
pub(super) const REPORT: &str = "report";

/// One timed computation and the theory of its cost.
#[derive(Debug, Clone)]
pub(super) struct StageInfo {
    /// Id in `bench.json` and key under `bench.stages` of `results.json`.
    pub id: &'static str,
    /// What one call computes, as a name that may open a sentence.
    pub what: String,
    /// The size that varies, with its symbol (`samples n`).
    pub size_name: &'static str,
    /// The size's symbol.
    pub symbol: &'static str,
    /// The theory's cost, in LaTeX.
    pub theory: &'static str,
    /// How the leading term of that cost grows with the size.
    pub predicted: Growth,
}

/// The stages, in the order of the appendix's table.
pub(super) static STAGES: LazyLock<[StageInfo; 7]> = LazyLock::new(|| {
    [
        StageInfo {
            id: LS_BATCH,
            what: format!("Batch least squares (stack Φ of {SPINBOT_JOINTS}n × {PARAMETERS}, SVD)"),
            size_name: "samples n",
            symbol: "n",
            theory: r"O(n\,p^2)",
            predicted: Growth::Linear,
        },
        StageInfo {
            id: LS_STREAMING,
            what: "Streaming least squares (Givens QR update per row)".into(),
            size_name: "samples n",
            symbol: "n",
            theory: r"O(n\,p^2)",
            predicted: Growth::Linear,
        },
        StageInfo {
            id: DMP_TRAIN_BASIS,
            what: format!("DMP training, T = {DMP_BASIS_STEPS} steps, 2 joints (Ψ, then QR)"),
            size_name: "basis functions N",
            symbol: "N",
            theory: r"O(T N^2)",
            predicted: Growth::Quadratic,
        },
        StageInfo {
            id: DMP_TRAIN_STEPS,
            what: format!(
                "DMP training, N = {} basis functions, 2 joints (Ψ, then QR)",
                DmpConfig::HOMEWORK.n_basis
            ),
            size_name: "time steps T",
            symbol: "T",
            theory: r"O(T N^2)",
            predicted: Growth::Linear,
        },
        StageInfo {
            id: PROMP_FIT,
            what: format!(
                "ProMP fit, N = {PROMP_BASIS}, T = {} (QR of Φ, weights, Gaussian)",
                promp_time_grid().len()
            ),
            size_name: "demonstrations M",
            symbol: "M",
            theory: r"O(M T N) + O(T N^2) + O(M N^2)",
            predicted: Growth::Linear,
        },
        StageInfo {
            id: PROMP_CONDITION,
            what: format!("ProMP conditioning on one via point, N = {PROMP_BASIS}"),
            size_name: "demonstrations M",
            symbol: "M",
            theory: r"O(N^2)",
            predicted: Growth::Constant,
        },
        StageInfo {
            id: REPORT,
            what: "The whole report (every stage, the figures and the book) on n simulated \
                   Spinbot samples"
                .into(),
            size_name: "samples n",
            symbol: "n",
            theory: r"O(n)",
            predicted: Growth::Linear,
        },
    ]
});

/// The stage with this id.
pub(super) fn stage_info(id: &str) -> Option<&'static StageInfo> {
    STAGES.iter().find(|s| s.id == id)
}

/// What a figure draws against the size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Quantity {
    /// The median time of one call, with a dashed line of the theory's
    /// slope through each stage's largest point.
    Time,
    /// The peak heap above the baseline.
    PeakHeap,
}

/// One log–log figure of the appendix.
#[derive(Debug, Clone, Copy)]
pub(super) struct FigureInfo {
    /// Figure id (file name and `{{figure …}}` reference).
    pub id: &'static str,
    /// Caption once measured; without measurements it ends in "not measured yet".
    pub title: &'static str,
    /// The stages drawn. They are measured together, so they share their
    /// sizes and the x axis (labelled with the first stage's size).
    pub stages: &'static [&'static str],
    /// What is drawn against the size.
    pub quantity: Quantity,
}

/// Id of the figure of peak heap against samples for least squares.
pub(super) const MEMORY_FIGURE: &str = "bench-ls-memory";

/// The figures, in the order they are written.
pub(super) const FIGURES: [FigureInfo; 6] = [
    FigureInfo {
        id: "bench-ls",
        title: "Least squares: time against samples (log–log)",
        stages: &[LS_BATCH, LS_STREAMING],
        quantity: Quantity::Time,
    },
    FigureInfo {
        id: "bench-dmp-basis",
        title: "DMP training: time against basis functions (log–log)",
        stages: &[DMP_TRAIN_BASIS],
        quantity: Quantity::Time,
    },
    FigureInfo {
        id: "bench-dmp-steps",
        title: "DMP training: time against time steps (log–log)",
        stages: &[DMP_TRAIN_STEPS],
        quantity: Quantity::Time,
    },
    FigureInfo {
        id: "bench-promp",
        title: "ProMP: time against demonstrations (log–log)",
        stages: &[PROMP_FIT, PROMP_CONDITION],
        quantity: Quantity::Time,
    },
    FigureInfo {
        id: "bench-report",
        title: "The whole report: time against Spinbot samples (log–log)",
        stages: &[REPORT],
        quantity: Quantity::Time,
    },
    FigureInfo {
        id: MEMORY_FIGURE,
        title: "Least squares: peak heap against samples (log–log)",
        stages: &[LS_BATCH, LS_STREAMING],
        quantity: Quantity::PeakHeap,
    },
];

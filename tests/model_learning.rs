//! Problem 2.1: least squares on the course's data against an independent
//! computation, recovery of the simulator's truth from the shipped data,
//! and every parser error's message.

use rlbook::model_learning::{
    G_RELATIVE_TOLERANCE, ModelError, R2_ACCEPTABLE, STANDARD_GRAVITY, homework, theta_table,
};
use rlbook::spinbot_data::SpinbotData;
use rlbook::spinbot_sim::{SimConfig, simulate};

const COURSE_FILE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/reference/spinbotdata.txt"
);
const SHIPPED_FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/spinbotdata.txt");

fn course_data() -> Option<SpinbotData> {
    let Ok(text) = std::fs::read_to_string(COURSE_FILE) else {
        eprintln!("note: {COURSE_FILE} is absent; skipping the comparison with the course's data");
        return None;
    };
    Some(SpinbotData::parse(&text, COURSE_FILE).expect("the course's file parses"))
}

fn shipped_data() -> SpinbotData {
    let text = std::fs::read_to_string(SHIPPED_FILE).expect("data/spinbotdata.txt is committed");
    SpinbotData::parse(&text, SHIPPED_FILE).expect("the shipped file parses")
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// θ by per-block closed forms, without Φ, SVD or nalgebra: θ1, θ3 are the
/// slope and intercept of the simple regression of u1 on q̈1 (only the u1
/// block holds them); θ2 is the one-parameter fit of u2 and u3 on their
/// features together.
fn closed_form_theta(d: &SpinbotData) -> [f64; 3] {
    let (q, qd, qdd, u) = (d.q(), d.qd(), d.qdd(), d.u());
    let (a, b) = (&qdd[0], &u[0]);
    let (ma, mb) = (mean(a), mean(b));
    let sab: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let saa: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let slope = sab / saa;
    let (mut fu, mut ff) = (0.0, 0.0);
    for k in 0..d.len() {
        let f2 = 2.0 * qd[2][k] * qd[1][k] * q[2][k] + q[2][k] * q[2][k] * qdd[1][k];
        let f3 = qdd[2][k] - q[2][k] * qd[1][k] * qd[1][k];
        fu += f2 * u[1][k] + f3 * u[2][k];
        ff += f2 * f2 + f3 * f3;
    }
    [slope, fu / ff, mb - slope * ma]
}

fn assert_relative(actual: f64, expected: f64, tolerance: f64, what: &str) {
    let relative = (actual - expected).abs() / expected.abs();
    assert!(
        relative <= tolerance,
        "{what}: {actual} vs {expected} (relative {relative:e})"
    );
}

#[test]
fn course_theta_matches_closed_form_and_verdicts_follow_numbers() {
    let Some(data) = course_data() else { return };
    let report = homework(&data).unwrap();
    let expected = closed_form_theta(&data);
    for (i, (learned, independent)) in report.theta.iter().zip(expected).enumerate() {
        assert_relative(*learned, independent, 1e-9, &format!("θ{}", i + 1));
    }
    assert_eq!(
        (
            report.samples,
            report.phi_rows,
            report.phi_cols,
            report.u_rows
        ),
        (100, 300, 3, 300)
    );
    assert_relative(report.m2, expected[1], 1e-9, "m2");
    assert_relative(report.m1, expected[0] - expected[1], 1e-8, "m1");
    assert_relative(report.g, expected[2] / expected[0], 1e-9, "g");

    // Per-joint RMSE and R² recomputed from the series the figures plot.
    for j in 0..3 {
        let s = &report.series[j];
        let r: Vec<f64> = s
            .measured
            .iter()
            .zip(&s.predicted)
            .map(|(m, p)| m - p)
            .collect();
        let rmse = (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt();
        let m = mean(&s.measured);
        let total: f64 = s.measured.iter().map(|x| (x - m).powi(2)).sum();
        let r2 = 1.0 - r.iter().map(|x| x * x).sum::<f64>() / total;
        assert_relative(report.rmse[j], rmse, 1e-12, "rmse");
        assert!((report.r2[j] - r2).abs() < 1e-12, "R² of joint {j}");
        assert_eq!(s.t[1], 0.002);
    }

    // The verdicts are the numbers' consequences.
    assert_eq!(report.masses_plausible, report.m1 > 0.0 && report.m2 > 0.0);
    assert_eq!(
        report.gravity_plausible,
        (report.g - STANDARD_GRAVITY).abs() <= G_RELATIVE_TOLERANCE * STANDARD_GRAVITY
    );
    assert_eq!(
        report.accuracy_acceptable,
        report.r2.iter().all(|&r| r >= R2_ACCEPTABLE)
    );
    assert_eq!(
        report.plausibility_verdict.starts_with("Yes"),
        report.model_plausible
    );
    assert_eq!(
        report.accuracy_verdict.contains("is acceptable"),
        report.accuracy_acceptable
    );
    // What the course's file actually shows: m1 comes out negative and the
    // two equations holding m2 disagree, so the model is judged implausible.
    assert!(report.m1 < 0.0 && !report.m2_consistent && !report.model_plausible);
    assert!(
        report
            .plausibility_verdict
            .contains("m₁ = θ₁ − θ₂ comes out negative")
    );
    assert!(report.truth.is_none() && report.truth_verdict.is_empty());
    // With joint-2 inertia and friction features the constants become
    // plausible, and m2 agrees with the u3 equation's.
    let extended = report.extended.as_ref().unwrap();
    assert!(extended.plausible && extended.improves[1], "{extended:?}");
    assert!((extended.m2 - report.m2_from_u3).abs() < 0.01);
    assert!(extended.verdict.contains("become physically plausible"));
    assert!(!theta_table(&report).contains("true value"));
}

/// The shipped file was simulated with m1 = 2 kg, m2 = 1 kg, g = 9.81 m/s².
/// Noise on u (0.1 N) and on the differenced accelerations (≈ 0.7 m/s²)
/// gives standard errors of 0.4 % (m1), 0.25 % (m2) and 0.5 % (g); pairing
/// each force with the mean acceleration of the following 2 ms (the forward
/// difference) while the state is taken at the sample adds a bias of about
/// 0.25 % on the masses. So every value must lie within 3 standard errors
/// and within 1 % of the truth.
#[test]
fn shipped_data_recover_the_simulators_truth() {
    let data = shipped_data();
    let truth = data
        .truth()
        .expect("the shipped file declares its truth")
        .parameters;
    let report = homework(&data).unwrap();
    let checks = [
        ("m1", report.m1, report.m1_std_error, truth.m1),
        ("m2", report.m2, report.m2_std_error, truth.m2),
        ("g", report.g, report.g_std_error, truth.g),
    ];
    for (name, value, se, true_value) in checks {
        assert!(
            (value - true_value).abs() <= 3.0 * se,
            "{name} = {value} ± {se}, truth {true_value}"
        );
        assert_relative(value, true_value, 0.01, name);
    }
    assert!(
        report.model_plausible && report.accuracy_acceptable,
        "{report:?}"
    );
    assert!(
        report
            .truth_verdict
            .contains("within three standard errors")
    );
    assert_eq!(report.truth, Some(truth));
    let table = theta_table(&report);
    assert!(
        table.contains("true value") && table.lines().count() == 5,
        "{table}"
    );
}

#[test]
fn shipped_file_is_exactly_what_the_simulator_makes() {
    let committed =
        std::fs::read_to_string(SHIPPED_FILE).expect("data/spinbotdata.txt is committed");
    let fresh = simulate(&SimConfig::default()).unwrap();
    assert!(
        committed == fresh,
        "data/spinbotdata.txt is stale: regenerate it with \
         `cargo xtask simulate-spinbot`"
    );
}

#[test]
fn unexcited_data_are_not_identifiable() {
    // q̈1 constant: (m1 + m2) q̈1 and (m1 + m2) g cannot be told apart.
    let row = |v: f64| format!("{v} {v} {v}\n");
    let mut text = String::new();
    for (r, v) in [
        0.0, 0.1, 0.5, 0.2, 1.0, 0.3, 2.0, 4.0, -1.0, 35.0, 1.5, -0.5,
    ]
    .iter()
    .enumerate()
    {
        text.push_str(&if r == 1 {
            "0.1 0.2 0.3\n".to_owned()
        } else {
            row(*v)
        });
    }
    let data = SpinbotData::parse(&text, "flat.txt").unwrap();
    let error = homework(&data).unwrap_err();
    assert!(matches!(error, ModelError::NotIdentifiable { .. }));
    assert!(
        error
            .to_string()
            .contains("does not excite every parameter"),
        "{error}"
    );
}

/// A valid 12 × 2 matrix, one row per line.
fn rows() -> Vec<String> {
    (0..12).map(|r| format!("{r}.0 {r}.5")).collect()
}

fn parse_error(text: &str) -> String {
    SpinbotData::parse(text, "bad.txt").unwrap_err().to_string()
}

#[test]
fn parser_errors_name_file_line_column_and_problem() {
    assert_eq!(parse_error(""), "bad.txt:1:1: no data: the file is empty");
    assert_eq!(
        parse_error("# only\n\n# comments\n"),
        "bad.txt:3:1: no data: the file's 3 line(s) are all blank or comments (2 comment line(s))"
    );

    let eleven = rows()[..11].join("\n");
    assert_eq!(
        parse_error(&eleven),
        "bad.txt:12:1: expected 12 rows (q1..q3, qd1..qd3, qdd1..qdd3, u1..u3), found 11"
    );
    let fourteen = format!("{}\n  1 2\n3 4\n", rows().join("\n"));
    assert_eq!(
        parse_error(&fourteen),
        "bad.txt:13:3: expected 12 rows (q1..q3, qd1..qd3, qdd1..qdd3, u1..u3), found 14"
    );

    let mut short = rows();
    short[4] = "4.0".to_owned();
    assert_eq!(
        parse_error(&format!("# header\n{}", short.join("\n"))),
        "bad.txt:6:4: row 5 (qd2) has 1 values, expected 2 as in row 1 (q1)"
    );
    let mut long = rows();
    long[9] = "9.0 9.5  9.9 10".to_owned();
    assert_eq!(
        parse_error(&long.join("\n")),
        "bad.txt:10:10: row 10 (u1) has 4 values, expected 2 as in row 1 (q1)"
    );

    let mut word = rows();
    word[2] = "2.0 2.5x".to_owned();
    assert_eq!(
        parse_error(&word.join("\n")),
        "bad.txt:3:5: `2.5x` is not a number"
    );
    for (token, column) in [("NaN", 5), ("-inf", 5), ("1e400", 5)] {
        let mut bad = rows();
        bad[7] = format!("7.0 {token}");
        assert_eq!(
            parse_error(&bad.join("\n")),
            format!("bad.txt:8:{column}: `{token}` is NaN or infinite; every value must be finite")
        );
    }

    let mut fortran = rows();
    fortran[0] = "1.0D-03 -2.5d+01".to_owned();
    let data = SpinbotData::parse(&fortran.join("\n"), "f.txt").unwrap();
    assert_eq!(data.q()[0], vec![1e-3, -25.0]);
}

#[test]
fn truth_header_errors_and_round_trip() {
    let body = rows().join("\n");
    let with = |header: &str| format!("# a comment\n{header}\n{body}");
    let data =
        SpinbotData::parse(&with("# truth m1=2 m2=1.5 g=9.81 noise_u=0.1"), "t.txt").unwrap();
    let truth = data.truth().unwrap();
    assert_eq!(
        (truth.parameters.m1, truth.parameters.m2, truth.parameters.g),
        (2.0, 1.5, 9.81)
    );
    assert_eq!((truth.noise_q, truth.noise_u), (None, Some(0.1)));
    // "# truthful" is an ordinary comment.
    assert!(
        SpinbotData::parse(&with("# truthful remark"), "t.txt")
            .unwrap()
            .truth()
            .is_none()
    );

    let cases = [
        (
            "# truth m1=2 g=9.81",
            "bad `# truth` header: `m2` is missing",
        ),
        (
            "# truth m1=2 m2=1 g=9.81 mass=3",
            "bad `# truth` header: unknown key `mass` (known: m1, m2, g, noise_q, noise_qd, noise_u)",
        ),
        (
            "# truth m1=2 m1=3 m2=1 g=9.81",
            "bad `# truth` header: `m1` given twice",
        ),
        (
            "# truth m1=2 m2 g=9.81",
            "bad `# truth` header: `m2` is not key=value",
        ),
        (
            "# truth m1=two m2=1 g=9.81",
            "bad `# truth` header: m1: `two` is not a number",
        ),
    ];
    for (header, message) in cases {
        assert_eq!(
            SpinbotData::parse(&with(&format!("  {header}")), "t.txt")
                .unwrap_err()
                .to_string(),
            format!("t.txt:2:3: {message}")
        );
    }
    let twice = format!("# truth m1=2 m2=1 g=9.81\n# truth m1=2 m2=1 g=9.81\n{body}");
    assert_eq!(
        parse_error(&twice),
        "bad.txt:2:1: bad `# truth` header: a second `# truth` line"
    );
}

/// Every `{{res spinbot.…}}` placeholder of the chapter names a field of the
/// serialized report (except `data_file` and `data_source_sentence`, which
/// the xtask adds).
#[test]
fn chapter_placeholders_resolve_in_the_report() {
    let chapter_path = concat!(env!("CARGO_MANIFEST_DIR"), "/book/src/model-learning.md");
    let chapter = std::fs::read_to_string(chapter_path).unwrap();
    let json = serde_json::to_value(homework(&shipped_data()).unwrap()).unwrap();
    let mut count = 0;
    for piece in chapter.split("{{res spinbot.").skip(1) {
        let key = piece.split(['}', ' ']).next().unwrap();
        if ["data_file", "data_source_sentence"].contains(&key) {
            continue;
        }
        let mut node = &json;
        for part in key.split('.') {
            node = match part.parse::<usize>() {
                Ok(i) => &node[i],
                Err(_) => &node[part],
            };
        }
        assert!(
            !node.is_null(),
            "{{{{res spinbot.{key}}}}} does not resolve"
        );
        count += 1;
    }
    assert!(count > 40, "only {count} placeholders found");
    for figure in ["spinbot-u1", "spinbot-u2", "spinbot-u3"] {
        assert!(chapter.contains(&format!("{{{{figure {figure}}}}}")));
    }
}

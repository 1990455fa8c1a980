//! The built book in a real browser (headless Chromium): what a reader does
//! with it works. Every test needs Chromium (and the print test poppler's
//! `pdftotext`), so they are ignored unless asked for (`--include-ignored`,
//! which `.ci/run` passes after installing both).

mod common;

use common::browser::{
    dom_after_script, dom_after_script_with, file_url, findings, iframe_page, printed_text,
};
use common::{assert_success, report, sandbox};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The word the search test types, and the section it must find.
const QUERY: &str = "conditioning";
const EXPECTED: &str = "promp.html#q-2-2-i";
const EXPECTED_TITLE: &str = "Conditioning on a via point";

/// The chapter with the animations, and how many it shows.
const ANIMATED: &str = "book/build/pendulum.html";
const ANIMATIONS: usize = 5;

/// One book built for all tests of this file (they only read it).
fn book() -> &'static Path {
    static BOOK: OnceLock<PathBuf> = OnceLock::new();
    BOOK.get_or_init(|| {
        let sb = sandbox("browser");
        assert_success(&report(&sb, &sb.join("data/spinbotdata.txt")));
        sb
    })
}

#[test]
#[ignore = "needs Chromium and poppler-utils (.ci/run installs them)"]
fn search_finds_the_promp_conditioning_section() {
    let sb = book();
    let check = format!(
        r##"
  // Open the search bar with its key, as a reader does, then type.
  doc.body.dispatchEvent(new win.KeyboardEvent("keydown", {{ key: "s", bubbles: true }}));
  const bar = doc.getElementById("mdbook-searchbar");
  await until(() => !doc.getElementById("mdbook-search-wrapper").classList.contains("hidden"), 2000);
  for (const c of "{QUERY}") {{
    bar.value += c;
    bar.dispatchEvent(new win.KeyboardEvent("keyup", {{ key: c, bubbles: true }}));
  }}
  const results = () => doc.querySelectorAll("#mdbook-searchresults li a");
  await until(() => results().length > 0, 4000);
  // `promp.html?highlight=conditioning#q-2-2-i` → `promp.html#q-2-2-i`
  for (const a of results()) report(a.getAttribute("href").replace(/\?[^#]*/, "") + " " + a.textContent);
"##
    );
    let page = iframe_page(
        sb,
        "search-test.html",
        &sb.join("book/build/index.html"),
        (1280, 900),
        &check,
    );
    let found = findings(&dom_after_script(&page));
    assert!(
        !found.iter().any(|l| l.starts_with("error:")),
        "the search did not run: {found:?}"
    );
    assert!(
        found
            .iter()
            .any(|l| l.starts_with(&format!("{EXPECTED} ")) && l.contains(EXPECTED_TITLE)),
        "searching `{QUERY}` did not list {EXPECTED}: {found:?}"
    );
}

/// For every animation of the pendulum chapter, a line
/// `FILE paused-at-load paused-after-click label paused-after-second-click time`.
const ANIMATION_CHECK: &str = r##"
  const objects = [...doc.querySelectorAll("object.animation-live")];
  for (const o of objects) {
    const ready = () => {
      const b = o.contentDocument && o.contentDocument.getElementById("pause");
      return b && b.getAttribute("visibility") === "visible";
    };
    await until(ready, 4000);
    const svg = o.contentDocument.documentElement;
    const button = o.contentDocument.getElementById("pause");
    const click = () => button.dispatchEvent(new o.contentWindow.MouseEvent("click", { bubbles: true }));
    await sleep(500);
    const atLoad = svg.animationsPaused();
    const time = svg.getCurrentTime().toFixed(2);
    click();
    const afterClick = svg.animationsPaused();
    const label = o.contentDocument.getElementById("pause-label").textContent;
    click();
    report([o.getAttribute("data"), atLoad, afterClick, label, svg.animationsPaused(), time].join(" "));
  }
"##;

/// The animations' lines of [`ANIMATION_CHECK`], one per animation.
fn animation_states(extra: &[&str], name: &str) -> Vec<Vec<String>> {
    let sb = book();
    let page = iframe_page(sb, name, &sb.join(ANIMATED), (1280, 900), ANIMATION_CHECK);
    let found = findings(&dom_after_script_with(&file_url(&page), extra));
    assert!(
        !found.iter().any(|l| l.starts_with("error:")),
        "the animations did not load: {found:?}"
    );
    assert_eq!(found.len(), ANIMATIONS, "{found:?}");
    found
        .iter()
        .map(|l| l.split(' ').map(str::to_string).collect())
        .collect()
}

#[test]
#[ignore = "needs Chromium and poppler-utils (.ci/run installs them)"]
fn animations_play_and_pause_with_their_button() {
    for s in animation_states(&[], "animations.html") {
        let time: f64 = s[5].parse().unwrap();
        assert_eq!(
            s[1..5],
            ["false", "true", "play", "false"],
            "{}: not playing at load, or the button does not pause and resume it",
            s[0]
        );
        assert!(time > 0.0, "{}: no time has passed ({time} s)", s[0]);
    }
}

#[test]
#[ignore = "needs Chromium and poppler-utils (.ci/run installs them)"]
fn animations_stand_still_when_reduced_motion_is_asked_for() {
    for s in animation_states(&["--force-prefers-reduced-motion"], "reduced-motion.html") {
        assert_eq!(
            s[1..5],
            ["true", "false", "pause", "true"],
            "{}: moves at load despite reduced motion, or its button does not start it",
            s[0]
        );
        assert_eq!(s[5], "0.00", "{}: paused away from its first frame", s[0]);
    }
}

#[test]
#[ignore = "needs Chromium and poppler-utils (.ci/run installs them)"]
fn animations_print_as_strips_of_frames() {
    let sb = book();
    let text = printed_text(&sb.join(ANIMATED), &sb.join("pendulum.pdf"));
    // Every strip labels its first frame; the chapter's own strip of the
    // plain variant is one more (pdftotext may break lines).
    let flat = text.split_whitespace().collect::<Vec<_>>().join(" ");
    let strips = flat.matches("t = 0.00 s").count();
    assert_eq!(strips, ANIMATIONS + 1, "{flat}");
    let live = format!(" s {}", xtask::exhibits::pendulum::anim::TIME_NOTE);
    assert!(
        !flat.contains(&live),
        "a live animation was printed: {flat}"
    );
}

/// The chapter with the DMP explorer.
const DMP_PAGE: &str = "book/build/dmp.html";

/// How closely the page's numbers must equal the library's.
const EXACT: f64 = 1e-9;

/// Slider moves timed for the redraw's median.
const REDRAWS: usize = 60;

/// One frame at 60 Hz, ms: the redraw the explorers are meant to stay within.
const FRAME_MS: f64 = 16.0;

/// The URLs that pages asked Chromium's network stack for, read from its
/// network log (`--log-net-log`). A page's own files are not loaded through
/// it; Chromium's own requests (its clock, updates) name no origin as their
/// initiator, a page's name the page's (`null` for a `file:` page).
fn page_requests(net_log: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(net_log).expect("Chromium wrote its network log");
    let log: serde_json::Value = serde_json::from_str(&text).expect("the network log is JSON");
    let mut urls: Vec<String> = log["events"]
        .as_array()
        .expect("the network log lists events")
        .iter()
        .map(|e| &e["params"])
        .filter(|p| {
            p["initiator"]
                .as_str()
                .is_some_and(|i| i != "not an origin")
        })
        .filter_map(|p| p["url"].as_str().map(str::to_string))
        .collect();
    urls.dedup();
    urls
}

/// The DMP parameter sets the page is checked on: the homework's five
/// rollouts (the demonstrated goal, the two new goals, τ = 0.5 and 1.5),
/// a moved start, and everything moved at once.
fn dmp_cases(dmp: &rlbook::dmp::Dmp) -> Vec<([f64; 2], f64, [f64; 2])> {
    use rlbook::dmp::{COURSE_START, GOAL_VARIANTS, TAU_VARIANTS};
    let demonstrated = [dmp.goal()[0], dmp.goal()[1]];
    let mut cases = vec![(demonstrated, dmp.tau(), COURSE_START)];
    cases.extend(GOAL_VARIANTS.map(|g| (g, dmp.tau(), COURSE_START)));
    cases.extend(TAU_VARIANTS.map(|tau| (demonstrated, tau, COURSE_START)));
    cases.push((demonstrated, dmp.tau(), [-2.8, 0.3]));
    cases.push(([-0.6, 1.1], 0.8, [-3.3, -0.2]));
    cases
}

#[test]
#[ignore = "needs Chromium and poppler-utils (.ci/run installs them)"]
fn the_dmp_explorer_computes_as_the_library_redraws_within_a_frame_and_fetches_nothing() {
    let sb = book();
    let demo = rlbook::course::imitation::single_demo();
    let dmp = rlbook::dmp::homework(&demo).unwrap().runs.dmp;
    let cases = dmp_cases(&dmp);
    let params: Vec<String> = cases
        .iter()
        .map(|(g, tau, s)| format!("{{\"goal\":{g:?},\"tau\":{tau:?},\"start\":{s:?}}}"))
        .collect();
    let check = format!(
        r##"
  const root = doc.getElementById("explorer-dmp");
  report("shown " + (root && !root.hidden));
  const cases = [{cases}];
  cases.forEach((p, i) => {{
    const r = win.rlbook.dmp(p);
    report("case " + i + " " + JSON.stringify({{ t: r.t, q: r.q }}));
  }});
  // The homework's case when nothing is given.
  report("default " + JSON.stringify(win.rlbook.dmp({{}}).q[1].slice(-1)));
  const tau = [...root.querySelectorAll("input[type=range]")].find(
    s => s.labels[0] && s.labels[0].textContent === "τ");
  const times = [];
  for (let i = 0; i < {REDRAWS}; i++) {{
    tau.value = String(0.25 + (1.75 * i) / {REDRAWS});
    const t0 = win.performance.now();
    tau.dispatchEvent(new win.Event("input", {{ bubbles: true }}));
    times.push(win.performance.now() - t0);
  }}
  times.sort((a, b) => a - b);
  report("redraw " + times[times.length >> 1]);
  report("readout " + root.querySelector(".explorer-readout").textContent);
  // What the page loads: resource timing (Chromium lists no `file:` loads
  // there, so any entry is suspect) and every element that loads something.
  for (const w of [win, window])
    for (const e of w.performance.getEntriesByType("resource")) report("resource " + e.name);
  for (const e of doc.querySelectorAll("script[src], link[href], img[src], object[data], iframe[src], source[src]"))
    report("loads " + (e.src || e.href || e.data));
"##,
        cases = params.join(",")
    );
    let page = iframe_page(
        sb,
        "dmp-explorer.html",
        &sb.join(DMP_PAGE),
        (1280, 900),
        &check,
    );
    // Chromium's log of its network stack: every request that is not a
    // file's load passes through it.
    let net_log = sb.join("dmp-explorer-net-log.json");
    let found = findings(&dom_after_script_with(
        &file_url(&page),
        &[&format!("--log-net-log={}", net_log.display())],
    ));
    assert!(
        !found.iter().any(|l| l.starts_with("error:")),
        "the explorer did not run: {found:?}"
    );
    assert!(found.contains(&"shown true".to_string()), "{found:?}");

    let n = demo.t.len();
    let mut worst = 0.0f64;
    for (i, (goal, tau, start)) in cases.iter().enumerate() {
        let prefix = format!("case {i} ");
        let line = found
            .iter()
            .find_map(|l| l.strip_prefix(&prefix))
            .unwrap_or_else(|| panic!("no result for case {i}"));
        let page: serde_json::Value = serde_json::from_str(line).unwrap();
        let run = dmp
            .with_goal(goal)
            .and_then(|d| d.with_tau(*tau))
            .and_then(|d| d.rollout(start, n))
            .unwrap();
        let column = |v: &serde_json::Value| -> Vec<f64> {
            v.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        assert_eq!(column(&page["t"]), run.t, "case {i}: the time grid");
        for j in 0..2 {
            let q = column(&page["q"][j]);
            assert_eq!(q.len(), n, "case {i}, joint {}", j + 1);
            for (k, (a, b)) in q.iter().zip(&run.q[j]).enumerate() {
                let diff = (a - b).abs();
                worst = worst.max(diff);
                assert!(
                    diff <= EXACT,
                    "case {i} {goal:?} τ = {tau} from {start:?}, joint {}, sample {k}: \
                     the page {a}, the library {b}",
                    j + 1
                );
            }
        }
    }
    let homework = dmp.rollout(&rlbook::dmp::COURSE_START, n).unwrap();
    let default: Vec<f64> = found
        .iter()
        .find_map(|l| l.strip_prefix("default "))
        .map(|l| serde_json::from_str(l).unwrap())
        .expect("a rollout without parameters");
    assert!(
        (default[0] - homework.q[1][n - 1]).abs() <= EXACT,
        "without parameters the page does not roll out the homework's case: {default:?}"
    );
    println!(
        "DMP explorer: {} parameter sets, largest difference from the library {worst:e} rad",
        cases.len()
    );

    let median: f64 = found
        .iter()
        .find_map(|l| l.strip_prefix("redraw "))
        .expect("the redraw was timed")
        .parse()
        .unwrap();
    println!("DMP explorer: median redraw after a slider move {median:.2} ms");
    assert!(median < FRAME_MS, "the redraw takes {median} ms");
    assert!(
        found
            .iter()
            .any(|l| l.starts_with("readout ") && l.contains("final distance")),
        "{found:?}"
    );

    let loads: Vec<&String> = found
        .iter()
        .filter(|l| l.starts_with("resource ") || l.starts_with("loads "))
        .collect();
    assert!(
        loads.iter().any(|l| l.contains("explorer")),
        "the page's script is not among what it loads: {loads:?}"
    );
    for l in &loads {
        assert!(
            l.starts_with("loads file:"),
            "the page asked for more than its own files: {l}"
        );
    }
    assert_eq!(
        page_requests(&net_log),
        Vec::<String>::new(),
        "the page made network requests"
    );
    println!(
        "DMP explorer: no network request ({} elements load files)",
        loads.len()
    );
    let data = sb
        .join("book/build/generated")
        .join(xtask::exhibits::dmp::explorer::FILE);
    let bytes = std::fs::metadata(&data).unwrap().len();
    println!("DMP explorer: {bytes} bytes of data");
    assert!(bytes <= 200_000, "{} is {bytes} bytes", data.display());
}

#[test]
#[ignore = "needs Chromium and poppler-utils (.ci/run installs them)"]
fn the_network_check_sees_a_pages_request() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("network-check");
    std::fs::create_dir_all(&dir).unwrap();
    let page = dir.join("asks.html");
    // Port 9 (discard) on the loopback: refused at once, but asked for.
    std::fs::write(
        &page,
        r#"<!doctype html><html><body><script>fetch("http://127.0.0.1:9/asked").catch(() => {});</script></body></html>"#,
    )
    .unwrap();
    let net_log = dir.join("net-log.json");
    dom_after_script_with(
        &file_url(&page),
        &[&format!("--log-net-log={}", net_log.display())],
    );
    assert_eq!(page_requests(&net_log), ["http://127.0.0.1:9/asked"]);
}

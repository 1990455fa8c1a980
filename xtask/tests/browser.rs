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

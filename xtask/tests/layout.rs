//! The built book laid out by headless Chromium, as a reader on a phone, on
//! a laptop and a printer see it: nothing wider than a 390 px or a 1280 px
//! screen (a wide formula or
//! code block scrolls inside its own box), figure text of at least 9 px,
//! equation numbers clear of their formulas; and, in print at the A4 text
//! width, no display equation, table, figure or listing cut or scrolling.

mod common;

use approx::abs_diff_eq;
use common::browser::{dom_after_script, findings, iframe_page};
use common::{assert_success, report, sandbox};

/// A phone's screen width, CSS px.
const PHONE: u32 = 390;
/// A laptop's window width, CSS px.
const DESKTOP: u32 = 1280;
/// The print column: A4's 210 mm less the stylesheet's two 16 mm margins, in CSS px.
const A4_COLUMN: u32 = ((210.0 - 2.0 * 16.0) * 96.0 / 25.4) as u32;
/// Size of a figure's text in its SVG (`xtask::exhibits::plot::TEXT_PX`), px.
const FIGURE_TEXT_PX: f64 = xtask::exhibits::plot::TEXT_PX;
/// Width of every figure's SVG (`xtask::exhibits::plot::WIDTH`), px.
const SVG_WIDTH: u32 = xtask::exhibits::plot::WIDTH;
/// Smallest figure text a phone may show, px.
const MIN_TEXT_PX: f64 = 9.0;

/// Shared JavaScript: `describe(el)` names an element for a message, and
/// `clipper(el)` is its nearest ancestor that clips or scrolls horizontally.
const HELPERS: &str = r#"
  const frame = doc;
  const describe = (el) => {
    const name = el.tagName.toLowerCase() + (el.id ? '#' + el.id : '') +
      (el.className && typeof el.className === 'string' ? '.' + el.className.split(' ')[0] : '');
    const text = (el.textContent || '').replace(/\s+/g, ' ').trim().slice(0, 60);
    return name + ' "' + text + '"';
  };
  const clips = (el) => win.getComputedStyle(el).overflowX !== 'visible';
  const clipper = (el) => {
    for (let p = el.parentElement; p; p = p.parentElement) if (clips(p)) return p;
    return null;
  };
"#;

/// Loads `page` in an iframe `width` px wide, runs `script` on it and
/// returns what it reported; a script error fails the test.
fn check(page: &std::path::Path, width: u32, script: &str, work: &std::path::Path) -> Vec<String> {
    let name = format!(
        "check-{}-{width}.html",
        page.file_stem().unwrap().to_string_lossy()
    );
    let test_page = iframe_page(work, &name, page, (width, 900), script);
    let found = findings(&dom_after_script(&test_page));
    if let Some(e) = found.iter().find(|l| l.starts_with("error: ")) {
        panic!("the check of {} failed to run: {e}", page.display());
    }
    found
}

#[test]
#[ignore = "needs Chromium (.ci/run installs it)"]
fn pages_fit_a_phone() {
    let sb = sandbox("layout-phone");
    assert_success(&report(&sb, &sb.join("data/spinbotdata.txt")));
    let build = sb.join("book/build");
    let script = |width: u32| {
        format!(
            r#"{HELPERS}
  const width = {width};
  const main = frame.querySelector('main');
  if (frame.documentElement.scrollWidth > width + 1)
    report('the page scrolls sideways: ' + frame.documentElement.scrollWidth + ' px');
  for (const el of main.querySelectorAll('*')) {{
    const r = el.getBoundingClientRect();
    if (r.width === 0 || r.right <= width + 1) continue;
    const c = clipper(el);
    if (c && main.contains(c)) continue;
    report('wider than the screen: ' + describe(el) + ' reaches ' + Math.round(r.right) + ' px');
  }}
  for (const img of main.querySelectorAll('figure img, figure object')) {{
    const shown = img.getBoundingClientRect().width;
    // Hidden stand-ins (the print strip of an animation) are not on screen.
    if (shown === 0) continue;
    const natural = img.naturalWidth || Number(img.getAttribute('width')) || {SVG_WIDTH};
    const px = shown / natural * {FIGURE_TEXT_PX};
    if (!(px >= {MIN_TEXT_PX})) report('figure text of ' + px.toFixed(1) + ' px: ' + (img.getAttribute('src') || img.getAttribute('data')));
  }}
  for (const eq of main.querySelectorAll('span.equation')) {{
    const m = eq.querySelector('math').getBoundingClientRect();
    const n = eq.querySelector('.equation-number').getBoundingClientRect();
    const overlap = n.left < m.right - 1 && n.right > m.left + 1 && n.top < m.bottom - 1 && n.bottom > m.top + 1;
    if (overlap) report('equation number over its formula: ' + describe(eq));
  }}
  const ids = [...main.querySelectorAll('.title-page th, .title-page td')];
  for (const cell of ids) {{
    if (cell.getBoundingClientRect().right > width + 1) report('title page cell off screen: ' + describe(cell));
  }}
  "#
        )
    };
    let mut all = Vec::new();
    let pages = [
        "index.html",
        "model-learning.html",
        "dmp.html",
        "promp.html",
        "model-comparison.html",
        "pendulum.html",
        "demonstrations.html",
        "bench.html",
    ];
    for width in [PHONE, DESKTOP] {
        for page in pages {
            let found = check(&build.join(page), width, &script(width), &sb.join("checks"));
            all.extend(
                found
                    .into_iter()
                    .map(|p| format!("{page} at {width} px: {p}")),
            );
        }
    }
    assert!(all.is_empty(), "{}", all.join("\n"));
}

#[test]
#[ignore = "needs Chromium (.ci/run installs it)"]
fn print_fits_the_a4_column() {
    let sb = sandbox("layout-print");
    assert_success(&report(&sb, &sb.join("data/spinbotdata.txt")));
    // Print media, emulated on screen: the print-only stylesheets and
    // `@media print` rules are applied as screen rules.
    let script = format!(
        r#"{HELPERS}
  for (const link of frame.querySelectorAll('link[media="print"]')) link.media = 'all';
  let css = '';
  for (const sheet of frame.styleSheets) {{
    let rules;
    try {{ rules = sheet.cssRules; }} catch (e) {{ continue; }}
    for (const rule of rules)
      if (rule.media && rule.media.mediaText.includes('print'))
        for (const inner of rule.cssRules) css += inner.cssText + '\n';
  }}
  const style = frame.createElement('style');
  style.textContent = css;
  frame.head.appendChild(style);
  await sleep(300);
  {{
    const main = frame.querySelector('main');
    const right = main.getBoundingClientRect().right + 1;
    const selector = 'math[display="block"], span.equation, table, .table-wrapper, figure, figure img, pre, .answer';
    for (const el of main.querySelectorAll(selector)) {{
      const r = el.getBoundingClientRect();
      if (r.width === 0) continue;
      if (clips(el) && el.scrollWidth > el.clientWidth + 1)
        report('cut or scrolls (' + el.scrollWidth + ' > ' + el.clientWidth + ' px): ' + describe(el));
      else if (r.right > right)
        report('past the column by ' + Math.round(r.right - right) + ' px: ' + describe(el));
    }}
    report('width: ' + main.getBoundingClientRect().width);
  }}
"#
    );
    let mut found = check(
        &sb.join("book/build/print.html"),
        A4_COLUMN,
        &script,
        &sb.join("checks"),
    );
    let width: f64 = found
        .iter()
        .find_map(|l| l.strip_prefix("width: "))
        .and_then(|w| w.parse().ok())
        .unwrap_or(0.0);
    found.retain(|l| !l.starts_with("width: "));
    assert!(
        abs_diff_eq!(width, f64::from(A4_COLUMN), epsilon = 40.0),
        "the print column is {width} px, not about {A4_COLUMN}"
    );
    assert!(
        found.is_empty(),
        "in print at {A4_COLUMN} px:\n{}",
        found.join("\n")
    );
}

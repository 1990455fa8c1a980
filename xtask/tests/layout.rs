//! The built book laid out by headless Chromium, as a reader on a phone and
//! a printer see it: nothing wider than a 390 px screen (a wide formula or
//! code block scrolls inside its own box), figure text of at least 9 px,
//! equation numbers clear of their formulas; and, in print at the A4 text
//! width, no display equation, table, figure or listing cut or scrolling.

mod common;

use common::browser::check_in_frame;
use common::{assert_success, report, sandbox};

/// A phone's screen width, CSS px.
const PHONE: u32 = 390;
/// The print column: A4's 210 mm less the stylesheet's two 16 mm margins, in CSS px.
const A4_COLUMN: u32 = ((210.0 - 2.0 * 16.0) * 96.0 / 25.4) as u32;
/// Size of a figure's text in its SVG (`rlbook::plot::TEXT_PX`), px.
const FIGURE_TEXT_PX: f64 = rlbook::plot::TEXT_PX;
/// Smallest figure text a phone may show, px.
const MIN_TEXT_PX: f64 = 9.0;

/// Shared JavaScript: `describe(el)` names an element for a message, and
/// `clipper(el)` is its nearest ancestor that clips or scrolls horizontally.
const HELPERS: &str = r#"
  const win = frame.defaultView;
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

fn problems(findings: &serde_json::Value, what: &str) -> Vec<String> {
    if let Some(e) = findings.get("error") {
        panic!("the {what} check failed to run: {e}");
    }
    findings["problems"]
        .as_array()
        .unwrap_or_else(|| panic!("no problems list: {findings}"))
        .iter()
        .map(|p| p.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn pages_fit_a_phone() {
    let sb = sandbox("layout-phone");
    assert_success(&report(&sb, &sb.join("data/spinbotdata.txt")));
    let build = sb.join("book/build");
    let script = format!(
        r#"{HELPERS}
  const problems = [];
  const width = {PHONE};
  const main = frame.querySelector('main');
  if (frame.documentElement.scrollWidth > width + 1)
    problems.push('the page scrolls sideways: ' + frame.documentElement.scrollWidth + ' px');
  for (const el of main.querySelectorAll('*')) {{
    const r = el.getBoundingClientRect();
    if (r.width === 0 || r.right <= width + 1) continue;
    const c = clipper(el);
    if (c && main.contains(c)) continue;
    problems.push('wider than the screen: ' + describe(el) + ' reaches ' + Math.round(r.right) + ' px');
  }}
  for (const img of main.querySelectorAll('figure img')) {{
    const px = img.getBoundingClientRect().width / img.naturalWidth * {FIGURE_TEXT_PX};
    if (!(px >= {MIN_TEXT_PX})) problems.push('figure text of ' + px.toFixed(1) + ' px: ' + img.getAttribute('src'));
  }}
  for (const eq of main.querySelectorAll('span.equation')) {{
    const m = eq.querySelector('math').getBoundingClientRect();
    const n = eq.querySelector('.equation-number').getBoundingClientRect();
    const overlap = n.left < m.right - 1 && n.right > m.left + 1 && n.top < m.bottom - 1 && n.bottom > m.top + 1;
    if (overlap) problems.push('equation number over its formula: ' + describe(eq));
  }}
  const ids = [...main.querySelectorAll('.title-page th, .title-page td')];
  for (const cell of ids) {{
    if (cell.getBoundingClientRect().right > width + 1) problems.push('title page cell off screen: ' + describe(cell));
  }}
  done({{problems}});
"#
    );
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
    for page in pages {
        let findings = check_in_frame(&build.join(page), PHONE, &script, &sb.join("checks"));
        all.extend(
            problems(&findings, "phone")
                .into_iter()
                .map(|p| format!("{page}: {p}")),
        );
    }
    assert!(all.is_empty(), "at {PHONE} px:\n{}", all.join("\n"));
}

#[test]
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
  setTimeout(() => {{
    const problems = [];
    const main = frame.querySelector('main');
    const right = main.getBoundingClientRect().right + 1;
    const selector = 'math[display="block"], span.equation, table, .table-wrapper, figure, figure img, pre, .answer';
    for (const el of main.querySelectorAll(selector)) {{
      const r = el.getBoundingClientRect();
      if (r.width === 0) continue;
      if (clips(el) && el.scrollWidth > el.clientWidth + 1)
        problems.push('cut or scrolls (' + el.scrollWidth + ' > ' + el.clientWidth + ' px): ' + describe(el));
      else if (r.right > right)
        problems.push('past the column by ' + Math.round(r.right - right) + ' px: ' + describe(el));
    }}
    done({{problems, width: main.getBoundingClientRect().width}});
  }}, 300);
"#
    );
    let findings = check_in_frame(
        &sb.join("book/build/print.html"),
        A4_COLUMN,
        &script,
        &sb.join("checks"),
    );
    let width = findings["width"].as_f64().unwrap_or(0.0);
    assert!(
        (width - f64::from(A4_COLUMN)).abs() < 40.0,
        "the print column is {width} px, not about {A4_COLUMN}"
    );
    let found = problems(&findings, "print");
    assert!(
        found.is_empty(),
        "in print at {A4_COLUMN} px:\n{}",
        found.join("\n")
    );
}

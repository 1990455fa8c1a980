//! The built book in a real browser (headless Chromium): what a reader does
//! with it works.

mod common;

use common::browser::{dom_after_script, findings, iframe_page};
use common::{assert_success, report, sandbox};

/// The word the search test types, and the section it must find.
const QUERY: &str = "conditioning";
const EXPECTED: &str = "promp.html#q-2-2-i";
const EXPECTED_TITLE: &str = "Conditioning on a via point";

#[test]
fn search_finds_the_promp_conditioning_section() {
    let sb = sandbox("browser-search");
    assert_success(&report(&sb, &sb.join("data/spinbotdata.txt")));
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
        &sb,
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

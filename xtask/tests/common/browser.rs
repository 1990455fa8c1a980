//! Headless Chromium for the browser tests: a test page loads a page of the
//! built book in an iframe, a checking script looks at it and writes what it
//! finds into the test page, and Chromium's `--dump-dom` hands that back.
//!
//! Chromium is found and run as the report's PDFs find and run it
//! ([`xtask::book::chromium`]): the `CHROMIUM` variable, else `chromium`
//! (or another usual name) on the `PATH`; `.ci/run` installs it. Without it
//! the tests fail and say so; they are ignored unless asked for
//! (`--include-ignored`).

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// How long one Chromium run may take before the test fails.
const TIMEOUT: Duration = Duration::from_secs(60);

/// How much virtual time Chromium gives the page's scripts, in milliseconds.
const VIRTUAL_TIME_MS: u32 = 5000;

/// The id of the element the checking script writes its findings into.
const FINDINGS: &str = "findings";

/// The Chromium to run.
fn chromium() -> PathBuf {
    xtask::book::chromium::find()
        .unwrap_or_else(|e| panic!("this browser test needs Chromium: {e:#} (.ci/run installs it)"))
}

/// Opens `page` in headless Chromium, lets its scripts run, and returns the
/// page's DOM as Chromium serializes it.
pub fn dom_after_script(page: &Path) -> String {
    dom_after_script_with(&file_url(page), &[])
}

/// [`dom_after_script`] for a page given by its URL (`http://…`, `file://…`),
/// with extra Chromium switches (`--force-prefers-reduced-motion`).
pub fn dom_after_script_with(url: &str, extra: &[&str]) -> String {
    let mut args = vec!["--dump-dom".to_string()];
    args.push(format!("--virtual-time-budget={VIRTUAL_TIME_MS}"));
    args.extend(extra.iter().map(|s| s.to_string()));
    run(url, &args)
}

/// Prints `page` to `pdf` as Chromium's print does (print stylesheets
/// apply) and returns the PDF's text, read with `pdftotext`.
pub fn printed_text(page: &Path, pdf: &Path) -> String {
    run(
        &file_url(page),
        &[
            "--no-pdf-header-footer".to_string(),
            format!("--virtual-time-budget={VIRTUAL_TIME_MS}"),
            format!("--print-to-pdf={}", pdf.display()),
        ],
    );
    let out = Command::new("pdftotext")
        .arg(pdf)
        .arg("-")
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "this browser test needs pdftotext ({e}); install it \
                 (Debian: `apt-get install poppler-utils`; .ci/run does)"
            )
        });
    assert!(
        out.status.success(),
        "pdftotext failed on {}",
        pdf.display()
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The `file://` URL of an existing file.
pub fn file_url(page: &Path) -> String {
    let page = fs::canonicalize(page)
        .unwrap_or_else(|e| panic!("the page {} is missing: {e}", page.display()));
    format!("file://{}", page.display())
}

/// Runs headless Chromium on `url` with the common switches and `extra`,
/// bounded by [`TIMEOUT`]; returns its standard output.
fn run(url: &str, extra: &[String]) -> String {
    let mut args: Vec<std::ffi::OsString> = vec!["--allow-file-access-from-files".into()];
    args.extend(extra.iter().map(Into::into));
    args.push(url.into());
    let scratch = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let out = xtask::book::chromium::run(&chromium(), &args, scratch, TIMEOUT)
        .unwrap_or_else(|e| panic!("Chromium failed on {url}: {e:#}"));
    String::from_utf8_lossy(&out).into_owned()
}

/// Writes a test page `name` into `dir` that shows `target` (a file of the
/// built book) in an iframe of the given size and, once it has loaded, runs
/// `check`: the body of a JavaScript `async function (win, doc, report)`,
/// where `win` and `doc` are the iframe's window and document and
/// `report(line)` adds a line to the findings. The check may also call
/// `await sleep(ms)` and `await until(() => condition, ms)`. Returns the
/// page's path.
///
/// An exception in `check` is reported as a finding `error: …`.
pub fn iframe_page(
    dir: &Path,
    name: &str,
    target: &Path,
    (width, height): (u32, u32),
    check: &str,
) -> PathBuf {
    let target = fs::canonicalize(target)
        .unwrap_or_else(|e| panic!("the book page {} is missing: {e}", target.display()));
    let html = format!(
        r#"<!doctype html>
<html><head><meta charset="utf-8"><title>browser test</title></head>
<body style="margin:0">
<iframe id="under-test" src="file://{target}" width="{width}" height="{height}" style="border:0"></iframe>
<pre id="{FINDINGS}"></pre>
<script>
const findings = document.getElementById("{FINDINGS}");
const report = line => {{ findings.textContent += line + "\n"; }};
const sleep = ms => new Promise(resolve => setTimeout(resolve, ms));
// Waits until `test()` is true, polling every 50 ms, at most `ms`.
const until = async (test, ms) => {{
  for (let waited = 0; !test(); waited += 50) {{
    if (waited >= ms) throw new Error("timed out waiting for " + test);
    await sleep(50);
  }}
}};
const check = async function (win, doc, report) {{
{check}
}};
document.getElementById("under-test").addEventListener("load", async event => {{
  const frame = event.target;
  try {{
    await check(frame.contentWindow, frame.contentDocument, report);
  }} catch (e) {{
    report("error: " + e);
  }}
  report("done");
}});
</script>
</body></html>
"#,
        target = target.display(),
    );
    fs::create_dir_all(dir).unwrap();
    let path = dir.join(name);
    fs::write(&path, html).unwrap();
    path
}

/// The lines the checking script of an [`iframe_page`] reported, read from
/// the DOM Chromium dumped. Fails when the script never finished.
pub fn findings(dom: &str) -> Vec<String> {
    let open = format!("<pre id=\"{FINDINGS}\">");
    let text = dom
        .split_once(&open)
        .and_then(|(_, rest)| rest.split_once("</pre>"))
        .map(|(text, _)| text)
        .unwrap_or_else(|| panic!("the test page has no findings element:\n{dom}"));
    let lines: Vec<String> = text
        .lines()
        .map(|l| {
            l.replace("&lt;", "<")
                .replace("&gt;", ">")
                .replace("&quot;", "\"")
                .replace("&amp;", "&")
        })
        .collect();
    assert!(
        lines.last().is_some_and(|l| l == "done"),
        "the checking script did not finish (virtual time ran out?); it reported {lines:?}"
    );
    lines[..lines.len() - 1].to_vec()
}

//! Checks in headless Chromium, with no extra crate: a test page loads a
//! book page in an iframe of a given width and runs a checking script,
//! which writes its findings into the DOM as JSON; Chromium's `--dump-dom`
//! hands the DOM back.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The Chromium executable (`CHROMIUM`, else `chromium` on the PATH); a test
/// that needs it fails with the install command when it is missing.
pub fn chromium() -> PathBuf {
    if let Some(path) = std::env::var_os("CHROMIUM") {
        return PathBuf::from(path);
    }
    std::env::var_os("PATH")
        .and_then(|p| {
            std::env::split_paths(&p)
                .map(|d| d.join("chromium"))
                .find(|c| c.is_file())
        })
        .expect("chromium is not on the PATH: `apt-get install chromium` (.ci/run does)")
}

/// Loads `page` into an iframe `width` CSS px wide, runs `script` once it
/// has loaded (`frame` is the iframe's document, `done(findings)` reports),
/// and returns what the script reported.
pub fn check_in_frame(page: &Path, width: u32, script: &str, work: &Path) -> serde_json::Value {
    std::fs::create_dir_all(work).unwrap();
    let url = format!("file://{}", std::path::absolute(page).unwrap().display());
    let test_page = work.join(format!(
        "check-{}-{width}.html",
        page.file_stem().unwrap().to_string_lossy()
    ));
    std::fs::write(
        &test_page,
        format!(
            r#"<!doctype html><html><head><meta charset="utf-8"></head><body style="margin:0">
<iframe id="frame" src="{url}" style="width:{width}px;height:900px;border:0"></iframe>
<pre id="result">pending</pre>
<script>
function done(findings) {{
  document.getElementById('result').textContent = JSON.stringify(findings);
}}
document.getElementById('frame').addEventListener('load', () => {{
  const frame = document.getElementById('frame').contentDocument;
  try {{
{script}
  }} catch (e) {{
    done({{error: String(e)}});
  }}
}});
</script></body></html>"#
        ),
    )
    .unwrap();
    let profile = work.join(format!("profile-{width}"));
    let out = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--allow-file-access-from-files",
            "--virtual-time-budget=5000",
            "--dump-dom",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("file://{}", test_page.display()))
        .output()
        .expect("chromium runs");
    let _ = std::fs::remove_dir_all(&profile);
    let dom = String::from_utf8_lossy(&out.stdout);
    let start = dom
        .find("<pre id=\"result\">")
        .expect("the test page in the DOM")
        + 17;
    let text = &dom[start..start + dom[start..].find("</pre>").unwrap()];
    let json = text
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&amp;", "&");
    serde_json::from_str(&json)
        .unwrap_or_else(|e| panic!("the check of {} reported {json:?}: {e}", page.display()))
}

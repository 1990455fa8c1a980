//! Conditions end to end, in a chapter of a sandbox's book (after mdBook's
//! includes, which shift its lines): `{{#if KEY}} … {{else}} … {{/if}}`
//! keeps the branch its boolean chooses, across blocks and within a line,
//! a sentence written over many lines with `~` (which strips the whitespace
//! beside a directive) reads as one line, and an escaped one is shown as
//! written although mdBook takes the backslash off `\{{#…}}`. A bad
//! condition stops the build naming the chapter's file, line and column as
//! written, after stripped lines too, and leaves the previous book as it
//! was.

mod common;

use common::{assert_success, book_state, report, sandbox, stderr};
use std::fs;
use std::path::Path;

/// The chapter the conditions are added to (it includes files above its end).
const CHAPTER: &str = "book/src/dmp.md";

/// Wording chosen by the shipped data's facts: it is shipped and states its
/// true constants. Values only the branch not taken names do not exist.
const CHOSEN: &str = r"
## Conditions

{{#if spinbot.data_is_shipped}}
Shipped: {{res spinbot.data_file code}}.
{{else}}
Not shipped: {{res spinbot.no_such_value}}.
{{/if}}

- first
{{#if not spinbot.data_is_shipped}}
- hidden {{res spinbot.no_such_value}}
{{/if}}
- last

Inline: the data {{#if spinbot.data_declares_truth}}state{{else}}hide{{/if}} the constants{{#if spinbot.data_is_shipped}}{{#if not spinbot.data_declares_truth}} never{{/if}}{{/if}}.

Written as `\{{#if spinbot.nope}} … \{{/if}}` in a chapter.

Stripped: the data
{{~#if spinbot.data_is_shipped}} are shipped
  {{~#if not spinbot.data_declares_truth}} and hide
  {{~else}} and state
  {{~/if}} the constants
{{~else~}}
  {{res spinbot.no_such_value}}
{{~/if}} (
{{~#if spinbot.data_is_shipped~}}
  {{res spinbot.data_file code}}
{{~/if~}}
).

Kept: `\{{~#if spinbot.nope~}}`, `\{{#if spinbot.nope~}}`.
";

/// A sentence over many lines with `~`, whose last line is [`STRIPPED_LINES`]
/// below the first.
const STRIPPED_BLOCK: &str = "Data
{{~#if spinbot.data_is_shipped~}}
  {{~#if not spinbot.data_declares_truth}} without truth
  {{~else}} with truth
  {{~/if}}
{{~/if}}.
";

/// How many lines [`STRIPPED_BLOCK`] spans below its first.
const STRIPPED_LINES: usize = 5;

/// The chapter as the sandbox has it, with `more` at its end; the line
/// `more` starts on.
fn with_end(sb: &Path, more: &str) -> usize {
    let path = sb.join(CHAPTER);
    let mut text = fs::read_to_string(&path).unwrap();
    if !text.ends_with('\n') {
        text.push('\n');
    }
    let line = text.lines().count() + 1;
    text.push_str(more);
    fs::write(&path, text).unwrap();
    line
}

#[test]
fn conditions_choose_wording_and_bad_ones_name_their_place() {
    let sb = sandbox("conditions");
    let data = sb.join("data/spinbotdata.txt");
    let original = fs::read_to_string(sb.join(CHAPTER)).unwrap();

    with_end(&sb, CHOSEN);
    assert_success(&report(&sb, &data));
    let page = fs::read_to_string(sb.join("book/build/dmp.html")).unwrap();
    let html = page
        .split_once("id=\"conditions\"")
        .map(|(_, added)| added)
        .expect("dmp.html has the added section");
    for shown in [
        "<p>Shipped: <code>",
        "/data/spinbotdata.txt</code>.</p>",
        "<ul>\n<li>first</li>\n<li>last</li>\n</ul>",
        "<p>Inline: the data state the constants.</p>",
        "Written as <code>{{#if spinbot.nope}} … {{/if}}</code> in a chapter.",
        "<p>Stripped: the data are shipped and state the constants (<code>",
        "/data/spinbotdata.txt</code>).</p>",
        "<p>Kept: <code>{{~#if spinbot.nope~}}</code>, <code>{{#if spinbot.nope~}}</code>.</p>",
    ] {
        assert!(html.contains(shown), "dmp.html lacks {shown:?}");
    }
    for hidden in ["Not shipped", "hidden", "hide", "never", "{{else}}"] {
        assert!(!html.contains(hidden), "dmp.html shows {hidden:?}");
    }
    let before = book_state(&sb);

    for (more, at, says) in [
        (
            "A {{#if spinbot.nope}}x{{/if}}\n",
            (0, 3),
            "no value `spinbot.nope`",
        ),
        (
            "{{#if spinbot.data_file}}x{{/if}}\n",
            (0, 1),
            "`spinbot.data_file` is the text \"",
        ),
        ("x\n\n  {{/if}}\n", (2, 3), "`{{/if}}` closes no `{{#if}}`"),
        (
            "{{#if spinbot.data_is_shipped}}\nx\n",
            (0, 1),
            "is not closed by a `{{/if}}`",
        ),
        // A branch not taken is not resolved, but must parse.
        (
            "{{#if not spinbot.data_is_shipped}}\n{{res}}\n{{/if}}\n",
            (1, 1),
            "expected `{{res KEY}}`",
        ),
        // The same placeholder in a removed branch above does not move the
        // place of the one that fails.
        (
            "{{#if not spinbot.data_is_shipped}}\n{{res spinbot.nope}}\n{{/if}}\nThen {{res spinbot.nope}}.\n",
            (3, 6),
            "no value `spinbot.nope`",
        ),
    ]
    .into_iter()
    .map(|(more, at, says)| (more.to_string(), at, says))
    .chain([
        // After and inside a sentence over many stripped lines, the places
        // are those of the chapter as written.
        (
            format!("{STRIPPED_BLOCK}Then {{{{res spinbot.nope}}}}.\n"),
            (STRIPPED_LINES + 1, 6),
            "no value `spinbot.nope`",
        ),
        (
            STRIPPED_BLOCK.replace("not spinbot.data_declares_truth", "spinbot.nope"),
            (2, 3),
            "no value `spinbot.nope`",
        ),
        (
            format!("{STRIPPED_BLOCK}{{{{#if ~spinbot.nope}}}}{{{{/if}}}}\n"),
            (STRIPPED_LINES + 1, 1),
            "only right inside the braces",
        ),
    ]) {
        fs::write(sb.join(CHAPTER), &original).unwrap();
        let first = with_end(&sb, &more);
        let out = report(&sb, &data);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{more:?} built: {err}");
        let place = format!("(dmp.md:{}:{})", first + at.0, at.1);
        assert!(
            err.contains(&place) && err.contains(says),
            "{more:?}: should name {place} and say {says:?}: {err}"
        );
        assert!(before == book_state(&sb), "{more:?}: the book changed");
    }
}

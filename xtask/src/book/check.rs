//! Checks of the built book, run by every `cargo xtask report` before the
//! new build replaces the old one.
//!
//! A page must not show raw TeX or unfilled `{{...}}` directives, every local
//! link and every `#anchor` must resolve, every image, script, stylesheet and
//! font must come from the book itself (it reads offline, nothing is loaded
//! from the network). No script may run that the book did not put there
//! itself: the chapters' content holds none (no `<script>`, `<iframe>`,
//! `<object>` or `<embed>`, no `on…` event attribute, no `javascript:` URL),
//! and the scripts around it are mdBook's own, recognized by their file
//! names; the one `<object>` allowed is the book's own embedding of an
//! animated figure from `generated/`. Every formula must be well-formed
//! MathML (scripts, fractions and roots with the right number of children),
//! and the prose must not write mathematics as plain text with underscores
//! (`q_tau`). Every homework question opens with its answer box, and every
//! table has a numbered caption.

use anyhow::{Context, Result};
use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// One problem found in the built book.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// The page or file, relative to the build directory.
    pub file: String,
    pub message: String,
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.file, self.message)
    }
}

fn read(path: &Path) -> Result<String> {
    fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))
}

/// Every file below `dir`, relative paths, sorted.
fn files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let listing = || format!("listing {}", d.display());
        for entry in fs::read_dir(&d).with_context(listing)? {
            let path = entry.with_context(listing)?.path();
            if path.is_dir() {
                stack.push(path);
            } else {
                out.push(path.strip_prefix(dir).expect("below dir").to_path_buf());
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Removes everything from each `open` to the next `close`, both included.
fn without_between(html: &str, open: &str, close: &str) -> String {
    let mut out = String::with_capacity(html.len());
    let mut rest = html;
    while let Some(start) = rest.find(open) {
        out.push_str(&rest[..start]);
        match rest[start..].find(close) {
            Some(end) => rest = &rest[start + end + close.len()..],
            None => return out,
        }
    }
    out.push_str(rest);
    out
}

/// Values of `attr="..."` in the HTML, with the tag each stands in.
fn attributes<'a>(html: &'a str, attr: &str) -> Vec<(&'a str, &'a str)> {
    let needle = format!(" {attr}=\"");
    let mut found = Vec::new();
    let mut from = 0;
    while let Some(i) = html[from..].find(&needle).map(|i| i + from) {
        let start = i + needle.len();
        let Some(len) = html[start..].find('"') else {
            break;
        };
        let tag_start = html[..i].rfind('<').unwrap_or(0);
        let tag = html[tag_start + 1..i]
            .split_whitespace()
            .next()
            .unwrap_or("");
        found.push((tag, &html[start..start + len]));
        from = start + len;
    }
    found
}

/// mdBook's own scripts, by file name without the content hash mdBook adds
/// (`book-609e4cb8.js`): the only scripts a page may load.
const MDBOOK_SCRIPTS: [&str; 7] = [
    "book",
    "clipboard",
    "highlight",
    "toc",
    "elasticlunr",
    "mark",
    "searcher",
];

/// Whether `src` is one of [`MDBOOK_SCRIPTS`] at the book's root, as mdBook
/// writes it: `NAME.js`, `NAME.min.js`, or either with `-HASH` before `.js`.
fn is_mdbook_script(src: &str) -> bool {
    let name = src.trim_start_matches("./");
    let Some(stem) = name.strip_suffix(".js") else {
        return false;
    };
    let stem = stem.strip_suffix(".min").unwrap_or(stem);
    let base = match stem.rsplit_once('-') {
        Some((base, hash)) if !hash.is_empty() && hash.chars().all(|c| c.is_ascii_hexdigit()) => {
            base
        }
        _ => stem,
    };
    let base = base.strip_suffix(".min").unwrap_or(base);
    !name.contains('/') && MDBOOK_SCRIPTS.contains(&base)
}

/// The tags of `html` (`<name attr=…>`, closing tags and comments excluded),
/// each as its lower-cased name and its text between `<` and `>`.
fn tags(html: &str) -> Vec<(String, &str)> {
    let mut found = Vec::new();
    let mut rest = html;
    while let Some(start) = rest.find('<') {
        let after = &rest[start + 1..];
        let Some(end) = after.find('>') else { break };
        let inner = &after[..end];
        if inner.starts_with(|c: char| c.is_ascii_alphabetic()) {
            let name = inner
                .split(|c: char| c.is_whitespace() || c == '/')
                .next()
                .unwrap_or("")
                .to_ascii_lowercase();
            found.push((name, inner));
        }
        rest = &after[end..];
    }
    found
}

/// Problems with scripts on one page (see the module docs).
fn script_problems(html: &str) -> Vec<String> {
    let mut problems = Vec::new();
    let (before, main, after) = match (html.find("<main>"), html.find("</main>")) {
        (Some(a), Some(b)) if a < b => (&html[..a], &html[a..b], &html[b..]),
        _ => (html, "", ""),
    };
    for (name, inner) in tags(main) {
        let own_animation = name == "object"
            && inner.contains(&format!(" data=\"{}/", crate::book::preprocess::GENERATED))
            && inner.contains(" type=\"image/svg+xml\"");
        if matches!(name.as_str(), "script" | "iframe" | "object" | "embed") && !own_animation {
            problems.push(format!(
                "the content holds a <{name}> the book did not put there"
            ));
        }
        let lower = inner.to_ascii_lowercase();
        let attrs = lower.split_whitespace().skip(1);
        for attr in attrs {
            let key = attr.split('=').next().unwrap_or("");
            if key.starts_with("on") && key.len() > 2 {
                problems.push(format!("<{name}> has the event handler `{key}`"));
            }
            if attr.contains("javascript:") {
                problems.push(format!("<{name}> has a `javascript:` URL"));
            }
        }
    }
    for (_, src) in attributes(before, "src")
        .into_iter()
        .chain(attributes(after, "src"))
        .filter(|(tag, _)| *tag == "script")
    {
        if !is_mdbook_script(src) {
            problems.push(format!(
                "<script> loads `{src}`, which is not one of mdBook's scripts"
            ));
        }
    }
    problems
}

fn is_external(url: &str) -> bool {
    url.starts_with("http:") || url.starts_with("https:") || url.starts_with("//")
}

/// Checks the book built in `build`; an empty list means all is well.
pub fn book(build: &Path) -> Result<Vec<Problem>> {
    let all = files(build)?;
    let existing: BTreeSet<String> = all
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let mut pages = BTreeMap::new();
    for p in all
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "html"))
    {
        pages.insert(p.to_string_lossy().into_owned(), read(&build.join(p))?);
    }
    let ids = |html: &str| -> BTreeSet<String> {
        attributes(html, "id")
            .into_iter()
            .map(|(_, v)| v.to_string())
            .collect()
    };
    let page_ids: BTreeMap<&str, BTreeSet<String>> = pages
        .iter()
        .map(|(name, html)| (name.as_str(), ids(html)))
        .collect();

    let order: Vec<(&String, &String)> = pages.iter().collect();
    let found = crate::parallel::map(
        &order,
        |(_, html)| html.len(),
        |(name, html)| (*name, page_problems(name, html, &existing, &page_ids)),
    );
    let mut problems: Vec<Problem> = found
        .into_iter()
        .flat_map(|(name, messages)| {
            messages.into_iter().map(|message| Problem {
                file: name.clone(),
                message,
            })
        })
        .collect();
    let mut problem = |file: &str, message: String| {
        problems.push(Problem {
            file: file.to_string(),
            message,
        })
    };
    for css in existing.iter().filter(|f| f.ends_with(".css")) {
        let text = read(&build.join(css))?;
        // `@namespace` names a namespace; it loads nothing.
        let text: String = text
            .lines()
            .filter(|l| !l.trim_start().starts_with("@namespace"))
            .collect::<Vec<_>>()
            .join("\n");
        let dir = Path::new(css).parent().unwrap_or(Path::new(""));
        for piece in text.split("url(").skip(1) {
            let url = piece
                .split(')')
                .next()
                .unwrap_or("")
                .trim_matches(|c| c == '\'' || c == '"');
            if is_external(url) {
                problem(
                    css,
                    format!("stylesheet loads `{url}` from outside the book"),
                );
            } else if !url.starts_with("data:") && !url.starts_with('#') {
                let target = normalize(&dir.join(url.split(['?', '#']).next().unwrap_or("")));
                if !existing.contains(&target) {
                    problem(css, format!("stylesheet refers to missing `{url}`"));
                }
            }
        }
    }
    Ok(problems)
}

/// Problems of one page `name` of the book (see the module docs); `existing`
/// holds every file of the build and `page_ids` every page's ids.
fn page_problems(
    name: &str,
    html: &str,
    existing: &BTreeSet<String>,
    page_ids: &BTreeMap<&str, BTreeSet<String>>,
) -> Vec<String> {
    let mut problems = Vec::new();
    let mut problem = |message: String| problems.push(message);
    if name == "toc.html" || name == "404.html" {
        return problems;
    }
    let body = html.split_once("<main>").map_or(html, |(_, b)| b);
    let page_tokens = tokens(body);
    // Outside text (a name, a path) may hold `$`, `{{` or `_` as written.
    let verbatim = format!("<span class=\"{}\">", crate::book::escape::VERBATIM_CLASS);
    let prose = prose_text(&tokens(&without_between(body, &verbatim, "</span>")));
    for marker in ["{{", "}}", "$$", "\\frac", "\\begin", "\\mathbf", "\\alpha"] {
        if prose.contains(marker) {
            problem(format!("raw `{marker}` left in the page"));
        }
    }
    for bad in ["<merror", "&amp;nbsp;"] {
        if body.contains(bad) {
            problem(format!("a formula did not render (`{bad}`)"));
        }
    }
    for p in script_problems(html) {
        problem(p);
    }
    if text_inside(&page_tokens, "math").contains('\\') {
        problem("a formula shows a raw `\\` command".into());
    }
    if prose.matches('$').count() > 0 {
        problem("a `$` is left in the prose (unrendered TeX?)".into());
    }
    for message in mathml_problems(&page_tokens) {
        problem(message);
    }
    for snippet in pseudo_math(&prose) {
        problem(format!(
            "pseudo-math `{snippet}` in the prose: write it as $…$ TeX"
        ));
    }
    for message in answer_boxes(body) {
        problem(message);
    }
    for message in uncaptioned_tables(body) {
        problem(message);
    }
    let dir = Path::new(name).parent().unwrap_or(Path::new(""));
    for attr in ["src", "href", "data"] {
        for (tag, url) in attributes(html, attr) {
            if is_external(url) {
                if tag != "a" {
                    problem(format!("<{tag}> loads `{url}` from outside the book"));
                }
                continue;
            }
            if url.starts_with("mailto:") || url.starts_with("data:") {
                continue;
            }
            let (path, anchor) = url.split_once('#').unwrap_or((url, ""));
            let path = path.split('?').next().unwrap_or("");
            let target = if path.is_empty() {
                name.to_string()
            } else {
                normalize(&dir.join(path))
            };
            if !path.is_empty() && !existing.contains(&target) {
                problem(format!("<{tag}> refers to missing `{url}`"));
                continue;
            }
            if !anchor.is_empty()
                && let Some(ids) = page_ids.get(target.as_str())
                && !ids.contains(anchor)
            {
                problem(format!("link `{url}`: no anchor `#{anchor}`"));
            }
        }
    }
    problems
}

/// Most words an answer box may hold: the result, the number and the
/// verdict in one to three sentences (formulas count as one word each).
pub const ANSWER_WORDS: usize = 90;

/// The words of an HTML fragment's text: tags removed, each `<math>` one word.
fn words(html: &str) -> usize {
    let mut text = String::with_capacity(html.len());
    let mut rest = html;
    while let Some(start) = rest.find("<math") {
        text.push_str(&rest[..start]);
        text.push_str(" formula ");
        rest = rest[start..]
            .find("</math>")
            .map_or("", |end| &rest[start + end + "</math>".len()..]);
    }
    text.push_str(rest);
    let mut plain = String::with_capacity(text.len());
    let mut in_tag = false;
    for c in text.chars() {
        match c {
            '<' => in_tag = true,
            '>' => {
                in_tag = false;
                plain.push(' ');
            }
            c if !in_tag => plain.push(c),
            _ => {}
        }
    }
    plain
        .split_whitespace()
        .filter(|w| w.chars().any(char::is_alphanumeric))
        .count()
}

/// Every homework question (a heading with an id `q-…`) must open with its
/// answer box (`<div class="answer">`) of at most [`ANSWER_WORDS`] words.
fn answer_boxes(body: &str) -> Vec<String> {
    let mut problems = Vec::new();
    for (at, _) in body.match_indices(" id=\"q-") {
        let Some(tag_start) = body[..at].rfind('<') else {
            continue;
        };
        if !body[tag_start..].starts_with("<h") {
            continue;
        }
        let id_start = at + " id=\"".len();
        let id = &body[id_start..id_start + body[id_start..].find('"').unwrap_or(0)];
        let after_heading = body[at..]
            .find("</h")
            .and_then(|i| body[at + i..].find('>').map(|j| at + i + j + 1))
            .unwrap_or(body.len());
        let next = body[after_heading..].trim_start();
        if !next.starts_with("<div class=\"answer\">") {
            problems.push(format!("question `{id}` does not open with its answer box"));
            continue;
        }
        let end = next.find("</div>").unwrap_or(next.len());
        let n = words(&next[..end]);
        if n > ANSWER_WORDS {
            problems.push(format!(
                "the answer box of `{id}` has {n} words, more than {ANSWER_WORDS}"
            ));
        }
    }
    problems
}

/// Every table but the title page's form carries a numbered caption
/// (`{{table ID caption}}`, rendered as `<div class="table-caption">` right
/// before it).
fn uncaptioned_tables(body: &str) -> Vec<String> {
    let mut problems = Vec::new();
    let mut previous_table = 0;
    for (at, _) in body.match_indices("<table") {
        let before = &body[previous_table..at];
        previous_table = at;
        let captioned = before.contains("class=\"table-caption\"");
        let title_page = before
            .rfind("class=\"title-page\"")
            .is_some_and(|open| !before[open..].contains("</div>"));
        if !captioned && !title_page {
            let row = &body[at..];
            let first_cell = row
                .find("<th>")
                .or_else(|| row.find("<th "))
                .and_then(|i| row[i..].find('>').map(|j| i + j + 1))
                .map_or("", |start| {
                    &row[start..start + row[start..].find('<').unwrap_or(0)]
                });
            problems.push(format!(
                "a table (first header `{}`) has no caption: put `{{{{table ID caption}}}}` before it",
                first_cell.trim()
            ));
        }
    }
    problems
}

/// One piece of an HTML text: a start tag, an end tag or the text between.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Token<'a> {
    /// `<name ...>`, or `<name .../>` when `empty`.
    Start {
        name: &'a str,
        empty: bool,
    },
    /// `</name>`
    End(&'a str),
    Text(&'a str),
}

/// Splits HTML into tags and text. Comments, doctypes and processing
/// instructions are skipped; a `>` inside a quoted attribute value does not
/// end its tag.
fn tokens(html: &str) -> Vec<Token<'_>> {
    // Every delimiter is ASCII, so byte positions are character boundaries.
    let bytes = html.as_bytes();
    let find = |from: usize, byte: u8| bytes[from..].iter().position(|&b| b == byte);
    let mut out = Vec::new();
    let mut pos = 0;
    while pos < bytes.len() {
        let Some(open) = find(pos, b'<').map(|i| pos + i) else {
            out.push(Token::Text(&html[pos..]));
            break;
        };
        if open > pos {
            out.push(Token::Text(&html[pos..open]));
        }
        if bytes[open..].starts_with(b"<!--") {
            pos = html[open + 4..]
                .find("-->")
                .map_or(bytes.len(), |end| open + 4 + end + 3);
            continue;
        }
        let mut quote = None;
        let end = bytes[open + 1..].iter().position(|&b| {
            match (quote, b) {
                (None, b'"' | b'\'') => quote = Some(b),
                (Some(q), b) if b == q => quote = None,
                (None, b'>') => return true,
                _ => {}
            }
            false
        });
        let Some(end) = end.map(|i| open + 1 + i) else {
            // An unterminated `<` is text.
            out.push(Token::Text(&html[open..]));
            break;
        };
        let inner = &html[open + 1..end];
        pos = end + 1;
        if let Some(name) = inner.strip_prefix('/') {
            out.push(Token::End(name.trim()));
        } else if !inner.starts_with(['!', '?']) {
            let name = inner
                .split(|c: char| c.is_whitespace() || c == '/')
                .next()
                .unwrap_or("");
            out.push(Token::Start {
                name,
                empty: inner.ends_with('/'),
            });
        }
    }
    out
}

/// How many children a MathML element must have, where that is fixed.
fn mathml_arity(name: &str) -> Option<usize> {
    match name {
        "msub" | "msup" | "munder" | "mover" | "mfrac" | "mroot" => Some(2),
        "msubsup" | "munderover" => Some(3),
        _ => None,
    }
}

/// MathML elements that hold text; all others hold only elements.
fn is_mathml_token(name: &str) -> bool {
    matches!(
        name,
        "mi" | "mn" | "mo" | "mtext" | "ms" | "annotation" | "annotation-xml"
    )
}

/// Problems of the `<math>` elements in `html`: elements with the wrong
/// number of children, text outside token elements, tags that do not nest.
fn mathml_problems(tokens: &[Token]) -> Vec<String> {
    /// An open element and the children it has so far.
    struct Open<'a> {
        name: &'a str,
        children: usize,
    }
    let mut problems = Vec::new();
    // The open elements of the current formula; empty outside `<math>`.
    let mut stack: Vec<Open> = Vec::new();
    // Where the current formula starts, to quote it in a message.
    let mut formula: Vec<Token> = Vec::new();
    let mut bad: Vec<String> = Vec::new();
    for &token in tokens {
        if stack.is_empty() && !matches!(token, Token::Start { name: "math", .. }) {
            continue;
        }
        formula.push(token);
        match token {
            Token::Start { name, empty } => {
                if let Some(parent) = stack.last_mut() {
                    parent.children += 1;
                }
                if !empty {
                    stack.push(Open { name, children: 0 });
                } else if let Some(n) = mathml_arity(name) {
                    bad.push(format!("<{name}/> has no children, not {n}"));
                }
            }
            Token::End(name) => {
                if !stack.iter().any(|open| open.name == name) {
                    bad.push(format!("</{name}> closes nothing"));
                    continue;
                }
                // Elements left open are closed with the one that ends here.
                let mut open = stack.pop().expect("an open element");
                while open.name != name {
                    bad.push(format!("<{}> is closed by </{name}>", open.name));
                    open = stack.pop().expect("`name` is open");
                }
                if let Some(n) = mathml_arity(name)
                    && open.children != n
                {
                    bad.push(format!("<{name}> has {} children, not {n}", open.children));
                }
            }
            Token::Text(text) => {
                if let Some(open) = stack.last()
                    && !is_mathml_token(open.name)
                    && !text.trim().is_empty()
                {
                    bad.push(format!(
                        "text `{}` directly in <{}>",
                        text.trim(),
                        open.name
                    ));
                }
            }
        }
        if stack.is_empty() {
            if !bad.is_empty() {
                problems.push(format!(
                    "invalid MathML in the formula `{}`: {}",
                    formula_text(&formula),
                    bad.join("; ")
                ));
            }
            formula.clear();
            bad.clear();
        }
    }
    if !stack.is_empty() {
        problems.push(format!(
            "the formula `{}` is never closed",
            formula_text(&formula)
        ));
    }
    problems
}

/// The text of a formula's tokens, space-separated, for messages.
fn formula_text(tokens: &[Token]) -> String {
    let words: Vec<&str> = tokens
        .iter()
        .filter_map(|t| match t {
            Token::Text(text) if !text.trim().is_empty() => Some(text.trim()),
            _ => None,
        })
        .collect();
    words.join(" ")
}

/// The visible prose of a page (given as its tokens): its text outside code,
/// preformatted text, formulas, scripts and styles, with the entities of `_`
/// decoded.
fn prose_text(tokens: &[Token]) -> String {
    text_outside(tokens, &["pre", "code", "math", "script", "style"])
        .replace("&#95;", "_")
        .replace("&lowbar;", "_")
}

/// The text of `html` outside the elements named in `skipped`; each tag
/// becomes a space.
fn text_outside(tokens: &[Token], skipped: &[&str]) -> String {
    let mut text = String::new();
    let mut skipping: Vec<&str> = Vec::new();
    for &token in tokens {
        match token {
            Token::Start { name, empty: false } if skipped.contains(&name) => skipping.push(name),
            Token::End(name) if skipping.last() == Some(&name) => {
                skipping.pop();
            }
            Token::Start { .. } | Token::End(_) => text.push(' '),
            Token::Text(t) if skipping.is_empty() => text.push_str(t),
            Token::Text(_) => {}
        }
    }
    text
}

/// The text inside the elements `tag` (tags removed).
fn text_inside(tokens: &[Token], tag: &str) -> String {
    let mut text = String::new();
    let mut depth = 0usize;
    for &token in tokens {
        match token {
            Token::Start { name, empty: false } if name == tag => depth += 1,
            Token::End(name) if name == tag => depth = depth.saturating_sub(1),
            Token::Text(t) if depth > 0 => text.push_str(t),
            _ => {}
        }
    }
    text
}

/// Words of a page's prose text (see [`prose_text`]) that write mathematics
/// with an underscore between a letter and a letter or digit (`q_tau`,
/// `u_1`), as the page shows them.
fn pseudo_math(text: &str) -> Vec<String> {
    let mut found: Vec<String> = Vec::new();
    let chars: Vec<char> = text.chars().collect();
    for (i, pair) in chars.windows(3).enumerate() {
        if pair[1] == '_' && pair[0].is_alphabetic() && pair[2].is_alphanumeric() {
            let is_word = |c: &char| !c.is_whitespace();
            let start = chars[..=i]
                .iter()
                .rposition(|c| !is_word(c))
                .map_or(0, |p| p + 1);
            let end = chars[i..]
                .iter()
                .position(|c| !is_word(c))
                .map_or(chars.len(), |p| p + i);
            let word: String = chars[start..end].iter().collect();
            if !is_identifier(&word) && !found.contains(&word) {
                found.push(word);
            }
        }
    }
    found
}

/// A URL or a DOI (`10.1162/NECO_a_00393`), whose underscores are its own.
fn is_identifier(word: &str) -> bool {
    let word = word.trim_start_matches(|c: char| !c.is_alphanumeric());
    let doi = word.strip_prefix("10.").is_some_and(|rest| {
        rest.split_once('/').is_some_and(|(registrant, _)| {
            !registrant.is_empty() && registrant.bytes().all(|b| b.is_ascii_digit())
        })
    });
    doi || word.contains("://")
}

/// `a/b/../c` → `a/c`, as a forward-slash string.
fn normalize(path: &Path) -> String {
    let mut parts: Vec<String> = Vec::new();
    for c in path.components() {
        match c {
            std::path::Component::ParentDir => {
                parts.pop();
            }
            std::path::Component::Normal(p) => parts.push(p.to_string_lossy().into_owned()),
            _ => {}
        }
    }
    parts.join("/")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_need_captions_except_the_title_form() {
        let captioned = r#"<div class="table-caption" id="tab-a"><p>Table 1.</p></div>
<div class="table-wrapper"><table><thead><tr><th>x</th></tr></thead></table></div>"#;
        assert!(uncaptioned_tables(captioned).is_empty());
        let form = r#"<div class="title-page"><p>Hi</p><div class="table-wrapper"><table><tr><th>Name</th></tr></table></div></div>"#;
        assert!(uncaptioned_tables(form).is_empty());
        let two = format!(
            "{captioned}<p>text</p><div class=\"table-wrapper\"><table><thead><tr><th>joint</th></tr></thead></table></div>"
        );
        let found = uncaptioned_tables(&two);
        assert_eq!(found.len(), 1);
        assert!(found[0].contains("`joint`"), "{found:?}");
    }

    #[test]
    fn questions_open_with_a_short_answer() {
        let good = r##"<h2 id="q-2-1-a"><a href="#q-2-1-a">a) Q</a></h2>
<div class="answer"><p>Yes: <math><mi>x</mi><mo>=</mo><mn>1</mn></math>, it is.</p></div>"##;
        assert_eq!(answer_boxes(good), Vec::<String>::new());
        assert_eq!(words("<p>Yes: <math><mi>x</mi></math>, it is.</p>"), 4);
        let missing = r#"<h2 id="q-2-1-b">b) Q</h2><p>Text first.</p>"#;
        assert_eq!(
            answer_boxes(missing),
            vec!["question `q-2-1-b` does not open with its answer box".to_string()]
        );
        let long = format!(
            r#"<h2 id="q-2-2-c">c)</h2><div class="answer"><p>{}</p></div>"#,
            "word ".repeat(ANSWER_WORDS + 1)
        );
        assert!(
            answer_boxes(&long)[0].contains("91 words"),
            "{:?}",
            answer_boxes(&long)
        );
        // Other ids are not questions.
        assert!(answer_boxes(r#"<h2 id="results">R</h2><p>x</p>"#).is_empty());
    }

    #[test]
    fn finds_raw_tex_missing_files_and_outside_resources() {
        let dir = std::env::temp_dir().join(format!("xtask-check-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(dir.join("generated")).unwrap();
        fs::write(dir.join("generated/a.svg"), "<svg/>").unwrap();
        fs::write(
            dir.join("good.html"),
            r##"<main><p id="x">fine <code>$x$</code> <math><mi>x</mi></math></p>
            <img src="generated/a.svg"><a href="#x">here</a><a href="https://example.org">ok</a></main>"##,
        )
        .unwrap();
        fs::write(
            dir.join("bad.html"),
            r##"<main><p>$x$ {{res a}} <math><mi>arg\,min</mi></math></p><img src="generated/b.svg">
            <script src="https://cdn.example/x.js"></script><a href="good.html#nope">x</a></main>"##,
        )
        .unwrap();
        let problems = book(&dir).unwrap();
        let text: Vec<String> = problems.iter().map(|p| p.to_string()).collect();
        assert!(text.iter().all(|p| p.starts_with("bad.html")), "{text:?}");
        for expected in [
            "raw `{{`",
            "`$`",
            "missing `generated/b.svg`",
            "outside the book",
            "no anchor `#nope`",
        ] {
            assert!(
                text.iter().any(|p| p.contains(expected)),
                "{expected}: {text:?}"
            );
        }
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn only_mdbooks_own_scripts_may_run() {
        let page = |head: &str, main: &str| {
            format!("<html><head>{head}</head><body><main>{main}</main></body></html>")
        };
        let mdbook = r#"<script src="book-609e4cb8.js"></script><script src="clipboard-1626706a.min.js"></script><script>const path_to_root = "";</script>"#;
        assert_eq!(
            script_problems(&page(mdbook, "<p>fine &lt;script&gt;</p>")),
            Vec::<String>::new()
        );
        for (main, says) in [
            ("<p><script>alert(1)</script></p>", "<script>"),
            ("<p><SCRIPT SRC=x.js></SCRIPT></p>", "<script>"),
            (r#"<img src="a.svg" onerror="alert(1)">"#, "`onerror`"),
            (r#"<a href="javascript:alert(1)">x</a>"#, "`javascript:`"),
            ("<iframe src=x></iframe>", "<iframe>"),
        ] {
            let problems = script_problems(&page(mdbook, main));
            assert!(
                problems.iter().any(|p| p.contains(says)),
                "{main}: {problems:?}"
            );
        }
        let foreign = script_problems(&page(r#"<script src="generated/evil.js"></script>"#, ""));
        assert!(foreign[0].contains("generated/evil.js"), "{foreign:?}");
        assert!(is_mdbook_script("toc-446ff925.js") && is_mdbook_script("highlight.js"));
        assert!(!is_mdbook_script("tocx-446ff925.js") && !is_mdbook_script("a/book.js"));
    }

    #[test]
    fn tokens_split_tags_and_text() {
        let t = tokens(r#"<p class="a>b">x<!-- <i> --><br/>y</p>"#);
        assert_eq!(
            t,
            vec![
                Token::Start {
                    name: "p",
                    empty: false
                },
                Token::Text("x"),
                Token::Start {
                    name: "br",
                    empty: true
                },
                Token::Text("y"),
                Token::End("p"),
            ]
        );
    }

    #[test]
    fn mathml_with_wrong_children_is_rejected() {
        let good = "<p><math><msub><mi>x</mi><mi>i</mi></msub><mfrac><mn>1</mn><mrow><mi>a</mi><mi>b</mi></mrow></mfrac>\
                    <msubsup><mi>x</mi><mi>i</mi><mn>2</mn></msubsup><mspace width=\"1em\" /></math></p>";
        assert_eq!(mathml_problems(&tokens(good)), Vec::<String>::new());

        // `z\max_i |w_i|` as pulldown-latex 0.8 wrote it.
        let maxi = "<math><mi>z</mi><msub><mspace width=\"0.1667em\" /><mi>max</mi><mi>i</mi></msub></math>";
        let problems = mathml_problems(&tokens(maxi));
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert!(
            problems[0].contains("`z max i`")
                && problems[0].contains("<msub> has 3 children, not 2"),
            "{problems:?}"
        );
        for (bad, expected) in [
            (
                "<math><mfrac><mn>1</mn></mfrac></math>",
                "<mfrac> has 1 children, not 2",
            ),
            (
                "<math><munderover><mo>∑</mo><mi>i</mi></munderover></math>",
                "<munderover> has 2 children, not 3",
            ),
            ("<math><mroot/></math>", "<mroot/> has no children"),
            (
                "<math><mrow>x<mi>y</mi></mrow></math>",
                "text `x` directly in <mrow>",
            ),
            (
                "<math><mrow><mi>y</mi></math>",
                "<mrow> is closed by </math>",
            ),
            ("<math><mi>y</mi></mo></math>", "</mo> closes nothing"),
            ("<math><mi>y</mi>", "never closed"),
        ] {
            let problems = mathml_problems(&tokens(bad));
            assert!(
                problems.iter().any(|p| p.contains(expected)),
                "{bad}: {problems:?}"
            );
        }
    }

    #[test]
    fn pseudo_math_in_prose_is_found_but_not_in_code_math_or_attributes() {
        let html = r#"<p>where q_tau(t) and f_1 = 2 hold, <code>q_rep</code>
            <math><msub><mi>q</mi><mi>τ</mi></msub><mi>a_b</mi></math>
            <a href="model_learning.html" id="x_y">link</a>, snake_case&#95;x, f_w/(αβ).</p>
            <pre>u_j</pre> 1_000 and _emphasis_ stay, doi: 10.1162/NECO_a_00393,
            (https://example.org/a_b)."#;
        assert_eq!(
            pseudo_math(&prose_text(&tokens(html))),
            vec!["q_tau(t)", "f_1", "snake_case_x,", "f_w/(αβ)."]
        );
    }

    #[test]
    fn the_book_check_names_page_and_text() {
        let dir = std::env::temp_dir().join(format!("xtask-check-math-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        fs::write(
            dir.join("dmp.html"),
            "<main><p>Here f_w = ψᵀw, <math><msub><mi>a</mi></msub></math>.</p></main>",
        )
        .unwrap();
        let text: Vec<String> = book(&dir).unwrap().iter().map(|p| p.to_string()).collect();
        assert_eq!(
            text,
            vec![
                "dmp.html: invalid MathML in the formula `a`: <msub> has 1 children, not 2",
                "dmp.html: pseudo-math `f_w` in the prose: write it as $…$ TeX",
            ]
        );
        fs::remove_dir_all(&dir).unwrap();
    }
}

//! Checks of the built book, run by every `cargo xtask report` before the
//! new build replaces the old one.
//!
//! A page must not show raw TeX or unfilled `{{...}}` directives, every local
//! link and every `#anchor` must resolve, every image, script, stylesheet and
//! font must come from the book itself (it reads offline, nothing is loaded
//! from the network). No script may run that the book did not put there
//! itself: the chapters' content holds none (no `<script>`, `<iframe>`,
//! `<object>` or `<embed>`, no `on…` event attribute, no `javascript:` URL),
//! and the scripts around it are mdBook's own and the book's theme script
//! (the explorers), recognized by their file names; the one `<object>`
//! allowed is the book's own embedding of an animated figure from
//! `generated/`, and the one `<script>` an explorer's data (JSON, which a
//! browser does not run). Every formula must be well-formed
//! MathML (scripts, fractions and roots with the right number of children),
//! and the prose must not write mathematics as plain text with underscores
//! (`q_tau`). Every homework question opens with its answer box, and every
//! table has a numbered caption, and every figure's image an alt text with
//! numbers that is not its caption. No sentence of the prose is said twice on a
//! page, and no reference stands outside a sentence (`prose`).
//!
//! Pages are read with html5ever's tokenizer (the HTML parser mdBook
//! builds): tags with their attributes, and text with its character
//! references decoded. Scripts, styles and titles are raw text, as a
//! browser reads them; the checks walk that token stream.

use anyhow::{Context, Result};
use html5ever::tendril::StrTendril;
use html5ever::tokenizer::states::RawKind;
use html5ever::tokenizer::{
    BufferQueue, Tag, TagKind, Token as HtmlToken, TokenSink, TokenSinkResult, Tokenizer,
    TokenizerOpts,
};
use html5ever::{LocalName, local_name};
use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

mod prose;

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
pub(crate) fn files(dir: &Path) -> Result<Vec<PathBuf>> {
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

/// One piece of an HTML page: a start tag with its attributes, an end tag,
/// or the text between tags (a run of it, character references decoded).
/// Comments and doctypes are left out.
#[derive(Debug, Clone, PartialEq)]
enum Token {
    Start(Tag),
    End(LocalName),
    Text(StrTendril),
}

/// Collects the tokenizer's tokens, and switches it to raw text after the
/// start tags whose content is not HTML, as a browser's tree builder does.
#[derive(Default)]
struct Collect {
    tokens: RefCell<Vec<Token>>,
}

impl Collect {
    /// Adds `text` to the run of text the tokens end with, or starts one.
    fn text(&self, text: StrTendril) {
        let mut tokens = self.tokens.borrow_mut();
        match tokens.last_mut() {
            Some(Token::Text(run)) => run.push_tendril(&text),
            _ => tokens.push(Token::Text(text)),
        }
    }
}

impl TokenSink for Collect {
    type Handle = ();

    fn process_token(&self, token: HtmlToken, _line: u64) -> TokenSinkResult<()> {
        match token {
            HtmlToken::TagToken(tag) if tag.kind == TagKind::EndTag => {
                self.tokens.borrow_mut().push(Token::End(tag.name));
            }
            HtmlToken::TagToken(tag) => {
                let raw = match tag.name {
                    local_name!("script") => Some(RawKind::ScriptData),
                    local_name!("style")
                    | local_name!("xmp")
                    | local_name!("iframe")
                    | local_name!("noembed")
                    | local_name!("noframes") => Some(RawKind::Rawtext),
                    local_name!("title") | local_name!("textarea") => Some(RawKind::Rcdata),
                    _ => None,
                };
                self.tokens.borrow_mut().push(Token::Start(tag));
                if let Some(kind) = raw {
                    return TokenSinkResult::RawData(kind);
                }
            }
            HtmlToken::CharacterTokens(text) => self.text(text),
            HtmlToken::NullCharacterToken => self.text(StrTendril::from_char('\0')),
            HtmlToken::CommentToken(_)
            | HtmlToken::DoctypeToken(_)
            | HtmlToken::ParseError(_)
            | HtmlToken::EOFToken => {}
        }
        TokenSinkResult::Continue
    }
}

/// The tokens of an HTML page (see [`Token`]).
fn tokens(html: &str) -> Vec<Token> {
    let tokenizer = Tokenizer::new(Collect::default(), TokenizerOpts::default());
    let input = BufferQueue::default();
    input.push_back(StrTendril::from_slice(html));
    // The sink never asks to run a script, so one feed reads everything.
    let _ = tokenizer.feed(&input);
    tokenizer.end();
    tokenizer.sink.tokens.take()
}

/// The value of attribute `name` of `tag`.
fn attribute<'a>(tag: &'a Tag, name: &str) -> Option<&'a str> {
    tag.attrs
        .iter()
        .find(|a| &*a.name.local == name)
        .map(|a| &*a.value)
}

/// `token` as a start tag named `name`.
fn start<'a>(token: &'a Token, name: &LocalName) -> Option<&'a Tag> {
    match token {
        Token::Start(tag) if tag.name == *name => Some(tag),
        _ => None,
    }
}

/// Whether `token` is a start tag whose `class` is exactly `class`.
fn has_class(token: &Token, class: &str) -> bool {
    matches!(token, Token::Start(tag) if attribute(tag, "class") == Some(class))
}

/// Whether `token` is the end tag `name`.
fn is_end(token: &Token, name: &LocalName) -> bool {
    matches!(token, Token::End(n) if n == name)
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

/// `src` without `./`, `.js`, `.min` and the `-HASH` mdBook adds; `None`
/// when it is not a script's file name.
fn script_base(src: &str) -> Option<&str> {
    let name = src.trim_start_matches("./");
    let stem = name.strip_suffix(".js")?;
    let stem = stem.strip_suffix(".min").unwrap_or(stem);
    let base = match stem.rsplit_once('-') {
        Some((base, hash)) if !hash.is_empty() && hash.chars().all(|c| c.is_ascii_hexdigit()) => {
            base
        }
        _ => stem,
    };
    Some(base.strip_suffix(".min").unwrap_or(base))
}

/// Whether `src` is one of [`MDBOOK_SCRIPTS`] at the book's root, as mdBook
/// writes it: `NAME.js`, `NAME.min.js`, or either with `-HASH` before `.js`.
fn is_mdbook_script(src: &str) -> bool {
    script_base(src).is_some_and(|base| !base.contains('/') && MDBOOK_SCRIPTS.contains(&base))
}

/// Whether `src` is the book's own theme script, the explorers'
/// ([`crate::book::publish::EXPLORER_JS`]), with or without mdBook's hash.
fn is_book_script(src: &str) -> bool {
    let own = crate::book::publish::EXPLORER_JS.trim_end_matches(".js");
    script_base(src).is_some_and(|base| base == own)
}

/// Whether a `<script>` in the content is an explorer's data, which the
/// preprocessor writes (`{{explorer ID}}`) and no browser runs.
fn is_explorer_data(tag: &Tag) -> bool {
    attribute(tag, "type") == Some("application/json")
        && attribute(tag, "class") == Some("explorer-data")
        && attribute(tag, "src").is_none()
}

/// Where the page's `<main>` element starts and ends, as token indices.
fn main_element(tokens: &[Token]) -> Option<(usize, usize)> {
    let open = tokens
        .iter()
        .position(|t| start(t, &local_name!("main")).is_some())?;
    let close = tokens
        .iter()
        .position(|t| is_end(t, &local_name!("main")))?;
    (open < close).then_some((open, close))
}

/// Problems with scripts on one page, given as its tokens (see the module
/// docs).
fn script_problems(tokens: &[Token]) -> Vec<String> {
    let mut problems = Vec::new();
    let (main, outside) = match main_element(tokens) {
        Some((open, close)) => (&tokens[open..close], [&tokens[..open], &tokens[close..]]),
        None => (&tokens[..0], [tokens, &tokens[..0]]),
    };
    for tag in main.iter().filter_map(|t| match t {
        Token::Start(tag) => Some(tag),
        _ => None,
    }) {
        let name = &*tag.name;
        let own_animation = name == "object"
            && attribute(tag, "data").is_some_and(|d| {
                d.starts_with(&format!("{}/", crate::book::preprocess::GENERATED))
            })
            && attribute(tag, "type") == Some("image/svg+xml");
        let own_data = name == "script" && is_explorer_data(tag);
        if matches!(name, "script" | "iframe" | "object" | "embed") && !own_animation && !own_data {
            problems.push(format!(
                "the content holds a <{name}> the book did not put there"
            ));
        }
        for attr in &tag.attrs {
            let key = &*attr.name.local;
            if key.starts_with("on") && key.len() > 2 {
                problems.push(format!("<{name}> has the event handler `{key}`"));
            }
            if attr.value.to_ascii_lowercase().contains("javascript:") {
                problems.push(format!("<{name}> has a `javascript:` URL"));
            }
        }
    }
    for src in outside
        .into_iter()
        .flatten()
        .filter_map(|t| start(t, &local_name!("script")))
        .filter_map(|tag| attribute(tag, "src"))
    {
        if !is_mdbook_script(src) && !is_book_script(src) {
            problems.push(format!(
                "<script> loads `{src}`, which is neither one of mdBook's scripts nor the book's"
            ));
        }
    }
    problems
}

fn is_external(url: &str) -> bool {
    url.starts_with("http:") || url.starts_with("https:") || url.starts_with("//")
}

/// What one page holds for the checks that need the other pages: its ids,
/// and the URLs its tags load or link to.
struct PageFacts {
    ids: BTreeSet<String>,
    /// `(tag, URL)` of every `src`, then every `href`, then every `data`
    /// attribute, each in the page's order.
    urls: Vec<(String, String)>,
    /// The problems found in the page alone.
    problems: Vec<String>,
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

    // Each page is read once, on its own; only its ids and URLs wait for
    // the other pages' ids.
    let order: Vec<(&String, &String)> = pages.iter().collect();
    let facts = crate::parallel::map(
        &order,
        |(_, html)| html.len(),
        |(name, html)| (name.as_str(), page_facts(name, html)),
    );
    let page_ids: BTreeMap<&str, &BTreeSet<String>> =
        facts.iter().map(|(name, f)| (*name, &f.ids)).collect();
    let mut problems: Vec<Problem> = Vec::new();
    for (name, facts) in &facts {
        let links = if skipped_page(name) {
            Vec::new()
        } else {
            link_problems(name, &facts.urls, &existing, &page_ids)
        };
        problems.extend(
            facts
                .problems
                .iter()
                .cloned()
                .chain(links)
                .map(|message| Problem {
                    file: name.to_string(),
                    message,
                }),
        );
    }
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

/// Pages that are mdBook's own and not checked (their ids still count).
fn skipped_page(name: &str) -> bool {
    name == "toc.html" || name == "404.html"
}

/// The ids and URLs of page `name`, and the problems it has on its own
/// (see the module docs).
fn page_facts(name: &str, html: &str) -> PageFacts {
    let tokens = tokens(html);
    let tags = || {
        tokens.iter().filter_map(|t| match t {
            Token::Start(tag) => Some(tag),
            _ => None,
        })
    };
    let ids = tags()
        .filter_map(|tag| attribute(tag, "id"))
        .map(str::to_string)
        .collect();
    let urls = ["src", "href", "data"]
        .into_iter()
        .flat_map(|attr| {
            tags().filter_map(move |tag| {
                attribute(tag, attr).map(|url| (tag.name.to_string(), url.to_string()))
            })
        })
        .collect();
    let mut problems = if skipped_page(name) {
        Vec::new()
    } else {
        page_problems(&tokens)
    };
    // The print page holds every chapter: a sentence may recur across them.
    if !skipped_page(name) && name != crate::book::pdf::PRINT_PAGE {
        let body = main_element(&tokens).map_or(&tokens[..], |(open, close)| &tokens[open..close]);
        problems.extend(prose::repeated(&prose::prose_sentences(body, true)));
        problems.extend(prose::dangling(&prose::prose_sentences(body, false)));
    }
    PageFacts {
        ids,
        urls,
        problems,
    }
}

/// How an mdBook include starts; one still in a page was not resolved.
const UNRESOLVED_INCLUDE: &str = "{{#include ";

/// Problems of one page, given as its tokens, that need no other page.
fn page_problems(tokens: &[Token]) -> Vec<String> {
    let mut problems = Vec::new();
    let mut problem = |message: String| problems.push(message);
    let body = tokens
        .iter()
        .position(|t| start(t, &local_name!("main")).is_some())
        .map_or(tokens, |open| &tokens[open + 1..]);
    // Outside text (a name, a path) may hold `$`, `{{` or `_` as written.
    let prose = prose_text(body);
    for marker in ["{{", "}}", "$$", "\\frac", "\\begin", "\\mathbf", "\\alpha"] {
        if prose.contains(marker) {
            problem(format!("raw `{marker}` left in the page"));
        }
    }
    // mdBook leaves an include whose file it cannot read as written, in
    // code listings too, where the check above does not look.
    for token in body {
        if let Token::Text(text) = token {
            for (at, _) in text.match_indices(UNRESOLVED_INCLUDE) {
                let target = text[at + UNRESOLVED_INCLUDE.len()..]
                    .split("}}")
                    .next()
                    .unwrap_or_default()
                    .trim();
                problem(format!(
                    "`{UNRESOLVED_INCLUDE}{target}}}}}` was not included: mdBook could not read \
                     the file (a book copied away from the workspace loses `../../src`)"
                ));
            }
        }
    }
    let merror = body
        .iter()
        .any(|t| start(t, &local_name!("merror")).is_some());
    // `\ ` written as an escaped entity, which shows as `&nbsp;`.
    let escaped_space = body.iter().any(|t| match t {
        Token::Text(text) => text.contains("&nbsp;"),
        Token::Start(tag) => tag.attrs.iter().any(|a| a.value.contains("&nbsp;")),
        Token::End(_) => false,
    });
    for (bad, found) in [("<merror", merror), ("&amp;nbsp;", escaped_space)] {
        if found {
            problem(format!("a formula did not render (`{bad}`)"));
        }
    }
    for p in script_problems(tokens) {
        problem(p);
    }
    if text_inside(body, &local_name!("math")).contains('\\') {
        problem("a formula shows a raw `\\` command".into());
    }
    if prose.contains('$') {
        problem("a `$` is left in the prose (unrendered TeX?)".into());
    }
    for message in mathml_problems(body) {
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
    for message in figure_alternatives(body) {
        problem(message);
    }
    problems
}

/// Every image of a figure has a text alternative that says what it shows
/// in numbers: an `alt` with a digit that is not just the caption.
fn figure_alternatives(body: &[Token]) -> Vec<String> {
    let mut problems = Vec::new();
    for (at, token) in body.iter().enumerate() {
        if start(token, &local_name!("figure")).is_none() {
            continue;
        }
        // An unclosed figure runs to the end of the page.
        let inside = &body[at..=closing(body, at).min(body.len() - 1)];
        let caption = text_inside(inside, &local_name!("figcaption"));
        for image in inside.iter().filter_map(|t| start(t, &local_name!("img"))) {
            let src = attribute(image, "src").unwrap_or_default();
            match attribute(image, "alt") {
                None => problems.push(format!("figure image `{src}` has no alt text")),
                Some(alt) if !states_a_number(alt) => problems.push(format!(
                    "the alt text of `{src}` states no number: \u{201c}{alt}\u{201d}"
                )),
                Some(alt) if caption.contains(alt.trim()) => {
                    problems.push(format!("the alt text of `{src}` only repeats the caption"))
                }
                Some(_) => {}
            }
        }
    }
    problems
}

/// Whether `text` states a number of its own: a run of digits that is not
/// part of a name (`q1`, `log10`, `θ_2`), so the digits of an axis label
/// alone do not count.
fn states_a_number(text: &str) -> bool {
    let chars: Vec<char> = text.chars().collect();
    let in_name = |c: Option<&char>| c.is_some_and(|c| c.is_alphabetic() || *c == '_');
    let mut i = 0;
    while i < chars.len() {
        if !chars[i].is_ascii_digit() {
            i += 1;
            continue;
        }
        let start = i;
        while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
            i += 1;
        }
        let before = start.checked_sub(1).and_then(|b| chars.get(b));
        if !in_name(before) && !in_name(chars.get(i)) {
            return true;
        }
    }
    false
}

/// Problems of the URLs of page `name` (see [`PageFacts`]): an outside
/// resource, a missing file, an anchor that is not an id of its page.
/// `existing` holds every file of the build and `page_ids` every page's ids.
fn link_problems(
    name: &str,
    urls: &[(String, String)],
    existing: &BTreeSet<String>,
    page_ids: &BTreeMap<&str, &BTreeSet<String>>,
) -> Vec<String> {
    let mut problems = Vec::new();
    let dir = Path::new(name).parent().unwrap_or(Path::new(""));
    for (tag, url) in urls {
        if is_external(url) {
            if tag != "a" {
                problems.push(format!("<{tag}> loads `{url}` from outside the book"));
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
            problems.push(format!("<{tag}> refers to missing `{url}`"));
            continue;
        }
        if !anchor.is_empty()
            && let Some(ids) = page_ids.get(target.as_str())
            && !ids.contains(anchor)
        {
            problems.push(format!("link `{url}`: no anchor `#{anchor}`"));
        }
    }
    problems
}

/// Most words an answer box may hold: the result, the number and the
/// verdict in one to three sentences (formulas count as one word each).
pub const ANSWER_WORDS: usize = 90;

/// The words of some tokens' text, each `<math>` one word.
fn words(tokens: &[Token]) -> usize {
    let mut text = String::new();
    let mut in_math = false;
    for token in tokens {
        match token {
            Token::Start(tag) if !in_math && tag.name == local_name!("math") => {
                in_math = true;
                text.push_str(" formula ");
            }
            Token::End(name) if in_math && *name == local_name!("math") => in_math = false,
            _ if in_math => {}
            Token::Start(_) | Token::End(_) => text.push(' '),
            Token::Text(t) => text.push_str(t),
        }
    }
    text.split_whitespace()
        .filter(|w| w.chars().any(char::is_alphanumeric))
        .count()
}

/// The index of the end tag that closes the element opened at `open`, or
/// `tokens.len()` if none does.
fn closing(tokens: &[Token], open: usize) -> usize {
    let Token::Start(tag) = &tokens[open] else {
        return open;
    };
    let mut depth = 0usize;
    for (i, token) in tokens.iter().enumerate().skip(open + 1) {
        match token {
            Token::Start(t) if t.name == tag.name && !t.self_closing => depth += 1,
            Token::End(name) if *name == tag.name => {
                if depth == 0 {
                    return i;
                }
                depth -= 1;
            }
            _ => {}
        }
    }
    tokens.len()
}

/// Every homework question (a heading with an id `q-…`) must open with its
/// answer box (`<div class="answer">`) of at most [`ANSWER_WORDS`] words.
fn answer_boxes(body: &[Token]) -> Vec<String> {
    let mut problems = Vec::new();
    for (at, token) in body.iter().enumerate() {
        let Token::Start(tag) = token else {
            continue;
        };
        let heading = matches!(
            tag.name,
            local_name!("h1")
                | local_name!("h2")
                | local_name!("h3")
                | local_name!("h4")
                | local_name!("h5")
                | local_name!("h6")
        );
        let Some(id) = attribute(tag, "id").filter(|id| heading && id.starts_with("q-")) else {
            continue;
        };
        let after_heading = (closing(body, at) + 1).min(body.len());
        let next = body[after_heading..]
            .iter()
            .position(|t| !matches!(t, Token::Text(text) if text.trim().is_empty()))
            .map(|i| after_heading + i);
        let Some(open) = next.filter(|&i| {
            start(&body[i], &local_name!("div")).is_some() && has_class(&body[i], "answer")
        }) else {
            problems.push(format!("question `{id}` does not open with its answer box"));
            continue;
        };
        let n = words(&body[open + 1..closing(body, open)]);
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
fn uncaptioned_tables(body: &[Token]) -> Vec<String> {
    let mut problems = Vec::new();
    let mut previous_table = 0;
    for at in (0..body.len()).filter(|&i| start(&body[i], &local_name!("table")).is_some()) {
        let before = &body[previous_table..at];
        previous_table = at;
        let captioned = before.iter().any(|t| has_class(t, "table-caption"));
        let title_page = before
            .iter()
            .rposition(|t| has_class(t, "title-page"))
            .is_some_and(|open| {
                !before[open..]
                    .iter()
                    .any(|t| is_end(t, &local_name!("div")))
            });
        if !captioned && !title_page {
            let first_cell = body[at..]
                .iter()
                .position(|t| start(t, &local_name!("th")).is_some())
                .and_then(|i| match body.get(at + i + 1) {
                    Some(Token::Text(text)) => Some(&**text),
                    _ => None,
                })
                .unwrap_or("");
            problems.push(format!(
                "a table (first header `{}`) has no caption: put `{{{{table ID caption}}}}` before it",
                first_cell.trim()
            ));
        }
    }
    problems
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

/// Problems of the `<math>` elements among `tokens`: elements with the
/// wrong number of children, text outside token elements, tags that do not
/// nest.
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
    let mut formula: Vec<&Token> = Vec::new();
    let mut bad: Vec<String> = Vec::new();
    for token in tokens {
        if stack.is_empty() && start(token, &local_name!("math")).is_none() {
            continue;
        }
        formula.push(token);
        match token {
            Token::Start(tag) => {
                let name = &*tag.name;
                if let Some(parent) = stack.last_mut() {
                    parent.children += 1;
                }
                if !tag.self_closing {
                    stack.push(Open { name, children: 0 });
                } else if let Some(n) = mathml_arity(name) {
                    bad.push(format!("<{name}/> has no children, not {n}"));
                }
            }
            Token::End(name) => {
                let name = &**name;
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
fn formula_text(tokens: &[&Token]) -> String {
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
/// preformatted text, formulas, scripts, styles and the verbatim spans of
/// outside text ([`crate::book::escape::text`]); each other tag becomes a space.
fn prose_text(tokens: &[Token]) -> String {
    let mut text = String::new();
    let mut skipping: Vec<&LocalName> = Vec::new();
    let mut at = 0;
    while at < tokens.len() {
        match &tokens[at] {
            Token::Start(tag)
                if tag.name == local_name!("span")
                    && attribute(tag, "class") == Some(crate::book::escape::VERBATIM_CLASS) =>
            {
                at = closing(tokens, at);
            }
            Token::Start(tag)
                if !tag.self_closing
                    && matches!(
                        tag.name,
                        local_name!("pre")
                            | local_name!("code")
                            | local_name!("math")
                            | local_name!("script")
                            | local_name!("style")
                    ) =>
            {
                skipping.push(&tag.name);
            }
            Token::End(name) if skipping.last() == Some(&name) => {
                skipping.pop();
            }
            Token::Start(_) | Token::End(_) => text.push(' '),
            Token::Text(t) if skipping.is_empty() => text.push_str(t),
            Token::Text(_) => {}
        }
        at += 1;
    }
    text
}

/// The text inside the elements `tag` among `tokens`.
fn text_inside(tokens: &[Token], tag: &LocalName) -> String {
    let mut text = String::new();
    let mut depth = 0usize;
    for token in tokens {
        match token {
            Token::Start(t) if !t.self_closing && t.name == *tag => depth += 1,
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
        assert!(uncaptioned_tables(&tokens(captioned)).is_empty());
        let form = r#"<div class="title-page"><p>Hi</p><div class="table-wrapper"><table><tr><th>Name</th></tr></table></div></div>"#;
        assert!(uncaptioned_tables(&tokens(form)).is_empty());
        let two = format!(
            "{captioned}<p>text</p><div class=\"table-wrapper\"><table><thead><tr><th>joint</th></tr></thead></table></div>"
        );
        let found = uncaptioned_tables(&tokens(&two));
        assert_eq!(found.len(), 1);
        assert!(found[0].contains("`joint`"), "{found:?}");
    }

    #[test]
    fn questions_open_with_a_short_answer() {
        let good = r##"<h2 id="q-2-1-a"><a href="#q-2-1-a">a) Q</a></h2>
<div class="answer"><p>Yes: <math><mi>x</mi><mo>=</mo><mn>1</mn></math>, it is.</p></div>"##;
        assert_eq!(answer_boxes(&tokens(good)), Vec::<String>::new());
        assert_eq!(
            words(&tokens("<p>Yes: <math><mi>x</mi></math>, it is.</p>")),
            4
        );
        let missing = r#"<h2 id="q-2-1-b">b) Q</h2><p>Text first.</p>"#;
        assert_eq!(
            answer_boxes(&tokens(missing)),
            vec!["question `q-2-1-b` does not open with its answer box".to_string()]
        );
        let long = format!(
            r#"<h2 id="q-2-2-c">c)</h2><div class="answer"><p>{}</p></div>"#,
            "word ".repeat(ANSWER_WORDS + 1)
        );
        assert!(
            answer_boxes(&tokens(&long))[0].contains("91 words"),
            "{:?}",
            answer_boxes(&tokens(&long))
        );
        // Other ids are not questions.
        assert!(answer_boxes(&tokens(r#"<h2 id="results">R</h2><p>x</p>"#)).is_empty());
    }

    #[test]
    fn a_number_in_a_name_is_not_a_number_stated() {
        for (text, states) in [
            ("q1 against t", false),
            ("log10(n) against log10(t)", false),
            ("θ_2 and u2", false),
            ("y from 0 to 3.00", true),
            ("u₁: −20.0 to 20.0", true),
            ("at 5 s", true),
            ("4.4 %", true),
        ] {
            assert_eq!(states_a_number(text), states, "{text}");
        }
    }

    #[test]
    fn an_unclosed_figure_is_checked_to_the_end_of_the_page() {
        let page = tokens(r#"<main><p>x</p><figure><img src="a.svg" alt="A plot.">"#);
        let found = figure_alternatives(&page);
        assert_eq!(found.len(), 1, "{found:?}");
        assert!(found[0].contains("states no number"), "{found:?}");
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
            <script src="https://cdn.example/x.js"></script><a href="good.html#nope">x</a>
            <pre><code>{{#include ../../src/x.rs:a}}</code></pre>
            <figure><img src="generated/a.svg" alt="A plot."><figcaption>A plot.</figcaption></figure>
            <figure><img src="generated/a.svg" alt="y from 1 to 2"><figcaption>y from 1 to 2, it says.</figcaption></figure></main>"##,
        )
        .unwrap();
        let problems = book(&dir).unwrap();
        let text: Vec<String> = problems.iter().map(|p| p.to_string()).collect();
        assert!(text.iter().all(|p| p.starts_with("bad.html")), "{text:?}");
        for expected in [
            "raw `{{`",
            "`{{#include ../../src/x.rs:a}}` was not included",
            "states no number: \u{201c}A plot.\u{201d}",
            "only repeats the caption",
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
            script_problems(&tokens(&page(mdbook, "<p>fine &lt;script&gt;</p>"))),
            Vec::<String>::new()
        );
        for (main, says) in [
            ("<p><script>alert(1)</script></p>", "<script>"),
            ("<p><SCRIPT SRC=x.js></SCRIPT></p>", "<script>"),
            (r#"<img src="a.svg" onerror="alert(1)">"#, "`onerror`"),
            (r#"<a href="javascript:alert(1)">x</a>"#, "`javascript:`"),
            ("<iframe src=x></iframe>", "<iframe>"),
        ] {
            let problems = script_problems(&tokens(&page(mdbook, main)));
            assert!(
                problems.iter().any(|p| p.contains(says)),
                "{main}: {problems:?}"
            );
        }
        let foreign = script_problems(&tokens(&page(
            r#"<script src="generated/evil.js"></script>"#,
            "",
        )));
        assert!(foreign[0].contains("generated/evil.js"), "{foreign:?}");
        // The explorers: the theme's script, and data no browser runs.
        let explorer = page(
            r#"<script src="theme/explorer-0a1b2c3d.js"></script>"#,
            r#"<div class="explorer"><script type="application/json" class="explorer-data">{}</script></div>"#,
        );
        assert_eq!(script_problems(&tokens(&explorer)), Vec::<String>::new());
        let executable = page(
            "",
            r#"<script class="explorer-data">alert(1)</script><script type="application/json" class="explorer-data" src="x.js"></script>"#,
        );
        assert_eq!(script_problems(&tokens(&executable)).len(), 2);
        assert!(is_book_script("theme/explorer.js") && !is_book_script("explorer.js"));
        assert!(is_mdbook_script("toc-446ff925.js") && is_mdbook_script("highlight.js"));
        assert!(!is_mdbook_script("tocx-446ff925.js") && !is_mdbook_script("a/book.js"));
    }

    /// Tokens as `<p>`, `<br/>`, `</p>` and text.
    fn written(tokens: &[Token]) -> Vec<String> {
        tokens
            .iter()
            .map(|t| match t {
                Token::Start(tag) if tag.self_closing => format!("<{}/>", tag.name),
                Token::Start(tag) => format!("<{}>", tag.name),
                Token::End(name) => format!("</{name}>"),
                Token::Text(text) => text.to_string(),
            })
            .collect()
    }

    #[test]
    fn tokens_split_tags_and_text() {
        let t = tokens(r#"<p class="a>b">x<!-- <i> --><br/>y</p>"#);
        assert_eq!(written(&t), ["<p>", "x", "<br/>", "y", "</p>"]);
        assert_eq!(
            attribute(start(&t[0], &local_name!("p")).unwrap(), "class"),
            Some("a>b")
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

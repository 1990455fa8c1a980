//! The book's preprocessor: results into prose, figures into pages, LaTeX into MathML.
//!
//! It runs after mdBook's `links` preprocessor (so included files are already
//! in place). First it removes the whitespace that the `~` of condition
//! directives strip (`{{~#if KEY~}}`, see [`strip_whitespace`]). Then it
//! replaces every part of a chapter guarded by `{{needs KEY}}` whose results
//! could not be computed by a notice giving the reason (see
//! [`apply_guards`]), and then keeps the branch of each condition
//! `{{#if KEY}} … {{else}} … {{/if}}` that the boolean result KEY chooses
//! (see [`apply_conditions`]), so the branch not taken is never looked at
//! again. Then it does three things to every chapter: fills `{{res ...}}`
//! placeholders from `results.json`, turns `{{figure ID}}` into a numbered
//! figure and `{{fig ID}}` into a "Figure N" link, numbers display equations
//! that carry `\label{NAME}` (referenced as `{{eq NAME}}`), turns `{{cite KEY}}`
//! into a numbered link to the References chapter, which `{{bibliography}}`
//! fills (see `cite`), and renders `$...$` and `$$...$$` to MathML. `cargo xtask report` registers it in-process; the
//! mdBook CLI (`mdbook serve book`) runs the same code as
//! `cargo xtask mdbook-preprocessor`, declared in `book/book.toml`.
//!
//! Every error names the chapter's file, line and column as the author wrote
//! them: each pass that rewrites a chapter records where the pieces of its
//! output came from (an [`Origin`]), so a place in the rewritten text is
//! traced back through stripped whitespace, removed branches and guarded
//! sections.

use crate::book::cite::{self, Bibliography};
use crate::book::directive::{self, Directive, Found};
use crate::book::math;
use crate::book::placeholders::{self, Context};
use crate::report::outputs::{FigureEntry, Results};
use anyhow::{Context as _, Result, anyhow, bail};
use mdbook_preprocessor::book::{Book, Chapter};
use mdbook_preprocessor::{Preprocessor, PreprocessorContext};
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::ops::Range;
use std::path::Path;

/// The preprocessor's name in `book.toml` (`[preprocessor.report]`).
pub const NAME: &str = "report";

/// Where the generated files live, relative to the book's `src`.
pub const GENERATED: &str = "generated";

/// The results key naming the Spinbot data file of the build.
pub const DATA_FILE_KEY: &str = "spinbot.data_file";

/// The no-break space between "Figure", "Table" or "Eq." and its number, so
/// a line never ends between them.
const NBSP: char = '\u{a0}';

/// Our preprocessor, holding the results when run in-process.
pub struct BookPreprocessor {
    results: Option<Results>,
}

impl BookPreprocessor {
    /// With results computed in this process.
    pub fn with_results(results: Results) -> Self {
        BookPreprocessor {
            results: Some(results),
        }
    }

    /// Reading `src/generated/results.json` of the book when run.
    pub fn from_disk() -> Self {
        BookPreprocessor { results: None }
    }
}

impl Preprocessor for BookPreprocessor {
    fn name(&self) -> &str {
        NAME
    }

    fn run(
        &self,
        ctx: &PreprocessorContext,
        mut book: Book,
    ) -> mdbook_preprocessor::errors::Result<Book> {
        let src = ctx.root.join(&ctx.config.book.src);
        let loaded;
        let Results {
            values: results,
            figures,
        } = match &self.results {
            Some(r) => r,
            None => {
                let path = src.join(GENERATED).join("results.json");
                let text = std::fs::read_to_string(&path).with_context(|| {
                    format!(
                        "cannot read {} (run `cargo xtask report` first)",
                        path.display()
                    )
                })?;
                loaded = Results::from_json(&text, &path.display().to_string())?;
                &loaded
            }
        };
        let figures: BTreeMap<String, &FigureEntry> =
            figures.iter().map(|f| (f.id.clone(), f)).collect();

        let mut error = None;
        let mut origins = Vec::new();
        book.for_each_chapter_mut(|ch| {
            if error.is_some() {
                return;
            }
            match choose(ch, &src, results) {
                Ok(origin) => origins.push(origin),
                Err(e) => error = Some(e),
            }
        });
        if let Some(e) = error {
            return Err(e);
        }
        let mut labels = Labels::collect(&mut book)?;
        labels.bibliography = bibliography(&src, &labels)?;
        let chapters: BTreeSet<String> = book
            .iter()
            .filter_map(|item| match item {
                mdbook_preprocessor::book::BookItem::Chapter(ch) => Some(chapter_path(ch)),
                _ => None,
            })
            .collect();

        // The chapters are processed in parallel (each reads only the
        // labels of all), on copies taken in the order in which their new
        // contents are then put in place; the first error in that order is
        // the one reported.
        let mut copies = Vec::new();
        let mut origins = origins.into_iter();
        book.for_each_chapter_mut(|ch| copies.push((ch.clone(), origins.next())));
        let mut contents = crate::parallel::map(
            &copies,
            |(ch, _)| ch.content.len(),
            |(ch, origin)| {
                let origin = origin
                    .as_ref()
                    .ok_or_else(|| anyhow!("chapter `{}` was not prepared", ch.name))?;
                process_chapter(ch, &src, origin, results, &figures, &labels)
                    .map(|content| unlink_absent_chapters(&content, &chapters))
            },
        )
        .into_iter();
        let mut error = None;
        book.for_each_chapter_mut(|ch| match contents.next() {
            _ if error.is_some() => {}
            Some(Ok(content)) => ch.content = content,
            Some(Err(e)) => error = Some(e),
            None => error = Some(anyhow!("chapter `{}` was not processed", ch.name)),
        });
        match error {
            Some(e) => Err(e),
            None => Ok(book),
        }
    }
}

/// Shown where a chapter's results would be when they could not be computed.
const UNAVAILABLE_NOTICE: &str = "Not computed for this build's data:";

/// Handles `{{needs KEY}}`, which guards the rest of its section: from the
/// directive to the next heading of the same or a higher level than the
/// heading above it (to the end of the chapter if none is above it).
///
/// When the stage behind KEY could not run (it stored
/// `{"unavailable": REASON}` there), the guarded part is replaced by a notice
/// with the reason, so its placeholders, figures and equations never reach
/// the later passes (and figures are numbered without them). Otherwise the
/// directive is removed and the part stays. A guard inside a removed part
/// goes with it. A KEY that is not in the results at all is an error.
/// `found` are the content's directives, parsed once by the caller.
fn apply_guards(content: &str, found: Vec<Found>, results: &Value) -> Result<Rewritten> {
    use pulldown_cmark::{Event, Parser, Tag};
    let headings: Vec<(usize, usize)> = Parser::new(content)
        .into_offset_iter()
        .filter_map(|(event, range)| match event {
            Event::Start(Tag::Heading { level, .. }) => Some((range.start, level as usize)),
            _ => None,
        })
        .collect();
    let mut out = Rewriter::new(content);
    let mut last = 0;
    for Found {
        range, directive, ..
    } in found
    {
        let Directive::Needs { key } = directive else {
            continue;
        };
        if range.start < last {
            continue;
        }
        let reason = placeholders::unavailable_reason(results, &key)
            .with_context(|| format!("`{{{{needs {key}}}}}`"))?;
        out.copy(last..range.start);
        match reason {
            None => last = range.end,
            Some(reason) => {
                let level = headings
                    .iter()
                    .rev()
                    .find(|(at, _)| *at < range.start)
                    .map_or(0, |&(_, level)| level);
                let end = headings
                    .iter()
                    .find(|&&(at, l)| at > range.start && level > 0 && l <= level)
                    .map_or(content.len(), |&(at, _)| at);
                out.insert(
                    &format!(
                        "<div class=\"unavailable\">\n\n**{UNAVAILABLE_NOTICE}** {}\n\n</div>\n\n",
                        crate::book::escape::text(&sentence(&reason))
                    ),
                    range.start,
                );
                last = end;
            }
        }
    }
    out.copy(last..content.len());
    Ok(out.finish())
}

/// Keeps, of each condition `{{#if KEY}} A {{else}} B {{/if}}` in `text`,
/// A when the result KEY is true and B when it is false (`{{#if not KEY}}`:
/// the other way round; without `{{else}}`, B is empty), nested conditions
/// inside the kept branch chosen in turn. The branch not taken is removed
/// unread: its keys are not looked up, its placeholders not filled, so it
/// may name results this build lacks (the parser has checked that it is well
/// formed). A condition directive alone on its line takes the line with it,
/// so branches may hold whole paragraphs, list items or display math without
/// leaving blank lines; within a line, the branch is the text between the
/// directives (without the whitespace a `~` strips, removed before: see
/// [`strip_whitespace`]). A KEY that is not in the results, or whose value
/// is not a JSON boolean, is an error naming the place `locate` gives for an
/// offset of `text`. `found` are the directives of `text`, balanced.
fn apply_conditions(
    text: &str,
    found: &[Found],
    results: &Value,
    locate: &dyn Fn(usize) -> String,
) -> Result<Rewritten> {
    /// An `{{#if}}` or `{{#list}}` whose end is still to come.
    struct Open {
        /// The text around the block is kept.
        outer: bool,
        /// A condition: whether it holds (its value, negated by `not`).
        holds: bool,
        /// A condition: past its `{{else}}`.
        in_else: bool,
        /// A list: each item's flag, and the item the text is in.
        items: Option<(Vec<bool>, usize)>,
    }
    impl Open {
        fn kept(&self) -> bool {
            self.outer
                && match &self.items {
                    Some((flags, at)) => flags.get(*at).copied().unwrap_or(false),
                    None => self.holds != self.in_else,
                }
        }
    }
    let kept = |open: &[Open]| open.last().is_none_or(Open::kept);
    let fail = |d: &Found, e: anyhow::Error| {
        anyhow!(
            "{}: `{}`: {e}",
            locate(d.range.start),
            &text[d.range.clone()]
        )
    };
    let mut out = Rewriter::new(text);
    let mut open: Vec<Open> = Vec::new();
    let mut last = 0;
    for d in found {
        if !matches!(
            d.directive,
            Directive::If { .. }
                | Directive::Else
                | Directive::EndIf
                | Directive::List { .. }
                | Directive::Item
                | Directive::EndList
        ) {
            continue;
        }
        let cut = own_line(text, &d.range);
        if kept(&open) && cut.start > last {
            out.copy(last..cut.start);
        }
        last = cut.end;
        match &d.directive {
            Directive::If { key, negated } => {
                let outer = kept(&open);
                let holds = outer
                    && placeholders::condition(results, key).map_err(|e| fail(d, e))? != *negated;
                open.push(Open {
                    outer,
                    holds,
                    in_else: false,
                    items: None,
                });
            }
            Directive::Else => {
                if let Some(o) = open.last_mut() {
                    o.in_else = true;
                }
            }
            Directive::List { key } => {
                let outer = kept(&open);
                let flags = if outer {
                    placeholders::flags(results, key).map_err(|e| fail(d, e))?
                } else {
                    Vec::new()
                };
                let list = Open {
                    outer,
                    holds: true,
                    in_else: false,
                    items: Some((flags, 0)),
                };
                if list.kept() {
                    out.insert(&list_separator(&list.items.as_ref().unwrap().0, 0), cut.end);
                }
                open.push(list);
            }
            Directive::Item => {
                if let Some(list) = open.last_mut() {
                    if let Some((flags, at)) = &mut list.items {
                        *at += 1;
                        if list.outer && *at >= flags.len() {
                            return Err(fail(
                                d,
                                anyhow!(
                                    "the list has {} entries, fewer than its items",
                                    flags.len()
                                ),
                            ));
                        }
                    }
                    if list.kept() {
                        let (flags, at) = list.items.as_ref().unwrap();
                        out.insert(&list_separator(flags, *at), cut.end);
                    }
                }
            }
            Directive::EndList => {
                if let Some(Open {
                    outer: true,
                    items: Some((flags, at)),
                    ..
                }) = open.last()
                    && *at + 1 != flags.len()
                {
                    return Err(fail(
                        d,
                        anyhow!("the list has {} entries but {} items", flags.len(), at + 1),
                    ));
                }
                open.pop();
            }
            _ => {
                open.pop();
            }
        }
    }
    if last < text.len() {
        out.copy(last..text.len());
    }
    Ok(out.finish())
}

/// What stands before item `at` of a list whose kept items are the `true`
/// entries of `flags`, when it is kept: nothing before the first, the
/// conjunction before the last, a comma before the others.
fn list_separator(flags: &[bool], at: usize) -> String {
    let rank = flags[..at].iter().filter(|f| **f).count();
    let kept = flags.iter().filter(|f| **f).count();
    if rank == 0 {
        String::new()
    } else if rank + 1 == kept {
        LIST_AND.to_string()
    } else {
        LIST_COMMA.to_string()
    }
}

/// The separators of a prose list: `A, B and C`.
const LIST_COMMA: &str = ", ";
const LIST_AND: &str = " and ";

/// The part of `text` a condition directive at `range` takes away: its line
/// with the line end when nothing but blanks (the [`directive::WHITESPACE`]
/// a `~` strips) shares the line with it, otherwise the directive alone.
fn own_line(text: &str, range: &Range<usize>) -> Range<usize> {
    let start = text[..range.start].rfind('\n').map_or(0, |i| i + 1);
    let end = text[range.end..]
        .find('\n')
        .map_or(text.len(), |i| range.end + i + 1);
    let blank = |s: &str| s.chars().all(|c| directive::WHITESPACE.contains(&c));
    if blank(&text[start..range.start]) && blank(&text[range.end..end]) {
        start..end
    } else {
        range.clone()
    }
}

/// `text` without the whitespace that the `~` of its condition directives
/// `found` strip ([`directive::stripped`]: the run of spaces, tabs and line
/// breaks right before a `{{~` and right after a `~}}`), the directives
/// themselves kept as written; `None` when none strips any. It runs on the
/// chapter as written, before guards and conditions, so the whitespace goes
/// whichever branch is chosen, and the rule that a condition alone on its
/// line takes its line ([`apply_conditions`]) sees the text that is left.
fn strip_whitespace(text: &str, found: &[Found]) -> Option<Rewritten> {
    let runs = directive::stripped(text, found);
    if runs.is_empty() {
        return None;
    }
    let mut out = Rewriter::new(text);
    let mut last = 0;
    for run in runs {
        if run.start > last {
            out.copy(last..run.start);
        }
        last = last.max(run.end);
    }
    out.copy(last..text.len());
    Some(out.finish())
}

/// How `{{#if` opens a condition; mdBook's `links` preprocessor, which runs
/// before ours, takes the backslash off every `\{{#…}}`.
const IF_OPEN: &str = "{{#if";

/// Puts back the backslash that mdBook took off each `\{{#if` of the
/// chapter's file `source`, so that the parser sees the escape in `content`
/// (mdBook's output for it). The n-th `{{#if` of `content` is the n-th of
/// `source`; when included files add some, that cannot be told and an escape
/// in `source` is an error. `None`: nothing to put back.
fn restore_escapes(content: &str, source: &str) -> Result<Option<Rewritten>> {
    let places = |text: &str| -> Vec<(usize, bool)> {
        text.match_indices(IF_OPEN)
            .map(|(at, _)| (at, text[..at].ends_with('\\')))
            .collect()
    };
    let written = places(source);
    if !written.iter().any(|&(_, escaped)| escaped) {
        return Ok(None);
    }
    let seen = places(content);
    if seen.len() != written.len() {
        bail!(
            "it escapes a `\\{IF_OPEN}` and includes files that hold `{IF_OPEN}` too, so the \
             escaped ones cannot be told apart (write the included text into the chapter)"
        );
    }
    let mut out = Rewriter::new(content);
    let mut last = 0;
    for (&(at, already), &(_, escaped)) in seen.iter().zip(&written) {
        if escaped && !already {
            out.copy(last..at);
            out.insert("\\", at);
            last = at;
        }
    }
    out.copy(last..content.len());
    Ok(Some(out.finish()))
}

/// Strips the whitespace its `~`s mark and applies the chapter's guards and
/// conditions to its content (after checking every directive of it, so a
/// malformed one is reported with its place whatever pass would meet it,
/// and whichever branch is taken); returns where the new content came from.
fn choose(ch: &mut Chapter, src: &Path, results: &Value) -> Result<Origin> {
    let mut origin = Origin::new(&ch.content);
    let source = ch
        .source_path
        .as_ref()
        .filter(|_| ch.content.contains(IF_OPEN))
        .and_then(|p| std::fs::read_to_string(src.join(p)).ok());
    if let Some(source) = source {
        let restored = restore_escapes(&ch.content, &source)
            .with_context(|| format!("chapter `{}` ({})", ch.name, chapter_path(ch)))?;
        if let Some(restored) = restored {
            ch.content = origin.then(restored);
        }
    }
    let mut found = directives(ch, src, &origin)?;
    if let Some(stripped) = strip_whitespace(&ch.content, &found) {
        ch.content = origin.then(stripped);
        // Stripping shifts the directives: they are parsed again.
        found = directives(ch, src, &origin)?;
    }
    let guarded = apply_guards(&ch.content, found, results)
        .with_context(|| format!("chapter `{}`", ch.name))?;
    ch.content = origin.then(guarded);
    // A guard may have cut a condition in two: parsed again.
    let found = directives(ch, src, &origin)?;
    let chosen = apply_conditions(&ch.content, &found, results, &|at| {
        locate(ch, src, &origin, at, None)
    })?;
    ch.content = origin.then(chosen);
    Ok(origin)
}

/// One piece of a rewritten text: from byte `at` of it on, a copy of the
/// input from byte `from` (`copied`), or text put in place of the input at
/// `from`.
#[derive(Debug, Clone, Copy)]
struct Piece {
    at: usize,
    from: usize,
    copied: bool,
}

/// A text rewritten from an input, and where its pieces came from.
#[derive(Debug, Clone, Default)]
struct Rewritten {
    text: String,
    pieces: Vec<Piece>,
}

/// The input's offset for `offset` of a text rewritten in `pieces`.
fn source_of(pieces: &[Piece], offset: usize) -> usize {
    let i = pieces.partition_point(|p| p.at <= offset);
    match i.checked_sub(1).map(|i| pieces[i]) {
        Some(p) if p.copied => p.from + (offset - p.at),
        Some(p) => p.from,
        None => offset,
    }
}

/// Builds a [`Rewritten`] from pieces of `input` and new text.
struct Rewriter<'a> {
    input: &'a str,
    out: Rewritten,
}

impl<'a> Rewriter<'a> {
    fn new(input: &'a str) -> Self {
        Rewriter {
            input,
            out: Rewritten {
                text: String::with_capacity(input.len()),
                pieces: Vec::new(),
            },
        }
    }

    /// Appends `range` of the input.
    fn copy(&mut self, range: Range<usize>) {
        if range.is_empty() {
            return;
        }
        self.out.pieces.push(Piece {
            at: self.out.text.len(),
            from: range.start,
            copied: true,
        });
        self.out.text.push_str(&self.input[range]);
    }

    /// Appends `text`, which stands for the input at offset `from`.
    fn insert(&mut self, text: &str, from: usize) {
        if text.is_empty() {
            return;
        }
        self.out.pieces.push(Piece {
            at: self.out.text.len(),
            from,
            copied: false,
        });
        self.out.text.push_str(text);
    }

    fn finish(self) -> Rewritten {
        self.out
    }
}

/// A chapter's content as mdBook gave it to us, and the rewrites our passes
/// made of it since, to trace an offset of the current text back to it.
#[derive(Debug, Clone)]
struct Origin {
    content: String,
    rewrites: Vec<Vec<Piece>>,
}

impl Origin {
    fn new(content: &str) -> Self {
        Origin {
            content: content.to_string(),
            rewrites: Vec::new(),
        }
    }

    /// Records one more rewrite; returns its text.
    fn then(&mut self, rewritten: Rewritten) -> String {
        self.rewrites.push(rewritten.pieces);
        rewritten.text
    }

    /// The offset in the original content for `offset` of the current text
    /// (passed through `also`, a rewrite of the current text, first).
    fn source(&self, offset: usize, also: Option<&Rewritten>) -> usize {
        let at = also.map_or(offset, |r| source_of(&r.pieces, offset));
        let at = self
            .rewrites
            .iter()
            .rev()
            .fold(at, |at, pieces| source_of(pieces, at));
        let mut at = at.min(self.content.len());
        while !self.content.is_char_boundary(at) {
            at -= 1;
        }
        at
    }
}

/// `reason` ended with a full stop (it follows the notice's colon, and may
/// start with a symbol such as q3, so its first letter stays as it is).
fn sentence(reason: &str) -> String {
    let mut s = reason.trim().to_string();
    if !s.ends_with(['.', '!', '?']) {
        s.push('.');
    }
    s
}

/// Where byte `offset` of the chapter's current text (after `also`, a
/// rewrite of it, when given) stands in the chapter's own file:
/// `chapter `NAME` (FILE:LINE:COLUMN)`, the column counted in characters. The
/// file is read only here, when there is an error.
fn locate(
    ch: &Chapter,
    src: &Path,
    origin: &Origin,
    offset: usize,
    also: Option<&Rewritten>,
) -> String {
    let file = ch
        .source_path
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| ch.name.clone());
    let at = origin.source(offset, also);
    let original = ch
        .source_path
        .as_ref()
        .and_then(|p| std::fs::read_to_string(src.join(p)).ok());
    let (line, column) = original
        .and_then(|f| same_place(&origin.content, at, &f).map(|q| line_column(&f, q)))
        .unwrap_or_else(|| line_column(&origin.content, at));
    format!("chapter `{}` ({file}:{line}:{column})", ch.name)
}

/// The offset in `file`, a chapter as written, of byte `at` of `content`,
/// what mdBook made of it (its includes in place): the text from `at` to
/// the end of its line, found as often in `file` as in `content` before
/// `at`. `None` when that text is not in `file` (it was included).
fn same_place(content: &str, at: usize, file: &str) -> Option<usize> {
    let rest = &content[at..];
    let snippet = rest[..rest.find('\n').unwrap_or(rest.len())].trim_end();
    if snippet.is_empty() {
        return None;
    }
    let before = content
        .match_indices(snippet)
        .take_while(|&(i, _)| i < at)
        .count();
    file.match_indices(snippet).nth(before).map(|(i, _)| i)
}

/// The line and column (both from 1, the column in characters) of byte `at`.
fn line_column(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at];
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (
        before.matches('\n').count() + 1,
        before[start..].chars().count() + 1,
    )
}

/// The chapter's directives, or the first malformed one with its place.
fn directives(ch: &Chapter, src: &Path, origin: &Origin) -> Result<Vec<Found>> {
    directive::parse(&ch.content)
        .map_err(|e| anyhow!("{}: {e}", locate(ch, src, origin, e.range.start, None)))
}

/// Processes one chapter; errors name the chapter's file, line and column.
fn process_chapter(
    ch: &Chapter,
    src: &Path,
    origin: &Origin,
    results: &Value,
    figures: &BTreeMap<String, &FigureEntry>,
    labels: &Labels,
) -> Result<String> {
    let here = chapter_path(ch);
    let text = &ch.content;
    let math_spans = math::spans(text);
    let in_math = |at: usize| math_spans.iter().any(|s| s.range.contains(&at));
    let mut out = Rewriter::new(text);
    let mut last = 0;
    for d in directives(ch, src, origin)? {
        let snippet = &text[d.range.clone()];
        let replacement = render(
            &d.directive,
            src,
            results,
            figures,
            labels,
            &here,
            in_math(d.range.start),
        )
        .map_err(|e| {
            let data = placeholders::lookup(results, DATA_FILE_KEY)
                .ok()
                .and_then(Value::as_str)
                .filter(|_| matches!(d.directive, Directive::Res { .. }))
                .map(|file| format!(" (this build's Spinbot data: {file})"))
                .unwrap_or_default();
            anyhow!(
                "{}: `{}`: {e}{data}",
                locate(ch, src, origin, d.range.start, None),
                snippet
            )
        })?;
        out.copy(last..d.range.start);
        out.insert(&replacement, d.range.start);
        last = d.range.end;
    }
    out.copy(last..text.len());
    let filled = out.finish();
    let locate = |offset: usize| locate(ch, src, origin, offset, Some(&filled));
    let out = &filled.text;

    // Mathematics last, so numbers placed inside formulas are rendered too.
    let mut rendered = String::with_capacity(out.len() * 2);
    let mut last = 0;
    for span in math::spans(out) {
        let (latex, label) = math::take_label(&span.latex);
        let mathml = math::render(&latex, span.display)
            .map_err(|e| anyhow!("{}: {e}", locate(span.range.start)))?;
        let mathml = match label {
            Some(label) if span.display => {
                let (number, _) = labels.equations.get(&label).ok_or_else(|| {
                    anyhow!(
                        "{}: equation `{label}` was not numbered",
                        locate(span.range.start)
                    )
                })?;
                format!(
                    "<span class=\"equation\" id=\"eq-{label}\">{mathml}\
                     <span class=\"equation-number\">({number})</span></span>"
                )
            }
            Some(label) => bail!(
                "{}: `\\label{{{label}}}` only numbers display math ($$...$$)",
                locate(span.range.start)
            ),
            None => mathml,
        };
        rendered.push_str(&out[last..span.range.start]);
        rendered.push_str(&mathml);
        last = span.range.end;
    }
    rendered.push_str(&out[last..]);
    Ok(rendered)
}

/// Figure and equation numbers of the whole book, found before any chapter
/// is rewritten so that references may point forwards and across chapters.
#[derive(Debug, Default)]
struct Labels {
    /// Figure id → (number, chapter path).
    figures: BTreeMap<String, (usize, String)>,
    /// Equation label → (number such as `2.3`, chapter path).
    equations: BTreeMap<String, (String, String)>,
    /// Table id → (number, chapter path).
    tables: BTreeMap<String, (usize, String)>,
    /// The homework's questions in reading order: headings with an id `q-…`.
    questions: Vec<Question>,
    /// Cited keys, each once, in the order the book first cites them.
    cited: Vec<String>,
    /// The chapter holding `{{bibliography}}`, the citations' link target.
    references_chapter: Option<String>,
    /// The cited entries, numbered and formatted.
    bibliography: Bibliography,
}

/// Reads the book's BibTeX file and formats the cited entries. Without
/// citations and without a References chapter the file is not needed.
fn bibliography(src: &Path, labels: &Labels) -> Result<Bibliography> {
    if labels.cited.is_empty() && labels.references_chapter.is_none() {
        return Ok(Bibliography::default());
    }
    if labels.references_chapter.is_none() {
        bail!(
            "the book cites `{}` but no chapter has `{{{{bibliography}}}}` to list the references",
            labels.cited.join("`, `")
        );
    }
    let path = src.join(cite::BIB_FILE);
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read the bibliography {}", path.display()))?;
    Bibliography::build(&text, &path.display().to_string(), &labels.cited)
}

/// A heading that answers one homework question, e.g. `## a) … {#q-2-1-a}`.
#[derive(Debug, Clone)]
struct Question {
    /// The anchor, `q-2-1-a`.
    id: String,
    /// The heading's text without its attribute.
    title: String,
    /// The chapter it is in.
    chapter: String,
    /// Ids of the figures shown under it, up to the next question.
    figures: Vec<String>,
    /// Ids of the tables shown under it, up to the next question.
    tables: Vec<String>,
}

impl Question {
    /// `q-2-1-a` → `2.1 a`.
    fn label(&self) -> String {
        let parts: Vec<&str> = self.id.trim_start_matches("q-").split('-').collect();
        match parts.as_slice() {
            [major, minor, letter] => format!("{major}.{minor} {letter}"),
            _ => self.id.clone(),
        }
    }
}

/// `## a) What kind of problem ` → `What kind of problem` (the table names the question).
fn heading_title(heading: &str) -> String {
    let text = heading.trim_start_matches('#').trim();
    match text.split_once(") ") {
        Some((letter, rest)) if letter.len() == 1 => rest.to_string(),
        _ => text.to_string(),
    }
}

/// Questions found in a chapter's Markdown, each with the byte offset of its heading.
fn questions(content: &str, chapter: &str) -> Vec<(usize, Question)> {
    let mut found = Vec::new();
    let mut offset = 0;
    for line in content.split_inclusive('\n') {
        let trimmed = line.trim_end();
        if trimmed.starts_with('#')
            && let Some((text, attr)) = trimmed.rsplit_once("{#")
        {
            let id = attr.trim_end_matches('}').trim();
            if id.starts_with("q-") {
                found.push((
                    offset,
                    Question {
                        id: id.to_string(),
                        title: heading_title(text),
                        chapter: chapter.to_string(),
                        figures: Vec::new(),
                        tables: Vec::new(),
                    },
                ));
            }
        }
        offset += line.len();
    }
    found
}

impl Labels {
    /// Numbers figures and tables through the book and equations per chapter, in reading order.
    fn collect(book: &mut Book) -> Result<Labels> {
        let mut labels = Labels::default();
        let mut error = None;
        book.for_each_chapter_mut(|ch| {
            let path = chapter_path(ch);
            let mut qs = questions(&ch.content, &path);
            let found = match directive::parse(&ch.content) {
                Ok(found) => found,
                Err(e) => {
                    error.get_or_insert(anyhow!("chapter `{}`: {e}", ch.name));
                    return;
                }
            };
            for d in &found {
                let (id, numbers, is_figure) = match &d.directive {
                    Directive::Figure { id } => (id, &mut labels.figures, true),
                    Directive::Table { id, .. } => (id, &mut labels.tables, false),
                    _ => continue,
                };
                let n = numbers.len() + 1;
                numbers.entry(id.clone()).or_insert((n, path.clone()));
                if let Some((_, q)) = qs.iter_mut().rev().find(|(at, _)| *at < d.range.start) {
                    if is_figure {
                        q.figures.push(id.clone());
                    } else {
                        q.tables.push(id.clone());
                    }
                }
            }
            labels.questions.extend(qs.into_iter().map(|(_, q)| q));
            for d in &found {
                match &d.directive {
                    Directive::Cite { keys } => {
                        for key in keys {
                            if !labels.cited.contains(key) {
                                labels.cited.push(key.clone());
                            }
                        }
                    }
                    Directive::Bibliography if labels.references_chapter.is_none() => {
                        labels.references_chapter = Some(path.clone());
                    }
                    _ => {}
                }
            }
            let prefix = ch
                .number
                .as_ref()
                .and_then(|n| n.first())
                .map(|n| format!("{n}."))
                .unwrap_or_default();
            let mut k = 0;
            for span in math::spans(&ch.content).iter().filter(|s| s.display) {
                if let (_, Some(label)) = math::take_label(&span.latex) {
                    k += 1;
                    labels
                        .equations
                        .entry(label)
                        .or_insert((format!("{prefix}{k}"), path.clone()));
                }
            }
        });
        match error {
            Some(e) => Err(e),
            None => Ok(labels),
        }
    }
}

/// Links to chapters the book does not hold (the submission leaves the
/// chapters beyond the homework out) become their plain text, so no link
/// leads nowhere.
fn unlink_absent_chapters(markdown: &str, chapters: &BTreeSet<String>) -> String {
    use pulldown_cmark::{Event, Options, Parser, Tag};
    let mut out = String::with_capacity(markdown.len());
    let mut last = 0;
    let parser = Parser::new_ext(markdown, Options::all()).into_offset_iter();
    for (event, range) in parser {
        let Event::Start(Tag::Link { dest_url, .. }) = event else {
            continue;
        };
        let target = dest_url.split('#').next().unwrap_or("");
        let is_chapter = target.ends_with(".md") && !target.contains("://");
        if !is_chapter || chapters.contains(target) || range.start < last {
            continue;
        }
        let link = &markdown[range.clone()];
        let Some(text_end) = link.find("](") else {
            continue;
        };
        out.push_str(&markdown[last..range.start]);
        out.push_str(&link[1..text_end]);
        last = range.end;
    }
    out.push_str(&markdown[last..]);
    out
}

/// The chapter's source path as mdBook links it (`dmp.md`).
fn chapter_path(ch: &Chapter) -> String {
    ch.source_path
        .as_ref()
        .map(|p| p.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// A link target for an anchor in `chapter`, seen from chapter `here`.
fn link_to<'a>(chapter: &'a str, here: &str) -> &'a str {
    if chapter == here { "" } else { chapter }
}

/// What one directive becomes in the chapter at `here`.
fn render(
    d: &Directive,
    src: &Path,
    results: &Value,
    figures: &BTreeMap<String, &FigureEntry>,
    labels: &Labels,
    here: &str,
    in_math: bool,
) -> Result<String> {
    match d {
        Directive::Res {
            key,
            format,
            otherwise,
        } => {
            let value = placeholders::lookup(results, key)?;
            // The words are the chapter's own text, written as it is.
            if let (Value::Null, Some(words)) = (value, otherwise) {
                return Ok(words.clone());
            }
            let context = if in_math {
                Context::Math
            } else {
                Context::Prose
            };
            placeholders::render(value, *format, context)
        }
        Directive::FigRef { id } => {
            let (_, n, chapter) = figure(id, figures, labels)?;
            Ok(format!(
                "[Figure{NBSP}{n}]({}#fig-{id})",
                link_to(chapter, here)
            ))
        }
        Directive::Figure { id } => {
            let (fig, n, _) = figure(id, figures, labels)?;
            Ok(if let Some(frames) = &fig.frames {
                // An `<object>`, so the SVG's own pause button and script
                // work (an `<img>` runs no script); the strip of frames is
                // its fallback and what print shows (see theme/animation.css).
                format!(
                    "<figure id=\"fig-{id}\" class=\"report-figure animation\">\n\
                     <object class=\"animation-live\" data=\"{GENERATED}/{svg}\" type=\"image/svg+xml\" \
                     aria-label=\"{alt}\"><img src=\"{GENERATED}/{frames}\" alt=\"{alt}\"></object>\n\
                     <img class=\"animation-frames\" src=\"{GENERATED}/{frames}\" alt=\"{alt}\">\n\
                     <figcaption><strong>Figure {n}.</strong> {title} \
                     <a class=\"figure-data\" href=\"{GENERATED}/{csv}\">(data, CSV)</a></figcaption>\n\
                     </figure>\n",
                    svg = fig.svg,
                    csv = fig.csv,
                    title = fig.title,
                    alt = crate::book::escape::attribute(&fig.alt),
                )
            } else {
                format!(
                    "<figure id=\"fig-{id}\" class=\"report-figure\">\n\
                     <img src=\"{GENERATED}/{svg}\" alt=\"{alt}\">\n\
                     <figcaption><strong>Figure {n}.</strong> {title} \
                     <a class=\"figure-data\" href=\"{GENERATED}/{csv}\">(data, CSV)</a></figcaption>\n\
                     </figure>\n",
                    svg = fig.svg,
                    csv = fig.csv,
                    title = fig.title,
                    alt = crate::book::escape::attribute(&fig.alt),
                )
            })
        }
        Directive::Table { id, caption } => {
            let (n, _) = labels
                .tables
                .get(id)
                .ok_or_else(|| anyhow!("table `{id}` was not numbered"))?;
            // A caption over the table: an HTML block holding a Markdown
            // paragraph, so the caption's mathematics is rendered too.
            Ok(format!(
                "<div class=\"table-caption\" id=\"tab-{id}\">\n\n**Table {n}.** {caption}\n\n</div>\n"
            ))
        }
        Directive::TabRef { id } => {
            let (n, chapter) = labels
                .tables
                .get(id)
                .ok_or_else(|| anyhow!("table `{id}` is referenced but never shown"))?;
            Ok(format!(
                "[Table{NBSP}{n}]({}#tab-{id})",
                link_to(chapter, here)
            ))
        }
        Directive::Eq { label } => {
            let (number, chapter) = labels
                .equations
                .get(label)
                .ok_or_else(|| anyhow!("no equation is labelled `{label}`"))?;
            Ok(format!(
                "[Eq.{NBSP}({number})]({}#eq-{label})",
                link_to(chapter, here)
            ))
        }
        Directive::Questions => {
            let mut table =
                String::from("| Question | Answer | Figures and tables |\n| --- | --- | --- |\n");
            for q in &labels.questions {
                let figures = q
                    .figures
                    .iter()
                    .filter_map(|id| labels.figures.get(id).map(|f| (id, f)))
                    .map(|(id, (n, ch))| {
                        format!("[Figure{NBSP}{n}]({}#fig-{id})", link_to(ch, here))
                    });
                let tables = q
                    .tables
                    .iter()
                    .filter_map(|id| labels.tables.get(id).map(|t| (id, t)))
                    .map(|(id, (n, ch))| {
                        format!("[Table{NBSP}{n}]({}#tab-{id})", link_to(ch, here))
                    });
                let figures: Vec<String> = figures.chain(tables).collect();
                table.push_str(&format!(
                    "| {} | [{}]({}#{}) | {} |\n",
                    q.label(),
                    q.title,
                    link_to(&q.chapter, here),
                    q.id,
                    if figures.is_empty() {
                        "–".to_string()
                    } else {
                        figures.join(", ")
                    }
                ));
            }
            Ok(table)
        }
        Directive::Needs { .. } => Ok(String::new()),
        Directive::Explorer { id } => explorer(src, id),
        Directive::Cite { keys } => {
            if in_math {
                bail!("a citation cannot stand inside a formula");
            }
            let chapter = labels
                .references_chapter
                .as_deref()
                .ok_or_else(|| anyhow!("no chapter has `{{{{bibliography}}}}`"))?;
            let links: Result<Vec<String>> = keys
                .iter()
                .map(|key| {
                    let label = labels.bibliography.label(key)?;
                    // `[1]` as the text of a Markdown link.
                    let text = label.replace('[', "\\[").replace(']', "\\]");
                    Ok(format!(
                        "[{text}]({}#{})",
                        link_to(chapter, here),
                        cite::anchor(key)
                    ))
                })
                .collect();
            Ok(links?.join(", "))
        }
        Directive::Bibliography => {
            if labels.references_chapter.as_deref() != Some(here) {
                bail!("only one chapter may hold `{{{{bibliography}}}}`");
            }
            Ok(labels.bibliography.html())
        }
        // The text as written, without the escaping backslash.
        Directive::Escaped { text } => Ok(text.clone()),
        Directive::If { .. }
        | Directive::Else
        | Directive::EndIf
        | Directive::List { .. }
        | Directive::Item
        | Directive::EndList => {
            bail!("a condition is left after the conditions were applied")
        }
    }
}

/// The file under `generated/` holding the data of the explorer `id`.
pub fn explorer_data(id: &str) -> String {
    format!("{id}-explorer.json")
}

/// The explorer `id`: an empty, hidden container that `theme/explorer.js`
/// fills and shows, holding its data inline (a page opened from `file://`
/// may not fetch a file beside it). Without the script it stays hidden and
/// the static figures beside it stand for it; print hides it too
/// (`theme/explorer.css`).
fn explorer(src: &Path, id: &str) -> Result<String> {
    let path = src.join(GENERATED).join(explorer_data(id));
    let data = std::fs::read_to_string(&path)
        .with_context(|| format!("no data for the explorer `{id}` ({})", path.display()))?;
    serde_json::from_str::<Value>(&data)
        .with_context(|| format!("the data of the explorer `{id}` are not JSON"))?;
    // `</` inside a script element would end it; JSON may write `<\/`
    // instead. Nested objects close as `}}`, which reads like an unfilled
    // directive; a space between the braces is the same JSON.
    let data = data
        .replace("</", "<\\/")
        .replace("}}", "} }")
        .replace("}}", "} }");
    Ok(format!(
        "<div class=\"explorer\" id=\"explorer-{id}\" data-explorer=\"{id}\" hidden>\n\
         <script type=\"application/json\" class=\"explorer-data\">{data}</script>\n\
         </div>\n"
    ))
}

/// The computed figure `id`, its number and its chapter.
fn figure<'a>(
    id: &str,
    figures: &BTreeMap<String, &'a FigureEntry>,
    labels: &'a Labels,
) -> Result<(&'a FigureEntry, usize, &'a str)> {
    let fig = figures
        .get(id)
        .ok_or_else(|| anyhow!("no figure `{id}` was computed"))?;
    let (n, chapter) = labels
        .figures
        .get(id)
        .ok_or_else(|| anyhow!("figure `{id}` is referenced but never shown"))?;
    Ok((fig, *n, chapter))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// The results the test chapters use.
    fn results() -> Value {
        json!({"a": {"x": 0.000123, "s": "fine", "yes": true, "no": false,
                     "one": [false, true, false], "two": [true, false, true],
                     "all": [true, true, true], "none": [false, false, false]}})
    }

    /// A chapter `test.md` with `content` through every pass (its file does
    /// not exist, so places are found in its content).
    fn run(content: &str) -> Result<String> {
        run_in(Path::new("/nonexistent"), content)
    }

    /// The same for the chapter `test.md` of the book source `src`, whose
    /// file may differ from `content` (mdBook expands includes).
    fn run_in(src: &Path, content: &str) -> Result<String> {
        let mut ch = Chapter::new("Test chapter", content.to_string(), "test.md", vec![]);
        let figure = FigureEntry {
            id: "f1".into(),
            title: "A figure".into(),
            alt: "y against t: y 1 to 2.".into(),
            svg: "f1.svg".into(),
            csv: "f1.csv".into(),
            columns: vec!["t".into(), "y".into()],
            frames: None,
        };
        let figures = BTreeMap::from([("f1".to_string(), &figure)]);
        let labels = Labels {
            figures: BTreeMap::from([("f1".to_string(), (3, "test.md".to_string()))]),
            equations: BTreeMap::from([
                (
                    "pd".to_string(),
                    ("2.1".to_string(), "other.md".to_string()),
                ),
                (
                    "here".to_string(),
                    ("1.4".to_string(), "test.md".to_string()),
                ),
            ]),
            tables: BTreeMap::from([("t1".to_string(), (2, "other.md".to_string()))]),
            questions: questions("## a) First {#q-2-1-a}\n", "other.md")
                .into_iter()
                .map(|(_, mut q)| {
                    q.figures.push("f1".into());
                    q
                })
                .collect(),
            cited: vec!["book2006".to_string()],
            references_chapter: Some("references.md".to_string()),
            bibliography: Bibliography::build(
                "@book{book2006, author = {Doe, Jane}, title = {A Book}, publisher = {P}, year = {2006}}",
                "test.bib",
                &["book2006".to_string()],
            )
            .unwrap(),
        };
        let results = results();
        let origin = choose(&mut ch, src, &results)?;
        process_chapter(&ch, src, &origin, &results, &figures, &labels)
    }

    /// `text` with the whitespace its `~`s mark stripped and its conditions
    /// applied on [`results`].
    fn conditions(text: &str) -> String {
        let found = directive::parse(text).unwrap();
        let stripped = strip_whitespace(text, &found).map_or(text.to_string(), |s| s.text);
        let found = directive::parse(&stripped).unwrap();
        apply_conditions(&stripped, &found, &results(), &|at| format!("@{at}"))
            .unwrap()
            .text
    }

    #[test]
    fn an_explorer_holds_its_data_inline_and_hidden() {
        let src = std::env::temp_dir().join(format!("xtask-explorer-{}", std::process::id()));
        let generated = src.join(GENERATED);
        std::fs::create_dir_all(&generated).unwrap();
        std::fs::write(
            generated.join(explorer_data("toy")),
            r#"{"a":{"b":[1.5]},"s":"</script>"}"#,
        )
        .unwrap();
        let html = run_in(&src, "Text.\n\n{{explorer toy}}\n").unwrap();
        assert!(
            html.contains(r#"<div class="explorer" id="explorer-toy" data-explorer="toy" hidden>"#)
        );
        // Still the same JSON, but neither `}}` nor `</script>` is left in it.
        let data = html
            .split_once(r#"class="explorer-data">"#)
            .and_then(|(_, rest)| rest.split_once("</script>"))
            .map(|(data, _)| data)
            .unwrap();
        assert!(!data.contains("}}") && !data.contains("</"), "{data}");
        let value: Value = serde_json::from_str(data).unwrap();
        assert_eq!(value, json!({"a": {"b": [1.5]}, "s": "</script>"}));
        let missing = run_in(&src, "{{explorer other}}").unwrap_err();
        assert!(format!("{missing:#}").contains("no data for the explorer `other`"));
        std::fs::remove_dir_all(&src).unwrap();
    }

    #[test]
    fn fills_numbers_in_prose_and_in_math() {
        let out = run("x is {{res a.x s2}}, $x = {{res a.x s2}}$; {{res a.s}}.").unwrap();
        assert!(
            out.starts_with("x is 1.2&#8239;×&#8239;10<sup>−4</sup>, <math"),
            "{out}"
        );
        assert!(out.contains("<mn>1.2</mn>"), "{out}");
        assert!(out.ends_with("; fine."), "{out}");
    }

    #[test]
    fn unknown_placeholder_names_chapter_and_line() {
        let err = run("one\ntwo\nthree {{res a.nope}}\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("chapter `Test chapter` (test.md:3:7)"),
            "{err}"
        );
        assert!(err.contains("a.nope"), "{err}");
    }

    #[test]
    fn a_malformed_directive_names_chapter_and_line() {
        let err = run("one\ntwo {{table t1}}\n").unwrap_err().to_string();
        assert!(
            err.contains("chapter `Test chapter` (test.md:2:5)"),
            "{err}"
        );
        assert!(err.contains("table `t1` has no caption"), "{err}");
    }

    #[test]
    fn an_escaped_directive_is_shown_as_written() {
        let out = run("write \\{{res a.x}} for a result, here {{res a.x}}\n").unwrap();
        assert!(
            out.starts_with("write {{res a.x}} for a result, here "),
            "{out}"
        );
        assert!(!out.ends_with("{{res a.x}}\n"), "{out}");
    }

    #[test]
    fn figures_are_numbered_and_referenced() {
        let out = run("See {{fig f1}}.\n\n{{figure f1}}\n").unwrap();
        assert!(out.contains("See [Figure\u{a0}3](#fig-f1)."), "{out}");
        assert!(out.contains("<figure id=\"fig-f1\""), "{out}");
        assert!(out.contains("<strong>Figure 3.</strong> A figure"), "{out}");
        let err = run("{{figure nope}}").unwrap_err().to_string();
        assert!(err.contains("no figure `nope`"), "{err}");
    }

    #[test]
    fn equations_are_numbered_and_referenced_across_chapters() {
        let out = run("As {{eq pd}} says:\n\n$$ a = b \\label{here} $$\n").unwrap();
        assert!(
            out.contains("As [Eq.\u{a0}(2.1)](other.md#eq-pd) says"),
            "{out}"
        );
        assert!(
            out.contains("<span class=\"equation\" id=\"eq-here\"><math"),
            "{out}"
        );
        assert!(
            out.contains("<span class=\"equation-number\">(1.4)</span>"),
            "{out}"
        );
        let err = run("{{eq nope}}").unwrap_err().to_string();
        assert!(err.contains("no equation is labelled `nope`"), "{err}");
    }

    #[test]
    fn tables_are_numbered_captioned_and_referenced() {
        let out =
            run("See {{tab t1}}.\n\n{{table t1 Learned $x$ values.}}\n| a |\n| - |\n").unwrap();
        assert!(
            out.contains("See [Table\u{a0}2](other.md#tab-t1)."),
            "{out}"
        );
        assert!(
            out.contains(
                "<div class=\"table-caption\" id=\"tab-t1\">\n\n**Table 2.** Learned <math"
            ),
            "{out}"
        );
        assert!(out.contains("</div>\n\n| a |"), "{out}");
        let err = run("{{tab nope}}").unwrap_err().to_string();
        assert!(err.contains("table `nope`"), "{err}");
        let err = run("{{table t1}}").unwrap_err().to_string();
        assert!(err.contains("no caption"), "{err}");
    }

    #[test]
    fn questions_table_links_answers_and_figures() {
        let out = run("{{questions}}").unwrap();
        assert!(
            out.contains("| 2.1 a | [First](other.md#q-2-1-a) | [Figure\u{a0}3](#fig-f1) |"),
            "{out}"
        );
    }

    #[test]
    fn links_to_absent_chapters_become_text() {
        let chapters = BTreeSet::from(["dmp.md".to_string()]);
        let md = "See [the DMPs](dmp.md#q-2-2-c), [the pendulum](pendulum.md) and \
                  [a site](https://example.org/x.md).";
        assert_eq!(
            unlink_absent_chapters(md, &chapters),
            "See [the DMPs](dmp.md#q-2-2-c), the pendulum and [a site](https://example.org/x.md)."
        );
    }

    #[test]
    fn a_guard_replaces_its_section_by_the_reason_when_the_results_are_missing() {
        let chapter = concat!(
            "# Title\n\nIntro.\n\n{{needs a.forward}}\n\nm = {{res a.forward.m}}\n\n",
            "```rust\n# not a heading\n```\n\n### Sub\n\n{{figure f9}}\n\n",
            "# Next\n\nKept {{res a.x}}.\n"
        );
        let missing = json!({"a": {"x": 1, "forward": {"unavailable": "q3 is 0 at sample 37"}}});
        let out = apply_guards(chapter, directive::parse(chapter).unwrap(), &missing)
            .unwrap()
            .text;
        assert!(
            out.starts_with("# Title\n\nIntro.\n\n<div class=\"unavailable\">"),
            "{out}"
        );
        assert!(out.contains("q3 is 0 at sample 37&#46;</span>"), "{out}");
        assert!(
            !out.contains("{{res a.forward.m}}") && !out.contains("f9"),
            "{out}"
        );
        assert!(out.ends_with("# Next\n\nKept {{res a.x}}.\n"), "{out}");
        let present = json!({"a": {"x": 1, "forward": {"m": 2}}});
        let out = apply_guards(chapter, directive::parse(chapter).unwrap(), &present)
            .unwrap()
            .text;
        assert_eq!(out, chapter.replace("{{needs a.forward}}", ""));
        let err = apply_guards(
            "{{needs a.nope}}",
            directive::parse("{{needs a.nope}}").unwrap(),
            &present,
        )
        .unwrap_err();
        assert!(format!("{err:#}").contains("a.nope"), "{err:#}");
    }

    #[test]
    fn a_failing_placeholder_names_the_builds_data() {
        let ch = Chapter::new("C", "x {{res spinbot.r2}}".to_string(), "c.md", vec![]);
        let results = json!({"spinbot": {"r2": null, "data_file": "data/x.txt"}});
        let labels = Labels::default();
        let err = process_chapter(
            &ch,
            Path::new("/nonexistent"),
            &Origin::new(&ch.content),
            &results,
            &BTreeMap::new(),
            &labels,
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("the value is null")
                && err.contains("this build's Spinbot data: data/x.txt"),
            "{err}"
        );
    }

    #[test]
    fn a_null_result_takes_the_words_after_or_and_a_number_ignores_them() {
        let text =
            "R² {{res spinbot.r2.0 .2 or undefined}} and {{res spinbot.r2.1 .2 or not defined}}";
        let ch = Chapter::new("C", text.to_string(), "c.md", vec![]);
        let results = json!({"spinbot": {"r2": [null, 0.5]}});
        let out = process_chapter(
            &ch,
            Path::new("/nonexistent"),
            &Origin::new(&ch.content),
            &results,
            &BTreeMap::new(),
            &Labels::default(),
        )
        .unwrap();
        assert_eq!(out, "R² undefined and 0.50");
    }

    #[test]
    fn a_placeholder_below_a_missing_result_gives_the_reason() {
        let results = json!({"a": {"forward": {"unavailable": "q3 is 0"}}});
        let err = placeholders::lookup(&results, "a.forward.fit.m1")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("`a.forward` could not be computed for this build: q3 is 0"),
            "{err}"
        );
    }

    #[test]
    fn citations_link_to_their_entry_and_unknown_keys_name_chapter_and_line() {
        let out = run("As shown {{cite book2006}}.").unwrap();
        assert_eq!(out, r"As shown [\[1\]](references.md#ref-book2006).");
        let out = run("{{cite book2006, book2006}}").unwrap();
        assert_eq!(
            out,
            r"[\[1\]](references.md#ref-book2006), [\[1\]](references.md#ref-book2006)"
        );
        let err = run("one\ntwo {{cite nope}}\n").unwrap_err().to_string();
        assert!(
            err.contains("chapter `Test chapter` (test.md:2:5)"),
            "{err}"
        );
        assert!(err.contains("has no entry `nope`"), "{err}");
        let err = run("{{bibliography}}").unwrap_err().to_string();
        assert!(err.contains("only one chapter"), "{err}");
    }

    #[test]
    fn bad_latex_names_chapter_and_line() {
        let err = run("a\n\n$$\n\\frac{1}\n$$\n").unwrap_err().to_string();
        assert!(err.contains("(test.md:3:1)"), "{err}");
        let err = run("a\n\nb {{res a.x}} and $\\frac{1}$\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("(test.md:3:19)"), "{err}");
    }

    #[test]
    fn a_condition_keeps_the_branch_its_boolean_chooses() {
        assert_eq!(
            conditions("A {{#if a.yes}}kept{{else}}dropped{{/if}}, {{#if a.no}}x{{else}}y{{/if}}."),
            "A kept, y."
        );
        assert_eq!(
            conditions("{{#if not a.no}}n{{/if}}{{#if not a.yes}}m{{/if}}{{#if a.no}}o{{/if}}."),
            "n."
        );
    }

    #[test]
    fn a_list_keeps_its_flagged_items_joined_as_prose() {
        let list = |key: &str| {
            conditions(&format!(
                "on {{{{#list a.{key}}}}}A{{{{item}}}}B{{{{item}}}}C{{{{/list}}}}."
            ))
        };
        assert_eq!(list("one"), "on B.");
        assert_eq!(list("two"), "on A and C.");
        assert_eq!(list("all"), "on A, B and C.");
        assert_eq!(list("none"), "on .");
        // Items hold directives, and a list inside a branch not taken is not read.
        assert_eq!(
            conditions("{{#if a.no}}{{#list a.nothing}}X{{/list}}{{else}}y{{/if}}"),
            "y"
        );
        assert_eq!(
            conditions("{{#list a.two}}{{#if a.yes}}A{{/if}}{{item}}B{{item}}C{{/list}}"),
            "A and C"
        );
    }

    #[test]
    fn a_list_with_other_than_one_item_per_entry_is_an_error() {
        let err = |text: &str| {
            let found = directive::parse(text).unwrap();
            apply_conditions(text, &found, &results(), &|at| format!("@{at}"))
                .unwrap_err()
                .to_string()
        };
        assert!(err("{{#list a.one}}A{{item}}B{{/list}}").contains("3 entries but 2 items"));
        assert!(
            err("{{#list a.one}}A{{item}}B{{item}}C{{item}}D{{/list}}")
                .contains("fewer than its items")
        );
        assert!(err("{{#list a.x}}A{{/list}}").contains("a list of `true` and `false`"));
    }

    #[test]
    fn conditions_nest() {
        let text = concat!(
            "{{#if a.yes}}1{{#if a.no}}2{{else}}3{{#if a.yes}}4{{/if}}{{/if}}5",
            "{{else}}6{{#if a.yes}}7{{/if}}{{/if}}"
        );
        assert_eq!(conditions(text), "1345");
        assert_eq!(conditions(&text.replace("if a.yes}}1", "if a.no}}1")), "67");
    }

    #[test]
    fn a_condition_alone_on_its_line_takes_the_line_so_blocks_stay_as_written() {
        let text = concat!(
            "Intro.\n\n{{#if a.yes}}\nPara A.\n\n$$\nx = 1\n$$\n",
            "  {{else}}  \nPara B.\n{{/if}}\n\nAfter.\n"
        );
        assert_eq!(
            conditions(text),
            "Intro.\n\nPara A.\n\n$$\nx = 1\n$$\n\nAfter.\n"
        );
        assert_eq!(
            conditions(&text.replace("a.yes", "not a.yes")),
            "Intro.\n\nPara B.\n\nAfter.\n"
        );
        // A list stays tight; CR LF line ends go with their line.
        let list = "- one\r\n{{#if a.no}}\r\n- two\r\n{{else}}\r\n- 2\r\n{{/if}}\r\n- three\r\n";
        assert_eq!(conditions(list), "- one\r\n- 2\r\n- three\r\n");
        // Within a line the branch is the text between the directives.
        assert_eq!(conditions("a {{#if a.yes}}\nb\n{{/if}} c"), "a \nb\n c");
    }

    #[test]
    fn a_branch_not_taken_is_not_resolved_but_must_parse() {
        let out = run(concat!(
            "{{#if a.no}}{{res a.missing}} {{#if a.missing}}x{{/if}} {{fig nope}}",
            "{{else}}ok {{res a.s}}{{/if}}"
        ))
        .unwrap();
        assert_eq!(out, "ok fine");
        let err = run("one\n{{#if a.yes}}{{else}}\ntwo {{table t1}}\n{{/if}}\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("(test.md:3:5)") && err.contains("no caption"),
            "{err}"
        );
        let err = run("{{#if a.no}}\n{{else}}\n{{#if a.missing}}{{/if}}{{/if}}\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("(test.md:3:1)") && err.contains("no value `a.missing`"),
            "{err}"
        );
    }

    #[test]
    fn an_unknown_or_non_boolean_condition_names_its_place_key_and_value() {
        let err = run("one\ntwo {{#if a.nope}}x{{/if}}\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("chapter `Test chapter` (test.md:2:5): `{{#if a.nope}}`")
                && err.contains("no value `a.nope`"),
            "{err}"
        );
        let err = run("é {{#if not a.s}}x{{/if}}").unwrap_err().to_string();
        assert!(
            err.contains("(test.md:1:3)") && err.contains("`a.s` is the text \"fine\""),
            "{err}"
        );
        let err = run("{{#if a.x}}x{{/if}}").unwrap_err().to_string();
        assert!(err.contains("`a.x` is the number 0.000123"), "{err}");
    }

    #[test]
    fn unbalanced_conditions_name_their_place() {
        for (text, place, problem) in [
            ("one\n\n{{/if}}\n", "(test.md:3:1)", "closes no"),
            ("one\n  {{else}}\n", "(test.md:2:3)", "outside any"),
            (
                "{{#if a.yes}}\n{{#if a.no}}\n{{/if}}",
                "(test.md:1:1)",
                "not closed",
            ),
            (
                "{{#if a.yes}}{{else}}\nx {{else}}{{/if}}",
                "(test.md:2:3)",
                "a second `{{else}}`",
            ),
        ] {
            let err = run(text).unwrap_err().to_string();
            assert!(
                err.contains(place) && err.contains(problem),
                "{text}: {err}"
            );
        }
    }

    #[test]
    fn escaped_conditions_are_shown_as_written() {
        let out = run(r"write \{{#if a.nope}} … \{{else}} … \{{/if}} for wording").unwrap();
        assert_eq!(out, "write {{#if a.nope}} … {{else}} … {{/if}} for wording");
        // mdBook takes the backslash off `\{{#if`: the chapter's file says
        // which to put back.
        let source = r"a \{{#if x}} b {{#if y}} c \{{#if z}}";
        let content = "a {{#if x}} b {{#if y}} c \\{{#if z}}";
        let restored = restore_escapes(content, source).unwrap().unwrap();
        assert_eq!(restored.text, r"a \{{#if x}} b {{#if y}} c \{{#if z}}");
        assert_eq!(restored.pieces.len(), 3);
        assert!(restore_escapes(content, "a {{#if x}}").unwrap().is_none());
        let err = restore_escapes("{{#if x}} {{#if y}}", r"\{{#if x}} {{#include f}}")
            .unwrap_err()
            .to_string();
        assert!(err.contains("cannot be told apart"), "{err}");
    }

    #[test]
    fn places_after_removed_branches_are_those_of_the_chapter_as_written() {
        // The content holds the same placeholder in a removed branch, so
        // only tracing the place back gives its line.
        let text = "{{#if a.no}}\nx {{res a.nope}}\nmore\n{{/if}}\nline5 {{res a.nope}}\n";
        let err = run(text).unwrap_err().to_string();
        assert!(err.contains("(test.md:5:7)"), "{err}");
        let text = "{{#if a.no}}\n$$\n\\frac{1}\n$$\n{{/if}}\n\nok\n\n$$\n\\frac{1}\n$$\n";
        let err = run(text).unwrap_err().to_string();
        assert!(err.contains("(test.md:9:1)"), "{err}");
        // With the file: mdBook's includes do not shift the place.
        let content = "inc1\ninc2\nx {{res k}}\ny {{res k}}\n";
        let file = "{{#include f}}\nx {{res k}}\ny {{res k}}\n";
        let at = content.rfind("{{res").unwrap();
        let q = same_place(content, at, file).unwrap();
        assert_eq!(line_column(file, q), (3, 3));
        assert_eq!(same_place(content, 0, file), None);
    }

    #[test]
    fn bad_latex_is_located_in_the_chapters_own_file() {
        let src = std::env::temp_dir().join(format!("xtask-locate-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&src);
        std::fs::create_dir_all(&src).unwrap();
        // mdBook hands the chapter over with its include expanded.
        let file = "one\n\n{{#include part.md}}\n\nText {{res a.s}}.\n\n$$\nx = \\frac{1}\n$$\n";
        std::fs::write(src.join("test.md"), file).unwrap();
        let content = file.replace("{{#include part.md}}", "two\nthree\nfour");
        let err = run_in(&src, &content).unwrap_err().to_string();
        assert!(
            err.contains("chapter `Test chapter` (test.md:7:1)"),
            "{err}"
        );
        // Inline, after a filled directive on its line: columns count characters.
        let file = "Tëxt {{res a.s}} and $\\frac{1}$.\n";
        std::fs::write(src.join("test.md"), file).unwrap();
        let err = run_in(&src, file).unwrap_err().to_string();
        assert!(err.contains("(test.md:1:22)"), "{err}");
        std::fs::remove_dir_all(&src).unwrap();
    }

    #[test]
    fn bad_latex_after_multibyte_text_is_an_error_not_a_panic() {
        // The filled directive is shorter than itself, so the formula
        // stands 7 bytes earlier in the output: inside an `é` of the input.
        let err = run("{{res a.s}} éééééééééé\n\n$$\\frac{1}$$\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("(test.md:3:1)"), "{err}");
    }

    #[test]
    fn each_tilde_strips_its_side_whichever_branch_is_kept() {
        for (text, yes, no) in [
            ("A\n{{~#if a.yes}} b{{/if}}.", "A b.", "A."),
            ("A {{#if a.yes~}}\n  b{{/if}}.", "A b.", "A ."),
            ("A {{#if a.yes}}b\n{{~/if}}.", "A b.", "A ."),
            ("A {{#if a.yes}}b {{~/if~}}\n.", "A b.", "A ."),
            ("A {{#if a.yes}}b {{~else~}}\n  c{{/if}}.", "A b.", "A c."),
            ("A {{#if a.yes}}b {{~ else ~}}\n  c{{/if}}.", "A b.", "A c."),
            (
                "A\n  {{~#if not a.yes~}}\n  c{{else}}b{{/if}}.",
                "Ab.",
                "Ac.",
            ),
        ] {
            assert_eq!(conditions(text), yes, "{text:?}");
            let other = text.replace("a.yes", "a.no");
            assert_eq!(conditions(&other), no, "{other:?}");
        }
        // The whitespace between a directive and text outside any branch
        // goes too, and so does a branch's, kept or not.
        assert_eq!(conditions("a\n{{~#if a.no}}x\n{{~/if}}\nb"), "a\nb");
        assert_eq!(
            conditions("a {{#if a.no}}x{{else}}y\n  {{~/if}} b"),
            "a y b"
        );
    }

    #[test]
    fn stripped_conditions_nest_one_clause_a_line() {
        let text = concat!(
            "The fit {{#if a.yes~}}\n",
            "  follows the data\n",
            "  {{~#if a.no}} closely\n",
            "  {{~else}} roughly\n",
            "    {{~#if a.yes}}, with a bias\n",
            "    {{~/if}}\n",
            "  {{~/if}}\n",
            "{{~else~}}\n",
            "  misses the data\n",
            "{{~/if}}.\n",
            "\n",
            "Next paragraph.\n"
        );
        assert_eq!(
            conditions(text),
            "The fit follows the data roughly, with a bias.\n\nNext paragraph.\n"
        );
        assert_eq!(
            conditions(&text.replacen("a.yes", "a.no", 1)),
            "The fit misses the data.\n\nNext paragraph.\n"
        );
        // The same as the one line it stands for.
        let line = concat!(
            "The fit {{#if a.yes}}follows the data{{#if a.no}} closely{{else}} roughly",
            "{{#if a.yes}}, with a bias{{/if}}{{/if}}{{else}}misses the data{{/if}}.\n",
            "\n",
            "Next paragraph.\n"
        );
        assert_eq!(conditions(text), conditions(line));
    }

    #[test]
    fn a_condition_alone_on_its_line_after_stripping_takes_its_line() {
        // `{{#if}}` is alone on its line; `{{~/if}}` joins `Para.`.
        assert_eq!(
            conditions("Intro.\n\n{{#if a.yes}}\nPara.\n{{~/if}}\n\nAfter.\n"),
            "Intro.\n\nPara.\n\nAfter.\n"
        );
        // Stripped, `{{#if}}` no longer is alone on its line.
        assert_eq!(conditions("x\n  {{~#if a.yes}}\ny\n{{/if}}\n"), "x\ny\n");
        assert_eq!(conditions("x\n{{#if a.yes~}}\n  y\n{{/if}}\n"), "x\ny\n");
    }

    #[test]
    fn places_after_and_inside_stripped_blocks_are_those_of_the_chapter_as_written() {
        let block = concat!(
            "one\n",
            "{{#if a.yes~}}\n",
            "  two\n",
            "  {{~#if a.no}} x {{res a.nope}}\n",
            "  {{~else}} y\n",
            "  {{~/if}}\n",
            "{{~/if}}.\n",
        );
        let err = run(&format!("{block}three {{{{res a.nope}}}}\n"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("(test.md:8:7)") && err.contains("a.nope"),
            "{err}"
        );
        let err = run(&format!("{block}\n$$\n\\frac{{1}}\n$$\n"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("(test.md:9:1)"), "{err}");
        let err = run(&block.replace("{{~else}} y", "{{~else}} y {{res a.nope}}"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("(test.md:5:15)"), "{err}");
        let err = run(&block.replace("{{~#if a.no}}", "{{~#if a.nope}}"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("(test.md:4:3): `{{~#if a.nope}}`") && err.contains("no value `a.nope`"),
            "{err}"
        );
        let err = run(&format!("{block}four {{{{~res a.x}}}}\n"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("(test.md:8:6)") && err.contains("takes no `~`"),
            "{err}"
        );
    }

    #[test]
    fn escaped_conditions_with_tildes_are_shown_as_written() {
        let out =
            run("write \\{{~#if a.nope~}} …\n\\{{~/if}} as is\n{{~#if a.yes}}!{{/if}}").unwrap();
        assert_eq!(out, "write {{~#if a.nope~}} …\n{{~/if}} as is!");
    }
}

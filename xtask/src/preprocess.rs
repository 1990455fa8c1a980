//! The book's preprocessor: results into prose, figures into pages, LaTeX into MathML.
//!
//! It runs after mdBook's `links` preprocessor (so included files are already
//! in place). First it replaces every part of a chapter guarded by
//! `{{needs KEY}}` whose results could not be computed by a notice giving
//! the reason (see [`apply_guards`]). Then it does three things to every chapter: fills `{{res ...}}`
//! placeholders from `results.json`, turns `{{figure ID}}` into a numbered
//! figure and `{{fig ID}}` into a "Figure N" link, numbers display equations
//! that carry `\label{NAME}` (referenced as `{{eq NAME}}`), turns `{{cite KEY}}`
//! into a numbered link to the References chapter, which `{{bibliography}}`
//! fills (see `cite`), and renders `$...$` and `$$...$$` to MathML. `cargo xtask report` registers it in-process; the
//! mdBook CLI (`mdbook serve book`) runs the same code as
//! `cargo xtask mdbook-preprocessor`, declared in `book/book.toml`.

use crate::cite::{self, Bibliography};
use crate::directive::{self, Directive, Found};
use crate::math;
use crate::outputs::{FigureEntry, Results};
use crate::placeholders::{self, Context};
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

/// Our preprocessor, holding the results when run in-process.
pub struct ReportPreprocessor {
    results: Option<Results>,
}

impl ReportPreprocessor {
    /// With results computed in this process.
    pub fn with_results(results: Results) -> Self {
        ReportPreprocessor {
            results: Some(results),
        }
    }

    /// Reading `src/generated/results.json` of the book when run.
    pub fn from_disk() -> Self {
        ReportPreprocessor { results: None }
    }
}

impl Preprocessor for ReportPreprocessor {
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
        book.for_each_chapter_mut(|ch| {
            if error.is_some() {
                return;
            }
            // Every directive is checked before any is used, so a malformed
            // one is reported with its line whatever pass would meet it.
            let found = match directives(ch, &src) {
                Ok(found) => found,
                Err(e) => {
                    error = Some(e);
                    return;
                }
            };
            match apply_guards(&ch.content, found, results) {
                Ok(content) => ch.content = content,
                Err(e) => error = Some(e.context(format!("chapter `{}`", ch.name))),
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
        book.for_each_chapter_mut(|ch| copies.push(ch.clone()));
        let mut contents = crate::parallel::map(
            &copies,
            |ch| ch.content.len(),
            |ch| {
                process_chapter(ch, &src, results, &figures, &labels)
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
fn apply_guards(content: &str, found: Vec<Found>, results: &Value) -> Result<String> {
    use pulldown_cmark::{Event, Parser, Tag};
    let headings: Vec<(usize, usize)> = Parser::new(content)
        .into_offset_iter()
        .filter_map(|(event, range)| match event {
            Event::Start(Tag::Heading { level, .. }) => Some((range.start, level as usize)),
            _ => None,
        })
        .collect();
    let mut out = String::with_capacity(content.len());
    let mut last = 0;
    for Found { range, directive } in found {
        let Directive::Needs { key } = directive else {
            continue;
        };
        if range.start < last {
            continue;
        }
        let reason = placeholders::unavailable_reason(results, &key)
            .with_context(|| format!("`{{{{needs {key}}}}}`"))?;
        out.push_str(&content[last..range.start]);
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
                out.push_str(&format!(
                    "<div class=\"unavailable\">\n\n**{UNAVAILABLE_NOTICE}** {}\n\n</div>\n\n",
                    crate::escape::text(&sentence(&reason))
                ));
                last = end;
            }
        }
    }
    out.push_str(&content[last..]);
    Ok(out)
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

/// Where the text at `range` of the chapter's content stands: the chapter,
/// and the line and column in the chapter's own file, which mdBook's
/// includes and the guards had changed into the content. The file is read
/// only here, when there is an error. Text that is not in the file (it came
/// from an included one) is placed by its line and column in the content.
fn locate(ch: &Chapter, src: &Path, range: Range<usize>) -> String {
    let file = ch
        .source_path
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| ch.name.clone());
    let original = ch
        .source_path
        .as_ref()
        .and_then(|p| std::fs::read_to_string(src.join(p)).ok())
        .unwrap_or_default();
    let (line, column) = source_position(&original, &ch.content, range.clone())
        .unwrap_or_else(|| line_and_column(&ch.content, range.start));
    format!("chapter `{}` ({file}:{line}:{column})", ch.name)
}

/// The line and column in `original` of the text at `range` of `content`:
/// of its occurrence whose surroundings agree longest with those in the
/// content (the text next to it that no include or guard changed). `None`
/// when `original` does not hold it.
fn source_position(original: &str, content: &str, range: Range<usize>) -> Option<(usize, usize)> {
    let snippet = content.get(range.clone()).filter(|s| !s.is_empty())?;
    let (before, after) = (
        &content.as_bytes()[..range.start],
        &content.as_bytes()[range.end..],
    );
    let agreement = |at: usize| {
        let left = original.as_bytes()[..at]
            .iter()
            .rev()
            .zip(before.iter().rev())
            .take_while(|(a, b)| a == b)
            .count();
        let right = original.as_bytes()[at + snippet.len()..]
            .iter()
            .zip(after)
            .take_while(|(a, b)| a == b)
            .count();
        left + right
    };
    let at = original
        .match_indices(snippet)
        .map(|(at, _)| at)
        .min_by_key(|&at| std::cmp::Reverse(agreement(at)))?;
    Some(line_and_column(original, at))
}

/// The line and column of byte `at` of `text`, both from 1; the column
/// counts characters, as editors do.
fn line_and_column(text: &str, at: usize) -> (usize, usize) {
    let mut at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    (
        text[..at].matches('\n').count() + 1,
        text[line_start..at].chars().count() + 1,
    )
}

/// The range of a chapter's text that `range` of its rewritten text was
/// made from. `filled` pairs, in order, each range of the rewritten text
/// that a directive filled with the directive's range in the chapter's; a
/// bound inside a filled range moves out to the directive's bound.
fn source_range(range: Range<usize>, filled: &[(Range<usize>, Range<usize>)]) -> Range<usize> {
    let start = match filled
        .iter()
        .rev()
        .find(|(out, _)| out.start <= range.start)
    {
        Some((out, text)) if range.start < out.end => text.start,
        Some((out, text)) => text.end + (range.start - out.end),
        None => range.start,
    };
    let end = match filled.iter().rev().find(|(out, _)| out.start < range.end) {
        Some((out, text)) if range.end <= out.end => text.end,
        Some((out, text)) => text.end + (range.end - out.end),
        None => range.end,
    };
    start..end.max(start)
}

/// The chapter's directives, or the first malformed one with its line.
fn directives(ch: &Chapter, src: &Path) -> Result<Vec<Found>> {
    directive::parse(&ch.content).map_err(|e| anyhow!("{}: {e}", locate(ch, src, e.range.clone())))
}

/// Processes one chapter; errors name the chapter's file and line.
fn process_chapter(
    ch: &Chapter,
    src: &Path,
    results: &Value,
    figures: &BTreeMap<String, &FigureEntry>,
    labels: &Labels,
) -> Result<String> {
    let here = chapter_path(ch);
    let locate = |range: Range<usize>| locate(ch, src, range);

    let text = &ch.content;
    let math_spans = math::spans(text);
    let in_math = |at: usize| math_spans.iter().any(|s| s.range.contains(&at));
    let mut out = String::with_capacity(text.len());
    let mut last = 0;
    // Where each filled directive stands in `out` and in `text`, so that an
    // error in a formula names its place in the chapter.
    let mut filled = Vec::new();
    for d in directives(ch, src)? {
        let snippet = &text[d.range.clone()];
        let replacement = render(
            &d.directive,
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
            anyhow!("{}: `{snippet}`: {e}{data}", locate(d.range.clone()))
        })?;
        out.push_str(&text[last..d.range.start]);
        let start = out.len();
        out.push_str(&replacement);
        filled.push((start..out.len(), d.range.clone()));
        last = d.range.end;
    }
    out.push_str(&text[last..]);

    // Mathematics last, so numbers placed inside formulas are rendered too.
    let mut rendered = String::with_capacity(out.len() * 2);
    let mut last = 0;
    for span in math::spans(&out) {
        let (latex, label) = math::take_label(&span.latex);
        let written = source_range(span.range.clone(), &filled);
        let mathml = math::render(&latex, span.display)
            .map_err(|e| anyhow!("{}: {e}", locate(written.clone())))?;
        let mathml = match label {
            Some(label) if span.display => {
                let (number, _) = labels.equations.get(&label).ok_or_else(|| {
                    anyhow!(
                        "{}: equation `{label}` was not numbered",
                        locate(written.clone())
                    )
                })?;
                format!(
                    "<span class=\"equation\" id=\"eq-{label}\">{mathml}\
                     <span class=\"equation-number\">({number})</span></span>"
                )
            }
            Some(label) => bail!(
                "{}: `\\label{{{label}}}` only numbers display math ($$...$$)",
                locate(written)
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
    results: &Value,
    figures: &BTreeMap<String, &FigureEntry>,
    labels: &Labels,
    here: &str,
    in_math: bool,
) -> Result<String> {
    match d {
        Directive::Res { key, format } => {
            let value = placeholders::lookup(results, key)?;
            let context = if in_math {
                Context::Math
            } else {
                Context::Prose
            };
            placeholders::render(value, *format, context)
        }
        Directive::FigRef { id } => {
            let (_, n, chapter) = figure(id, figures, labels)?;
            Ok(format!("[Figure {n}]({}#fig-{id})", link_to(chapter, here)))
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
                     aria-label=\"{title}\"><img src=\"{GENERATED}/{frames}\" alt=\"{title}\"></object>\n\
                     <img class=\"animation-frames\" src=\"{GENERATED}/{frames}\" alt=\"{title}\">\n\
                     <figcaption><strong>Figure {n}.</strong> {title} \
                     <a class=\"figure-data\" href=\"{GENERATED}/{csv}\">(data, CSV)</a></figcaption>\n\
                     </figure>\n",
                    svg = fig.svg,
                    csv = fig.csv,
                    title = fig.title,
                )
            } else {
                format!(
                    "<figure id=\"fig-{id}\" class=\"report-figure\">\n\
                     <img src=\"{GENERATED}/{svg}\" alt=\"{title}\">\n\
                     <figcaption><strong>Figure {n}.</strong> {title} \
                     <a class=\"figure-data\" href=\"{GENERATED}/{csv}\">(data, CSV)</a></figcaption>\n\
                     </figure>\n",
                    svg = fig.svg,
                    csv = fig.csv,
                    title = fig.title,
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
            Ok(format!("[Table {n}]({}#tab-{id})", link_to(chapter, here)))
        }
        Directive::Eq { label } => {
            let (number, chapter) = labels
                .equations
                .get(label)
                .ok_or_else(|| anyhow!("no equation is labelled `{label}`"))?;
            Ok(format!(
                "[Eq. ({number})]({}#eq-{label})",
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
                    .map(|(id, (n, ch))| format!("[Figure {n}]({}#fig-{id})", link_to(ch, here)));
                let tables = q
                    .tables
                    .iter()
                    .filter_map(|id| labels.tables.get(id).map(|t| (id, t)))
                    .map(|(id, (n, ch))| format!("[Table {n}]({}#tab-{id})", link_to(ch, here)));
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
    }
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

    fn run(content: &str) -> Result<String> {
        run_in(Path::new("/nonexistent"), content)
    }

    /// Processes `content` as the chapter `test.md` of the book source `src`.
    fn run_in(src: &Path, content: &str) -> Result<String> {
        let ch = Chapter::new("Test chapter", content.to_string(), "test.md", vec![]);
        let figure = FigureEntry {
            id: "f1".into(),
            title: "A figure".into(),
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
        let results = json!({"a": {"x": 0.000123, "s": "fine"}});
        process_chapter(&ch, src, &results, &figures, &labels)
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
        assert!(out.contains("See [Figure 3](#fig-f1)."), "{out}");
        assert!(out.contains("<figure id=\"fig-f1\""), "{out}");
        assert!(out.contains("<strong>Figure 3.</strong> A figure"), "{out}");
        let err = run("{{figure nope}}").unwrap_err().to_string();
        assert!(err.contains("no figure `nope`"), "{err}");
    }

    #[test]
    fn equations_are_numbered_and_referenced_across_chapters() {
        let out = run("As {{eq pd}} says:\n\n$$ a = b \\label{here} $$\n").unwrap();
        assert!(out.contains("As [Eq. (2.1)](other.md#eq-pd) says"), "{out}");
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
        assert!(out.contains("See [Table 2](other.md#tab-t1)."), "{out}");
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
            out.contains("| 2.1 a | [First](other.md#q-2-1-a) | [Figure 3](#fig-f1) |"),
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
        let out = apply_guards(chapter, directive::parse(chapter).unwrap(), &missing).unwrap();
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
        let out = apply_guards(chapter, directive::parse(chapter).unwrap(), &present).unwrap();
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
    fn bad_latex_names_chapter_line_and_column() {
        let err = run("a\n\n$$\n\\frac{1}\n$$\n").unwrap_err().to_string();
        assert!(
            err.contains("chapter `Test chapter` (test.md:3:1)"),
            "{err}"
        );
        assert!(err.contains(r"cannot render `\frac{1}`"), "{err}");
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
    fn a_snippet_is_found_where_its_surroundings_match() {
        // A guard took the first `{{res a.x}}` out of the content.
        let original = "a {{res a.x}}\nkept\nb {{res a.x}} c\n";
        let content = "notice\nkept\nb {{res a.x}} c\n";
        let at = content.find("{{").unwrap();
        assert_eq!(
            source_position(original, content, at..at + 11),
            Some((3, 3))
        );
        assert_eq!(source_position(original, "x {{res a.y}}", 2..13), None);
    }
}

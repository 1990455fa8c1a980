//! The book's preprocessor: results into prose, figures into pages, LaTeX into MathML.
//!
//! It runs after mdBook's `links` preprocessor (so included files are already
//! in place) and does three things to every chapter: fills `{{res ...}}`
//! placeholders from `results.json`, turns `{{figure ID}}` into a numbered
//! figure and `{{fig ID}}` into a "Figure N" link, numbers display equations
//! that carry `\label{NAME}` (referenced as `{{eq NAME}}`), turns `{{cite KEY}}`
//! into a numbered link to the References chapter, which `{{bibliography}}`
//! fills (see `cite`), and renders `$...$` and `$$...$$` to MathML. `cargo xtask report` registers it in-process; the
//! mdBook CLI (`mdbook serve book`) runs the same code as
//! `cargo xtask mdbook-preprocessor`, declared in `book/book.toml`.

use crate::cite::{self, Bibliography};
use crate::math;
use crate::placeholders::{self, Context, Directive, Format};
use anyhow::{Context as _, Result, anyhow, bail};
use mdbook_preprocessor::book::{Book, Chapter};
use mdbook_preprocessor::{Preprocessor, PreprocessorContext};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// The preprocessor's name in `book.toml` (`[preprocessor.report]`).
pub const NAME: &str = "report";

/// Where the generated files live, relative to the book's `src`.
pub const GENERATED: &str = "generated";

/// Our preprocessor, holding the results when run in-process.
pub struct ReportPreprocessor {
    results: Option<Value>,
}

impl ReportPreprocessor {
    /// With results computed in this process.
    pub fn with_results(results: Value) -> Self {
        ReportPreprocessor {
            results: Some(results),
        }
    }

    /// Reading `src/generated/results.json` of the book when run.
    pub fn from_disk() -> Self {
        ReportPreprocessor { results: None }
    }
}

/// A figure as listed in `results.json` `figures`.
#[derive(Debug, Clone, serde::Deserialize)]
struct FigureEntry {
    id: String,
    title: String,
    svg: String,
    csv: String,
    /// For an animation: the strip of still frames print shows instead.
    #[serde(default)]
    frames: Option<String>,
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
        let results = match &self.results {
            Some(r) => r,
            None => {
                let path = src.join(GENERATED).join("results.json");
                let text = std::fs::read_to_string(&path).with_context(|| {
                    format!(
                        "cannot read {} (run `cargo xtask report` first)",
                        path.display()
                    )
                })?;
                loaded = serde_json::from_str::<Value>(&text)
                    .with_context(|| format!("{} is not valid JSON", path.display()))?;
                &loaded
            }
        };
        let figures: Vec<FigureEntry> = match results.get("figures") {
            Some(f) => serde_json::from_value(f.clone()).context("results.json `figures`")?,
            None => Vec::new(),
        };
        let figures: BTreeMap<String, FigureEntry> =
            figures.into_iter().map(|f| (f.id.clone(), f)).collect();

        let mut labels = Labels::collect(&mut book);
        labels.bibliography = bibliography(&src, &labels)?;

        let mut error = None;
        book.for_each_chapter_mut(|ch| {
            if error.is_some() {
                return;
            }
            match process_chapter(ch, &src, results, &figures, &labels) {
                Ok(content) => ch.content = content,
                Err(e) => error = Some(e),
            }
        });
        match error {
            Some(e) => Err(e),
            None => Ok(book),
        }
    }
}

/// Processes one chapter; errors name the chapter's file and line.
fn process_chapter(
    ch: &Chapter,
    src: &Path,
    results: &Value,
    figures: &BTreeMap<String, FigureEntry>,
    labels: &Labels,
) -> Result<String> {
    let here = chapter_path(ch);
    let file = ch
        .source_path
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| ch.name.clone());
    // Errors name the line in the chapter's own file (before mdBook's
    // includes shifted it); the file is read only when there is an error.
    let locate = |snippet: &str, offset: usize| -> String {
        let original = ch
            .source_path
            .as_ref()
            .and_then(|p| std::fs::read_to_string(src.join(p)).ok())
            .unwrap_or_default();
        let line = original
            .lines()
            .position(|l| l.contains(snippet))
            .map(|i| i + 1)
            .unwrap_or_else(|| ch.content[..offset].lines().count().max(1));
        format!("chapter `{}` ({}:{})", ch.name, file, line)
    };

    let text = &ch.content;
    let math_spans = math::spans(text);
    let in_math = |at: usize| math_spans.iter().any(|s| s.range.contains(&at));
    let mut out = String::with_capacity(text.len());
    let mut last = 0;
    for d in placeholders::directives(text) {
        let snippet = &text[d.range.clone()];
        let replacement = directive(&d, results, figures, labels, &here, in_math(d.range.start))
            .map_err(|e| anyhow!("{}: `{}`: {e}", locate(snippet, d.range.start), snippet))?;
        out.push_str(&text[last..d.range.start]);
        out.push_str(&replacement);
        last = d.range.end;
    }
    out.push_str(&text[last..]);

    // Mathematics last, so numbers placed inside formulas are rendered too.
    let mut rendered = String::with_capacity(out.len() * 2);
    let mut last = 0;
    for span in math::spans(&out) {
        let (latex, label) = math::take_label(&span.latex);
        let mathml = math::render(&latex, span.display).map_err(|e| {
            let first = span.latex.lines().next().unwrap_or("").trim();
            anyhow!("{}: {e}", locate(first, span.range.start.min(text.len())))
        })?;
        let mathml = match label {
            Some(label) if span.display => {
                let (number, _) = labels.equations.get(&label).ok_or_else(|| {
                    anyhow!("{}: equation `{label}` was not numbered", locate(&label, 0))
                })?;
                format!(
                    "<span class=\"equation\" id=\"eq-{label}\">{mathml}\
                     <span class=\"equation-number\">({number})</span></span>"
                )
            }
            Some(label) => bail!(
                "{}: `\\label{{{label}}}` only numbers display math ($$...$$)",
                locate(&label, 0)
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
                    },
                ));
            }
        }
        offset += line.len();
    }
    found
}

impl Labels {
    /// Numbers figures through the book and equations per chapter, in reading order.
    fn collect(book: &mut Book) -> Labels {
        let mut labels = Labels::default();
        book.for_each_chapter_mut(|ch| {
            let path = chapter_path(ch);
            let mut qs = questions(&ch.content, &path);
            for d in placeholders::directives(&ch.content)
                .iter()
                .filter(|d| d.kind == "figure")
            {
                if let Some(id) = d.args.first() {
                    let n = labels.figures.len() + 1;
                    labels
                        .figures
                        .entry(id.clone())
                        .or_insert((n, path.clone()));
                    if let Some((_, q)) = qs.iter_mut().rev().find(|(at, _)| *at < d.range.start) {
                        q.figures.push(id.clone());
                    }
                }
            }
            labels.questions.extend(qs.into_iter().map(|(_, q)| q));
            for d in placeholders::directives(&ch.content) {
                match d.kind.as_str() {
                    "cite" => {
                        for key in cite::keys(&d.args) {
                            if !labels.cited.contains(&key) {
                                labels.cited.push(key);
                            }
                        }
                    }
                    "bibliography" if labels.references_chapter.is_none() => {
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
        labels
    }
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

fn directive(
    d: &Directive,
    results: &Value,
    figures: &BTreeMap<String, FigureEntry>,
    labels: &Labels,
    here: &str,
    in_math: bool,
) -> Result<String> {
    match d.kind.as_str() {
        "res" => {
            let (key, format) = match d.args.as_slice() {
                [key] => (key, Format::Shortest),
                [key, spec] => (key, Format::parse(spec)?),
                _ => bail!("expected {{{{res KEY}}}} or {{{{res KEY FMT}}}}"),
            };
            let value = placeholders::lookup(results, key)?;
            let context = if in_math {
                Context::Math
            } else {
                Context::Prose
            };
            placeholders::render(value, format, context)
        }
        "figure" | "fig" => {
            let [id] = d.args.as_slice() else {
                bail!("expected one figure id");
            };
            let fig = figures
                .get(id)
                .ok_or_else(|| anyhow!("no figure `{id}` was computed"))?;
            let (n, chapter) = labels
                .figures
                .get(id)
                .ok_or_else(|| anyhow!("figure `{id}` is referenced but never shown"))?;
            Ok(if d.kind == "fig" {
                format!("[Figure {n}]({}#fig-{id})", link_to(chapter, here))
            } else if let Some(frames) = &fig.frames {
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
        "eq" => {
            let [label] = d.args.as_slice() else {
                bail!("expected one equation label");
            };
            let (number, chapter) = labels
                .equations
                .get(label)
                .ok_or_else(|| anyhow!("no equation is labelled `{label}`"))?;
            Ok(format!(
                "[Eq. ({number})]({}#eq-{label})",
                link_to(chapter, here)
            ))
        }
        "questions" => {
            let mut table = String::from("| Question | Answer | Figures |\n| --- | --- | --- |\n");
            for q in &labels.questions {
                let figures: Vec<String> = q
                    .figures
                    .iter()
                    .filter_map(|id| labels.figures.get(id).map(|f| (id, f)))
                    .map(|(id, (n, ch))| format!("[Figure {n}]({}#fig-{id})", link_to(ch, here)))
                    .collect();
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
        "cite" => {
            let keys = cite::keys(&d.args);
            if keys.is_empty() {
                bail!("expected {{{{cite KEY}}}} or {{{{cite KEY1,KEY2}}}}");
            }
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
        "bibliography" => {
            if !d.args.is_empty() {
                bail!("`{{{{bibliography}}}}` takes no arguments");
            }
            if labels.references_chapter.as_deref() != Some(here) {
                bail!("only one chapter may hold `{{{{bibliography}}}}`");
            }
            Ok(labels.bibliography.html())
        }
        other => bail!("unknown directive `{other}`"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn run(content: &str) -> Result<String> {
        let ch = Chapter::new("Test chapter", content.to_string(), "test.md", vec![]);
        let figures = BTreeMap::from([(
            "f1".to_string(),
            FigureEntry {
                id: "f1".into(),
                title: "A figure".into(),
                svg: "f1.svg".into(),
                csv: "f1.csv".into(),
                frames: None,
            },
        )]);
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
        process_chapter(&ch, Path::new("/nonexistent"), &results, &figures, &labels)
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
        assert!(err.contains("chapter `Test chapter` (test.md:3)"), "{err}");
        assert!(err.contains("a.nope"), "{err}");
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
    fn questions_table_links_answers_and_figures() {
        let out = run("{{questions}}").unwrap();
        assert!(
            out.contains("| 2.1 a | [First](other.md#q-2-1-a) | [Figure 3](#fig-f1) |"),
            "{out}"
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
        assert!(err.contains("chapter `Test chapter` (test.md:2)"), "{err}");
        assert!(err.contains("has no entry `nope`"), "{err}");
        let err = run("{{bibliography}}").unwrap_err().to_string();
        assert!(err.contains("only one chapter"), "{err}");
    }

    #[test]
    fn bad_latex_names_chapter_and_line() {
        let err = run("a\n\n$$\n\\frac{1}\n$$\n").unwrap_err().to_string();
        assert!(err.contains("(test.md:"), "{err}");
    }
}

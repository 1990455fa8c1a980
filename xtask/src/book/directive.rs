//! The chapters' directives, parsed into a typed [`Directive`] and checked
//! as they are parsed.
//!
//! A directive is `{{KIND ARGS}}` with a KIND the book knows; everything
//! else between double braces (mdBook's own `{{#include …}}`, code that
//! happens to hold `{{`) is not one and stays as written. A directive
//! whose arguments are wrong (a `res` without its key, an unknown format, a
//! `table` without its caption) is an error at parse time, naming the
//! directive, before any result is looked up. `\{{` escapes: `\{{res x}}`
//! stands for the text `{{res x}}` itself, as mdBook's `\{{#include}}` does
//! for its links.
//!
//! A value a build may leave undefined (an `R²` of a constant signal is
//! null) names its wording in place: `{{res KEY FMT or WORDS…}}` writes the
//! words where the value is null and the number where it is not.
//!
//! Conditions choose wording: `{{#if KEY}} … {{else}} … {{/if}}` keeps the
//! first branch when the boolean result KEY is true and the second (which
//! may be left out) when it is false; `{{#if not KEY}}` negates. They nest,
//! and each `{{#if}}` must be closed by its `{{/if}}`, with at most one
//! `{{else}}` between: a stray or missing one is malformed like a bad
//! argument, wherever it stands, so a branch the build does not take must
//! parse too. A condition directive alone on its line takes its line with
//! it, so a branch may hold paragraphs, list items or display math; within a
//! line a branch is the text between the directives. The preprocessor
//! chooses the branches (see its `apply_conditions`). mdBook's `links`
//! preprocessor, which runs first, takes the backslash off `\{{#if …}}`
//! (as off any `\{{#…}}`); ours puts it back from the chapter's file, so the
//! escape works for conditions too.
//!
//! Whitespace control, as in Handlebars: a [`STRIP`] (`~`) right inside a
//! condition's braces strips the whitespace beside the directive on that
//! side, so that a sentence of many conditions may be written one clause a
//! line, nested branches indented, and still read as one line:
//!
//! ```text
//! The fit {{#if fit.close~}}
//!   follows the data
//! {{~else~}}
//!   misses the data
//!   {{~#if fit.biased}} by a bias
//!   {{~/if}}
//! {{~/if}}.
//! ```
//!
//! is `The fit {{#if fit.close}}follows the data{{else}}misses the
//! data{{#if fit.biased}} by a bias{{/if}}{{/if}}.` on one line. The rule:
//! `{{~` removes the run of [`WHITESPACE`] (spaces, tabs, line feeds and
//! carriage returns, not other spaces such as U+00A0 or U+202F) that ends
//! right before the directive, `~}}` the run that starts right after it, up
//! to the first other character, which may be another directive's brace (a
//! run ends at a directive, so stripping never crosses one). The `~` stands
//! right after `{{` or right before `}}` (`{{~#if not KEY~}}`,
//! `{{~else~}}`, `{{~/if}}`); whitespace between it and the words is
//! allowed as without it. The whitespace is removed from the chapter as
//! written (its includes in place), before any branch is chosen, so it goes
//! whichever branch is kept, whether it lies inside a branch or outside the
//! condition; the rule that a condition alone on its line takes its line
//! then applies to the text that is left. A `~` elsewhere in a
//! directive (`{{ ~#if KEY}}`, `{{#if ~KEY}}`, `{{#if KEY~ }}`) is
//! malformed, and so is a `~` stripping the whitespace between a `\` or `{`
//! and the directive, which would then be escaped or read as a brace of
//! its own. Only conditions take it: a `{{res …}}` or any other directive
//! stands inline in its text, its whitespace is the text's own, and a `~`
//! in its braces is malformed too (a table's caption is free text, where
//! `~` is TeX's non-breaking space). An escaped `\{{~#if KEY}}` is text and
//! strips nothing.

use crate::book::placeholders::Format;
use std::ops::Range;

/// One directive of a chapter.
#[derive(Debug, Clone, PartialEq)]
pub enum Directive {
    /// `{{res KEY}}` or `{{res KEY FMT}}`: a result from `results.json`;
    /// `{{res KEY [FMT] or WORDS…}}` writes the words where the value is
    /// null (a quantity this build's data leaves undefined).
    Res {
        key: String,
        format: Format,
        otherwise: Option<String>,
    },
    /// `{{figure ID}}`: the numbered figure itself.
    Figure { id: String },
    /// `{{fig ID}}`: a link "Figure N" to it.
    FigRef { id: String },
    /// `{{eq LABEL}}`: a link "Eq. (N)" to a labelled display equation.
    Eq { label: String },
    /// `{{table ID CAPTION…}}`: the numbered caption over a table.
    Table { id: String, caption: String },
    /// `{{tab ID}}`: a link "Table N" to it.
    TabRef { id: String },
    /// `{{questions}}`: the table of the homework's questions.
    Questions,
    /// `{{needs KEY}}`: the rest of the section needs the result KEY.
    Needs { key: String },
    /// `{{cite KEY}}` or `{{cite KEY1,KEY2}}`: numbered citations.
    Cite { keys: Vec<String> },
    /// `{{bibliography}}`: the list of cited works.
    Bibliography,
    /// `{{explorer ID}}`: the page's interactive explorer `ID`, which
    /// computes in the page from the data `generated/ID-explorer.json`.
    Explorer { id: String },
    /// `{{#if KEY}}` or `{{#if not KEY}}`: what follows, up to its
    /// `{{else}}` or `{{/if}}`, is kept when the boolean KEY is true (false
    /// with `not`), and what follows its `{{else}}` otherwise.
    If { key: String, negated: bool },
    /// `{{else}}`: the branch of the enclosing `{{#if}}` for the other value.
    Else,
    /// `{{/if}}`: the end of the enclosing `{{#if}}`.
    EndIf,
    /// `{{#list KEY}}`: the items up to its `{{/list}}`, separated by
    /// `{{item}}`, of which those whose entry of the boolean list KEY is
    /// true are kept and joined as a list is in prose ("A", "A and B",
    /// "A, B and C").
    List { key: String },
    /// `{{item}}`: the start of the enclosing `{{#list}}`'s next item.
    Item,
    /// `{{/list}}`: the end of the enclosing `{{#list}}`.
    EndList,
    /// `\{{…}}`: the directive's text, shown as written.
    Escaped { text: String },
}

/// A directive and where it stands in its text.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    /// Byte range in the text, from `{{` (or the escaping `\`) to `}}`.
    pub range: Range<usize>,
    pub directive: Directive,
    /// The sides whose whitespace its `~` strips (only a condition's may).
    pub strip: Strip,
}

/// The sides of a condition directive whose whitespace it strips.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Strip {
    /// `{{~…}}`: the whitespace right before the directive.
    pub before: bool,
    /// `{{…~}}`: the whitespace right after it.
    pub after: bool,
}

/// A directive whose arguments are wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{text}`: {problem}")]
pub struct Malformed {
    /// Byte range of the directive in its text.
    pub range: Range<usize>,
    /// The directive as written.
    pub text: String,
    /// What is wrong with it.
    pub problem: String,
}

/// The word that negates a condition: `{{#if not KEY}}`.
pub const NOT: &str = "not";

/// Right inside a condition's braces, strips the whitespace on its side:
/// `{{~#if KEY~}}`.
pub const STRIP: char = '~';

/// What [`STRIP`] strips: spaces, tabs and line breaks.
pub const WHITESPACE: [char; 4] = [' ', '\t', '\n', '\r'];

/// The kinds of directive that may strip the whitespace beside them.
const STRIPPING: [&str; 6] = ["#if", "else", "/if", "#list", "item", "/list"];

/// The kind whose arguments after its id are free text (a caption, where
/// `~` is TeX's non-breaking space) rather than words a `~` cannot be in.
const FREE_TEXT_KIND: &str = "table";

/// The word of `{{res KEY FMT or WORDS}}` before the words written for a
/// null value.
const OR: &str = "or";

/// The kinds of directive the book knows.
const KINDS: [&str; 17] = [
    "res",
    "explorer",
    "figure",
    "fig",
    "eq",
    "table",
    "tab",
    "questions",
    "needs",
    "cite",
    "bibliography",
    "#if",
    "else",
    "/if",
    "#list",
    "item",
    "/list",
];

impl Directive {
    /// The directive of a known `kind` with these arguments, or what is
    /// wrong with them.
    fn new(kind: &str, args: &[&str]) -> Result<Directive, String> {
        let one = |what: &str| match args {
            [x] => Ok(x.to_string()),
            _ => Err(format!("expected `{{{{{kind} {what}}}}}`")),
        };
        let none = |d: Directive| {
            if args.is_empty() {
                Ok(d)
            } else {
                Err(format!("`{{{{{kind}}}}}` takes no arguments"))
            }
        };
        match kind {
            "res" => {
                let (value, otherwise) = match args.iter().position(|a| *a == OR) {
                    Some(at) if at + 1 < args.len() => {
                        (&args[..at], Some(args[at + 1..].join(" ")))
                    }
                    Some(_) => return Err(format!("`{OR}` needs the words to write instead")),
                    None => (args, None),
                };
                match value {
                    [key] => Ok(Directive::Res {
                        key: key.to_string(),
                        format: Format::Shortest,
                        otherwise,
                    }),
                    [key, spec] => Ok(Directive::Res {
                        key: key.to_string(),
                        format: Format::parse(spec).map_err(|e| e.to_string())?,
                        otherwise,
                    }),
                    _ => Err(
                        "expected `{{res KEY}}`, `{{res KEY FMT}}` or `{{res KEY FMT or WORDS}}`"
                            .to_string(),
                    ),
                }
            }
            "figure" => one("ID").map(|id| Directive::Figure { id }),
            "fig" => one("ID").map(|id| Directive::FigRef { id }),
            "eq" => one("LABEL").map(|label| Directive::Eq { label }),
            "tab" => one("ID").map(|id| Directive::TabRef { id }),
            "needs" => one("KEY").map(|key| Directive::Needs { key }),
            "table" => match args {
                [id, caption @ ..] if !caption.is_empty() => Ok(Directive::Table {
                    id: id.to_string(),
                    caption: caption.join(" "),
                }),
                [id] => Err(format!("table `{id}` has no caption")),
                _ => Err("expected `{{table ID caption}}`".to_string()),
            },
            "cite" => {
                let keys: Vec<String> = args
                    .iter()
                    .flat_map(|a| a.split(','))
                    .map(str::trim)
                    .filter(|k| !k.is_empty())
                    .map(str::to_string)
                    .collect();
                if keys.is_empty() {
                    Err("expected `{{cite KEY}}` or `{{cite KEY1,KEY2}}`".to_string())
                } else {
                    Ok(Directive::Cite { keys })
                }
            }
            "#if" => match args {
                [key] if *key != NOT => Ok(Directive::If {
                    key: key.to_string(),
                    negated: false,
                }),
                [NOT, key] => Ok(Directive::If {
                    key: key.to_string(),
                    negated: true,
                }),
                _ => Err("expected `{{#if KEY}}` or `{{#if not KEY}}`".to_string()),
            },
            "else" => none(Directive::Else),
            "/if" => none(Directive::EndIf),
            "#list" => one("KEY").map(|key| Directive::List { key }),
            "item" => none(Directive::Item),
            "/list" => none(Directive::EndList),
            "questions" => none(Directive::Questions),
            "bibliography" => none(Directive::Bibliography),
            "explorer" => one("ID").map(|id| Directive::Explorer { id }),
            _ => Err(format!("`{kind}` is not a directive")),
        }
    }
}

/// Every directive of `text`, in order, or the first malformed one (a
/// directive with wrong arguments or a misplaced `~`, else a condition that
/// is not closed or closes none, else a `~` that strips the whitespace
/// after a `\` or `{`).
pub fn parse(text: &str) -> Result<Vec<Found>, Malformed> {
    let found = parse_each(text)?;
    check_conditions(text, &found)?;
    check_strips(text, &found)?;
    Ok(found)
}

/// The whitespace of `text` that the `~`s of its directives `found` strip,
/// in order, without empty ranges: for `{{~`, the run of [`WHITESPACE`]
/// that ends where the directive starts; for `~}}`, the run that starts
/// where it ends. Two directives may strip the same run from either side,
/// so consecutive ranges may overlap.
pub fn stripped(text: &str, found: &[Found]) -> Vec<Range<usize>> {
    let mut runs = Vec::new();
    for d in found {
        if d.strip.before {
            runs.push(whitespace_before(text, d.range.start)..d.range.start);
        }
        if d.strip.after {
            runs.push(d.range.end..whitespace_after(text, d.range.end));
        }
    }
    runs.retain(|r| !r.is_empty());
    runs
}

/// Where the run of [`WHITESPACE`] that ends at byte `at` of `text` starts.
fn whitespace_before(text: &str, at: usize) -> usize {
    text[..at].trim_end_matches(WHITESPACE).len()
}

/// Where the run of [`WHITESPACE`] that starts at byte `at` of `text` ends.
fn whitespace_after(text: &str, at: usize) -> usize {
    text.len() - text[at..].trim_start_matches(WHITESPACE).len()
}

/// Checks that no `{{~` strips the whitespace between a `\` or `{` and its
/// directive, which would then be escaped (`\{{`) or start a brace later
/// (`{{{`) and no longer be the directive it is.
fn check_strips(text: &str, found: &[Found]) -> Result<(), Malformed> {
    for d in found.iter().filter(|d| d.strip.before) {
        let start = whitespace_before(text, d.range.start);
        if start == d.range.start {
            continue;
        }
        if let Some(joined @ ('\\' | '{')) = text[..start].chars().next_back() {
            return Err(Malformed {
                range: d.range.clone(),
                text: text[d.range.clone()].to_string(),
                problem: format!(
                    "its `{STRIP}` strips the whitespace after a `{joined}`, which would then \
                     stand right before the `{{{{` (keep the whitespace or drop the `{STRIP}`)"
                ),
            });
        }
    }
    Ok(())
}

/// The sides a directive of `kind` with these `words` (its kind first, then
/// its arguments) strips, given whether its braces open with `~` and close
/// with one, or what is wrong with its `~`s.
fn strip_sides(kind: &str, words: &[&str], before: bool, after: bool) -> Result<Strip, String> {
    let checked = if kind == FREE_TEXT_KIND {
        &words[..words.len().min(2)]
    } else {
        words
    };
    if checked.iter().any(|w| w.contains(STRIP)) {
        return Err(format!(
            "a `{STRIP}` strips whitespace only right inside the braces, as in \
             `{{{{{STRIP}#if KEY{STRIP}}}}}`, `{{{{{STRIP}else{STRIP}}}}}` or `{{{{{STRIP}/if{STRIP}}}}}`"
        ));
    }
    if (before || after) && !STRIPPING.contains(&kind) {
        return Err(format!(
            "`{{{{{kind}}}}}` takes no `{STRIP}`: only conditions strip the whitespace beside \
             them (`{{{{{STRIP}#if KEY{STRIP}}}}}`, `{{{{{STRIP}else{STRIP}}}}}`, \
             `{{{{{STRIP}/if{STRIP}}}}}`)"
        ));
    }
    Ok(Strip { before, after })
}

/// Checks that every `{{#if}}` has its `{{/if}}` and at most one `{{else}}`,
/// every `{{#list}}` its `{{/list}}`, that no `{{else}}` or `{{item}}`
/// stands outside its own block (an `{{item}}` inside an `{{#if}}` within
/// a list is outside), and that blocks close in the order they open.
fn check_conditions(text: &str, found: &[Found]) -> Result<(), Malformed> {
    let malformed = |range: &Range<usize>, problem: String| Malformed {
        range: range.clone(),
        text: text[range.clone()].to_string(),
        problem,
    };
    // The open blocks: where each stands, whether it is a list, and the
    // `{{else}}` of a condition.
    type Block<'a> = (&'a Range<usize>, bool, Option<&'a Range<usize>>);
    let mut open: Vec<Block> = Vec::new();
    for d in found {
        match &d.directive {
            Directive::If { .. } => open.push((&d.range, false, None)),
            Directive::List { .. } => open.push((&d.range, true, None)),
            Directive::Else => match open.last_mut() {
                Some((_, false, other @ None)) => *other = Some(&d.range),
                Some((start, false, Some(_))) => {
                    return Err(malformed(
                        &d.range,
                        format!("a second `{{{{else}}}}` for `{}`", &text[(*start).clone()]),
                    ));
                }
                _ => {
                    return Err(malformed(
                        &d.range,
                        "`{{else}}` outside any `{{#if}}`".to_string(),
                    ));
                }
            },
            Directive::Item if !matches!(open.last(), Some((_, true, _))) => {
                return Err(malformed(
                    &d.range,
                    "`{{item}}` outside any `{{#list}}`".to_string(),
                ));
            }
            Directive::EndIf | Directive::EndList => {
                let list = matches!(d.directive, Directive::EndList);
                match open.pop() {
                    Some((_, is_list, _)) if is_list == list => {}
                    Some((start, _, _)) => {
                        return Err(malformed(
                            &d.range,
                            format!("`{}` is still open", &text[start.clone()]),
                        ));
                    }
                    None if list => {
                        return Err(malformed(
                            &d.range,
                            "`{{/list}}` closes no `{{#list}}`".to_string(),
                        ));
                    }
                    None => {
                        return Err(malformed(
                            &d.range,
                            "`{{/if}}` closes no `{{#if}}`".to_string(),
                        ));
                    }
                }
            }
            _ => {}
        }
    }
    match open.last() {
        Some((start, false, _)) => Err(malformed(
            start,
            "this `{{#if}}` is not closed by a `{{/if}}`".to_string(),
        )),
        Some((start, true, _)) => Err(malformed(
            start,
            "this `{{#list}}` is not closed by a `{{/list}}`".to_string(),
        )),
        None => Ok(()),
    }
}

/// Every directive of `text`, in order, or the first with wrong arguments.
fn parse_each(text: &str) -> Result<Vec<Found>, Malformed> {
    let mut found = Vec::new();
    let mut from = 0;
    while let Some(start) = text[from..].find("{{").map(|i| i + from) {
        let rest = &text[start + 2..];
        let Some(end) = rest.find("}}") else { break };
        let after = start + 2 + end + 2;
        let inner = &rest[..end];
        let (before_strip, inner) = match inner.strip_prefix(STRIP) {
            Some(inner) => (true, inner),
            None => (false, inner),
        };
        let (after_strip, inner) = match inner.strip_suffix(STRIP) {
            Some(inner) => (true, inner),
            None => (false, inner),
        };
        let words: Vec<&str> = inner.split_whitespace().collect();
        // A misplaced `~` does not hide the kind: it is reported below.
        let kind = words.first().map_or("", |w| w.trim_matches(STRIP));
        from = after;
        if !KINDS.contains(&kind) {
            continue;
        }
        let escaped = start > 0 && text.as_bytes()[start - 1] == b'\\';
        if escaped {
            found.push(Found {
                range: start - 1..after,
                directive: Directive::Escaped {
                    text: text[start..after].to_string(),
                },
                strip: Strip::default(),
            });
            continue;
        }
        let malformed = |problem| Malformed {
            range: start..after,
            text: text[start..after].to_string(),
            problem,
        };
        let strip = strip_sides(kind, &words, before_strip, after_strip).map_err(malformed)?;
        let directive = Directive::new(kind, &words[1..]).map_err(malformed)?;
        found.push(Found {
            range: start..after,
            directive,
            strip,
        });
    }
    Ok(found)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_ours_but_not_mdbook_links_or_other_braces() {
        let d = parse("a {{res x.y .2}} b {{#include f.rs}} {{figure dmp-q1}} {{x}}").unwrap();
        assert_eq!(d.len(), 2);
        assert_eq!(
            d[0].directive,
            Directive::Res {
                key: "x.y".into(),
                format: Format::Decimals(2),
                otherwise: None,
            }
        );
        assert_eq!(
            d[1].directive,
            Directive::Figure {
                id: "dmp-q1".into()
            }
        );
    }

    #[test]
    fn arguments_are_checked_when_parsing() {
        for (text, problem) in [
            ("{{res}}", "expected `{{res KEY}}`"),
            ("{{res a b c}}", "expected `{{res KEY}}`"),
            ("{{res a x3}}", "format `x3`"),
            ("{{res a .2 or}}", "needs the words"),
            ("{{#list}}", "expected `{{#list KEY}}`"),
            ("{{item x}}", "takes no arguments"),
            ("{{table t1}}", "table `t1` has no caption"),
            ("{{figure}}", "expected `{{figure ID}}`"),
            ("{{cite ,}}", "expected `{{cite KEY}}`"),
            ("{{questions now}}", "takes no arguments"),
        ] {
            let e = parse(&format!("x {text} y")).unwrap_err();
            assert_eq!(e.text, text);
            assert_eq!(e.range.start, 2);
            assert!(e.problem.contains(problem), "{text}: {}", e.problem);
        }
    }

    #[test]
    fn a_backslash_escapes_a_directive() {
        let text = r"write \{{res KEY}} for a result";
        let d = parse(text).unwrap();
        assert_eq!(
            d[0].directive,
            Directive::Escaped {
                text: "{{res KEY}}".into()
            }
        );
        assert_eq!(&text[d[0].range.clone()], r"\{{res KEY}}");
        // An escaped directive is not checked: it is text.
        assert!(parse(r"\{{res}}").is_ok());
    }

    #[test]
    fn tables_keep_their_caption_and_citations_their_keys() {
        let d = parse("{{table t1 A $x$ caption.}} {{cite a, b}}").unwrap();
        assert_eq!(
            d[0].directive,
            Directive::Table {
                id: "t1".into(),
                caption: "A $x$ caption.".into()
            }
        );
        assert_eq!(
            d[1].directive,
            Directive::Cite {
                keys: vec!["a".into(), "b".into()]
            }
        );
    }

    #[test]
    fn conditions_parse_with_their_key_and_negation() {
        let d = parse("{{#if a.b}}x{{else}}y{{/if}} {{#if not c.d}}z{{/if}}").unwrap();
        let kinds: Vec<&Directive> = d.iter().map(|f| &f.directive).collect();
        assert_eq!(
            kinds,
            [
                &Directive::If {
                    key: "a.b".into(),
                    negated: false
                },
                &Directive::Else,
                &Directive::EndIf,
                &Directive::If {
                    key: "c.d".into(),
                    negated: true
                },
                &Directive::EndIf,
            ]
        );
        assert_eq!(d[1].range, 12..20);
    }

    #[test]
    fn conditions_must_be_balanced_and_well_formed() {
        for (text, at, problem) in [
            ("x {{#if}} {{/if}}", "{{#if}}", "expected `{{#if KEY}}`"),
            (
                "x {{#if a b}} {{/if}}",
                "{{#if a b}}",
                "expected `{{#if KEY}}`",
            ),
            (
                "x {{#if not}} {{/if}}",
                "{{#if not}}",
                "expected `{{#if KEY}}`",
            ),
            (
                "x {{#if a}} {{else b}} {{/if}}",
                "{{else b}}",
                "takes no arguments",
            ),
            ("x {{else}}", "{{else}}", "`{{else}}` outside any `{{#if}}`"),
            (
                "x {{#if a}}{{/if}} {{/if}}",
                "{{/if}}",
                "closes no `{{#if}}`",
            ),
            (
                "x {{#if a}} {{#if b}} {{/if}}",
                "{{#if a}}",
                "is not closed by a `{{/if}}`",
            ),
            (
                "x {{#if a}} {{else}} {{else}} {{/if}}",
                "{{else}}",
                "a second `{{else}}` for `{{#if a}}`",
            ),
            (
                "x {{item}}",
                "{{item}}",
                "`{{item}}` outside any `{{#list}}`",
            ),
            (
                "x {{#list a}} {{#if b}} {{item}} {{/if}} {{/list}}",
                "{{item}}",
                "outside any `{{#list}}`",
            ),
            (
                "x {{#list a}} {{else}} {{/list}}",
                "{{else}}",
                "outside any `{{#if}}`",
            ),
            (
                "x {{#if a}} {{#list b}} {{/if}} {{/list}}",
                "{{/if}}",
                "`{{#list b}}` is still open",
            ),
            (
                "x {{#list a}} y",
                "{{#list a}}",
                "not closed by a `{{/list}}`",
            ),
        ] {
            let e = parse(text).unwrap_err();
            assert_eq!(e.text, at, "{text}");
            assert!(e.problem.contains(problem), "{text}: {}", e.problem);
            assert_eq!(&text[e.range.clone()], at, "{text}");
        }
        // The stray `{{/if}}` is the second, the extra `{{else}}` the second.
        assert_eq!(
            parse("x {{#if a}}{{/if}} {{/if}}").unwrap_err().range.start,
            19
        );
        let e = parse("x {{#if a}} {{else}} {{else}} {{/if}}").unwrap_err();
        assert_eq!(e.range.start, 21);
    }

    #[test]
    fn escaped_conditions_are_text_and_not_counted() {
        let d = parse(r"write \{{#if KEY}} … \{{else}} … \{{/if}}").unwrap();
        assert!(
            d.iter()
                .all(|f| matches!(f.directive, Directive::Escaped { .. })),
            "{d:?}"
        );
        assert!(parse(r"{{#if a}} \{{/if}}").is_err());
    }

    /// The sides each directive of `text` strips.
    fn strips(text: &str) -> Vec<(bool, bool)> {
        parse(text)
            .unwrap()
            .iter()
            .map(|f| (f.strip.before, f.strip.after))
            .collect()
    }

    /// `text` without what [`stripped`] finds.
    fn strip_all(text: &str) -> String {
        let found = parse(text).unwrap();
        let mut out = String::new();
        let mut last = 0;
        for run in stripped(text, &found) {
            out.push_str(&text[last.min(run.start)..run.start]);
            last = last.max(run.end);
        }
        out.push_str(&text[last..]);
        out
    }

    #[test]
    fn a_tilde_right_inside_a_conditions_braces_marks_its_side() {
        let text = "{{~#if a~}}{{~#if not b}}{{else~}}{{~/if}}{{/if}}{{#if c}}{{~ else ~}}{{/if}}";
        assert_eq!(
            strips(text),
            [
                (true, true),
                (true, false),
                (false, true),
                (true, false),
                (false, false),
                (false, false),
                (true, true),
                (false, false),
            ]
        );
        // The `~` is not part of the key or the kind.
        let d = parse("{{~#if not a.b~}}x{{~/if~}}").unwrap();
        assert_eq!(
            d[0].directive,
            Directive::If {
                key: "a.b".into(),
                negated: true
            }
        );
        assert_eq!(d[1].directive, Directive::EndIf);
        assert_eq!(d[0].range, 0..17);
    }

    #[test]
    fn a_tilde_strips_the_whitespace_on_its_side_up_to_the_first_other_character() {
        // Spaces, tabs and line breaks, CR LF too, on the marked side only.
        let text = "One. \t\r\n  {{~#if a}} two\n {{~else~}}\n\t  three {{~/if}}\n\nFour.";
        assert_eq!(
            strip_all(text),
            "One.{{~#if a}} two{{~else~}}three{{~/if}}\n\nFour."
        );
        let found = parse(text).unwrap();
        assert_eq!(stripped(text, &found), [4..10, 24..26, 36..40, 45..46]);
        // Other spaces (no-break, narrow no-break) are text and stay.
        assert_eq!(
            strip_all("5\u{a0} {{~#if a~}} \u{202f}%{{/if}}"),
            "5\u{a0}{{~#if a~}}\u{202f}%{{/if}}"
        );
        // A run ends at another directive, and two directives may strip the
        // same run from either side.
        assert_eq!(
            strip_all("{{res x}}  {{~#if a~}}  {{res y}}{{/if~}}\n \n{{~#if b}}{{/if}}"),
            "{{res x}}{{~#if a~}}{{res y}}{{/if~}}{{~#if b}}{{/if}}"
        );
        // Nothing to strip at the ends of the text.
        assert_eq!(strip_all("{{~#if a}}{{/if~}}"), "{{~#if a}}{{/if~}}");
        assert!(
            stripped(
                "{{#if a}} x {{/if}}",
                &parse("{{#if a}} x {{/if}}").unwrap()
            )
            .is_empty()
        );
    }

    #[test]
    fn a_tilde_elsewhere_or_on_another_directive_is_malformed() {
        for text in [
            "{{ ~#if a}}",
            "{{#if ~a}}",
            "{{#if a~ }}",
            "{{#if not~ a}}",
            "{{~~#if a}}",
            "{{#if a~~}}",
            "{{#if a~b}}",
            "{{res a~b}}",
        ] {
            let e = parse(&format!("x {text} {{{{/if}}}}")).unwrap_err();
            assert_eq!(e.text, text);
            assert_eq!(e.range.start, 2, "{text}");
            assert!(
                e.problem.contains("only right inside the braces"),
                "{text}: {}",
                e.problem
            );
        }
        for (text, kind) in [
            ("{{~res a}}", "`{{res}}` takes no `~`"),
            ("{{res a .2~}}", "`{{res}}` takes no `~`"),
            ("{{~figure f1~}}", "`{{figure}}` takes no `~`"),
            ("{{needs a~}}", "`{{needs}}` takes no `~`"),
        ] {
            let e = parse(&format!("x {text}")).unwrap_err();
            assert_eq!(e.text, text);
            assert!(
                e.problem.contains(kind) && e.problem.contains("only conditions strip"),
                "{text}: {}",
                e.problem
            );
        }
        // A table's caption is text, where `~` is TeX's non-breaking space.
        let d = parse("{{table t1 Fits of $m~2$.}}").unwrap();
        assert_eq!(
            d[0].directive,
            Directive::Table {
                id: "t1".into(),
                caption: "Fits of $m~2$.".into()
            }
        );
        assert!(parse("{{table t~1 Fits.}}").is_err());
        // A condition keeps its other checks.
        let e = parse("x {{~#if a b~}}{{/if}}").unwrap_err();
        assert!(
            e.problem.contains("expected `{{#if KEY}}`"),
            "{}",
            e.problem
        );
        let e = parse("x {{~else~}}").unwrap_err();
        assert!(e.problem.contains("outside any"), "{}", e.problem);
        // Other braces are not ours, with or without a `~`.
        assert!(parse("{{~#include f.rs}} {{~}} {{x~}}").unwrap().is_empty());
    }

    #[test]
    fn a_tilde_may_not_join_a_directive_to_a_backslash_or_brace() {
        for (text, joined) in [
            ("a \\\n{{~#if b}}{{/if}}", '\\'),
            ("{ {{~#if b}}{{/if}}", '{'),
        ] {
            let e = parse(text).unwrap_err();
            assert_eq!(e.text, "{{~#if b}}", "{text:?}");
            assert!(
                e.problem.contains(&format!("after a `{joined}`")),
                "{text:?}: {}",
                e.problem
            );
        }
        // Without whitespace between, nothing is stripped and nothing joined.
        assert!(parse("{{#if b}}}{{~/if}}").is_ok());
    }

    #[test]
    fn an_escaped_condition_with_a_tilde_is_text_and_strips_nothing() {
        let text = "write \\{{~#if KEY~}} … \\{{~else~}} … \\{{~/if}} as is";
        let d = parse(text).unwrap();
        assert_eq!(
            d[0].directive,
            Directive::Escaped {
                text: "{{~#if KEY~}}".into()
            }
        );
        assert!(
            d.iter()
                .all(|f| matches!(f.directive, Directive::Escaped { .. })
                    && f.strip == Strip::default()),
            "{d:?}"
        );
        assert!(stripped(text, &d).is_empty());
        // Escaped, a misplaced `~` is text too.
        assert!(parse("\\{{#if ~x}}").is_ok());
    }
}

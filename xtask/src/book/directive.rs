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

use crate::book::placeholders::Format;
use std::ops::Range;

/// One directive of a chapter.
#[derive(Debug, Clone, PartialEq)]
pub enum Directive {
    /// `{{res KEY}}` or `{{res KEY FMT}}`: a result from `results.json`.
    Res { key: String, format: Format },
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
    /// `{{#if KEY}}` or `{{#if not KEY}}`: what follows, up to its
    /// `{{else}}` or `{{/if}}`, is kept when the boolean KEY is true (false
    /// with `not`), and what follows its `{{else}}` otherwise.
    If { key: String, negated: bool },
    /// `{{else}}`: the branch of the enclosing `{{#if}}` for the other value.
    Else,
    /// `{{/if}}`: the end of the enclosing `{{#if}}`.
    EndIf,
    /// `\{{…}}`: the directive's text, shown as written.
    Escaped { text: String },
}

/// A directive and where it stands in its text.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    /// Byte range in the text, from `{{` (or the escaping `\`) to `}}`.
    pub range: Range<usize>,
    pub directive: Directive,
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

/// The kinds of directive the book knows.
const KINDS: [&str; 13] = [
    "res",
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
            "res" => match args {
                [key] => Ok(Directive::Res {
                    key: key.to_string(),
                    format: Format::Shortest,
                }),
                [key, spec] => Ok(Directive::Res {
                    key: key.to_string(),
                    format: Format::parse(spec).map_err(|e| e.to_string())?,
                }),
                _ => Err("expected `{{res KEY}}` or `{{res KEY FMT}}`".to_string()),
            },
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
            "questions" => none(Directive::Questions),
            "bibliography" => none(Directive::Bibliography),
            _ => Err(format!("`{kind}` is not a directive")),
        }
    }
}

/// Every directive of `text`, in order, or the first malformed one (a
/// directive with wrong arguments, else a condition that is not closed or
/// closes none).
pub fn parse(text: &str) -> Result<Vec<Found>, Malformed> {
    let found = parse_each(text)?;
    check_conditions(text, &found)?;
    Ok(found)
}

/// Checks that every `{{#if}}` has its `{{/if}}` and at most one `{{else}}`,
/// and that no `{{else}}` or `{{/if}}` stands outside one.
fn check_conditions(text: &str, found: &[Found]) -> Result<(), Malformed> {
    let malformed = |range: &Range<usize>, problem: String| Malformed {
        range: range.clone(),
        text: text[range.clone()].to_string(),
        problem,
    };
    // The open conditions: where each `{{#if}}` stands, and its `{{else}}`.
    let mut open: Vec<(&Range<usize>, Option<&Range<usize>>)> = Vec::new();
    for d in found {
        match &d.directive {
            Directive::If { .. } => open.push((&d.range, None)),
            Directive::Else => match open.last_mut() {
                None => {
                    return Err(malformed(
                        &d.range,
                        "`{{else}}` outside any `{{#if}}`".to_string(),
                    ));
                }
                Some((start, Some(_))) => {
                    return Err(malformed(
                        &d.range,
                        format!("a second `{{{{else}}}}` for `{}`", &text[(*start).clone()]),
                    ));
                }
                Some((_, other)) => *other = Some(&d.range),
            },
            Directive::EndIf => {
                let closed = open.pop();
                if closed.is_none() {
                    return Err(malformed(
                        &d.range,
                        "`{{/if}}` closes no `{{#if}}`".to_string(),
                    ));
                }
            }
            _ => {}
        }
    }
    match open.last() {
        Some((start, _)) => Err(malformed(
            start,
            "this `{{#if}}` is not closed by a `{{/if}}`".to_string(),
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
        let inner = rest[..end].trim();
        let words: Vec<&str> = inner.split_whitespace().collect();
        let kind = words.first().copied().unwrap_or("");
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
            });
            continue;
        }
        let directive = Directive::new(kind, &words[1..]).map_err(|problem| Malformed {
            range: start..after,
            text: text[start..after].to_string(),
            problem,
        })?;
        found.push(Found {
            range: start..after,
            directive,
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
                format: Format::Decimals(2)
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
}

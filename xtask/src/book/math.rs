//! LaTeX to MathML, at build time.
//!
//! Chapters write mathematics as `$...$` (inline) and `$$...$$` (display).
//! This module finds those spans with pulldown-cmark's math extension (so
//! dollar signs in code stay untouched) and replaces each by MathML rendered
//! with `pulldown-latex`. The book then reads offline: no MathJax, no CDN.

use anyhow::{Result, bail};
use pulldown_cmark::{Event, Options, Parser};
use pulldown_latex::config::DisplayMode;
use pulldown_latex::{RenderConfig, Storage, push_mathml};

/// Renders one LaTeX formula to a single line of MathML.
///
/// The text between tags is escaped so that the Markdown renderer, which sees
/// the MathML as inline HTML, cannot read `*`, `_`, `|` and friends as
/// emphasis or table cells.
pub fn render(latex: &str, display: bool) -> Result<String> {
    let storage = Storage::new();
    let parser = pulldown_latex::Parser::new(latex, &storage);
    let config = RenderConfig {
        display_mode: if display {
            DisplayMode::Block
        } else {
            DisplayMode::Inline
        },
        ..RenderConfig::default()
    };
    let events: Vec<_> = parser.collect();
    if let Some(Err(e)) = events.iter().find(|e| e.is_err()) {
        bail!("cannot render `{}`: {e}", latex.trim());
    }
    let mut mathml = String::new();
    push_mathml(&mut mathml, events.into_iter(), config)?;
    // pulldown-latex 0.8 writes the control space `\ ` as an escaped
    // `&amp;nbsp;`, which would show literally: write the character itself.
    let mathml = mathml
        .replace('\n', " ")
        .replace("&amp;nbsp;", "\u{a0}")
        .replace("&nbsp;", "\u{a0}")
        // It also writes the relations `<` and `>` unescaped (`<mo><</mo>`),
        // which breaks the HTML.
        .replace("><</m", ">&lt;</m")
        .replace(">></m", ">&gt;</m");
    let mathml = space_like_tex(&hoist_script_spaces(&mathml));
    // The formula's text alternative, for readers that cannot show MathML
    // (a screen reader reads it, a copy takes it): its LaTeX on one line.
    let latex_line = latex.split_whitespace().collect::<Vec<_>>().join(" ");
    let alt = format!(
        "<math alttext=\"{}\"",
        crate::book::escape::attribute(&latex_line)
    );
    Ok(protect_from_markdown(&mathml.replacen("<math", &alt, 1)))
}

/// Elements whose first child is their base.
const SCRIPTS: [&str; 6] = ["msub", "msup", "msubsup", "munder", "mover", "munderover"];

/// Moves a space out of a script element's base: pulldown-latex 0.8 writes
/// the thin space before an operator name with a script (`z\max_i`,
/// `a\log_2 x`) as the script element's first child,
/// `<msub><mspace …/><mi>max</mi><mi>i</mi></msub>`, which gives `<msub>`
/// three children, and browsers then show "maxi". The space belongs before it.
fn hoist_script_spaces(mathml: &str) -> String {
    let mut out = mathml.to_string();
    for tag in SCRIPTS {
        let open = format!("<{tag}><mspace ");
        while let Some(start) = out.find(&open) {
            let space_start = start + tag.len() + 2;
            let Some(len) = out[space_start..].find("/>") else {
                break;
            };
            let space = out[space_start..space_start + len + 2].to_string();
            out.replace_range(start..space_start + len + 2, &format!("{space}<{tag}>"));
        }
    }
    out
}

/// Spaces `/` and `.` as TeX does: they are ordinary symbols there, but
/// MathML's operator dictionary puts space around an `<mo>/</mo>` and before
/// an `<mo>.</mo>`, so "2/√n" would read "2 / √n" and a formula's closing
/// period would stand apart.
fn space_like_tex(mathml: &str) -> String {
    let mut out = mathml.to_string();
    for symbol in ["/", "."] {
        out = out.replace(
            &format!("<mo>{symbol}</mo>"),
            &format!("<mo lspace=\"0em\" rspace=\"0em\">{symbol}</mo>"),
        );
    }
    out
}

/// Replaces Markdown-significant ASCII characters outside tags by entities,
/// and puts a space between attributes where pulldown-latex 0.8 leaves
/// none (`stretchy="true"minsize="1.2em"` for `\bigl(`).
fn protect_from_markdown(html: &str) -> String {
    let mut out = String::with_capacity(html.len());
    let (mut in_tag, mut in_quote, mut after_quote) = (false, false, false);
    for c in html.chars() {
        if in_tag && after_quote && c.is_ascii_alphabetic() {
            out.push(' ');
        }
        after_quote = false;
        match c {
            '<' if !in_quote => in_tag = true,
            '>' if !in_quote => in_tag = false,
            '"' if in_tag => {
                after_quote = in_quote;
                in_quote = !in_quote;
            }
            _ => {}
        }
        if !in_tag && c != '>' && "\\*_[]`~'\"-|$#!".contains(c) {
            out.push_str(&format!("&#{};", c as u32));
        } else {
            out.push(c);
        }
    }
    out
}

/// Removes a `\label{name}` from a formula, returning the formula and the name.
pub fn take_label(latex: &str) -> (String, Option<String>) {
    let Some(start) = latex.find("\\label{") else {
        return (latex.to_string(), None);
    };
    let rest = &latex[start + 7..];
    let Some(end) = rest.find('}') else {
        return (latex.to_string(), None);
    };
    let label = rest[..end].trim().to_string();
    let formula = format!("{}{}", &latex[..start], &rest[end + 1..]);
    (formula, Some(label))
}

/// Where a formula sits in a chapter's Markdown source.
pub struct MathSpan {
    /// Byte range of the whole span, delimiters included.
    pub range: std::ops::Range<usize>,
    /// The LaTeX between the delimiters.
    pub latex: String,
    /// `$$...$$` rather than `$...$`.
    pub display: bool,
}

/// Every math span of a Markdown text, in order. Code spans and code blocks
/// are skipped by the Markdown parser itself.
pub fn spans(markdown: &str) -> Vec<MathSpan> {
    let options = Options::ENABLE_MATH | Options::ENABLE_TABLES | Options::ENABLE_FOOTNOTES;
    Parser::new_ext(markdown, options)
        .into_offset_iter()
        .filter_map(|(event, range)| match event {
            Event::InlineMath(latex) => Some(MathSpan {
                range,
                latex: latex.to_string(),
                display: false,
            }),
            Event::DisplayMath(latex) => Some(MathSpan {
                range,
                latex: latex.to_string(),
                display: true,
            }),
            _ => None,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_inline_and_display_math_but_not_code() {
        let md = "A $x_1$ and `$y$`\n\n$$a*b$$\n\n```\n$z$\n```\n";
        let s = spans(md);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].latex, "x_1");
        assert!(!s[0].display);
        assert_eq!(s[1].latex, "a*b");
        assert!(s[1].display);
        assert_eq!(&md[s[1].range.clone()], "$$a*b$$");
    }

    #[test]
    fn rendered_math_is_one_line_without_markdown_specials() {
        let m = render(r"K_P = \tau^2 \alpha \beta", true).unwrap();
        assert!(m.starts_with("<math alttext=\""));
        assert!(m.contains("display=\"block\""));
        assert!(!m.contains('\n'));
        let text: String = m
            .split('<')
            .map(|p| p.split_once('>').map_or(p, |x| x.1))
            .collect();
        assert!(!text.contains('_') && !text.contains('*'));
    }

    #[test]
    fn spaces_become_numeric_references() {
        let m = render(r"a\ b", false).unwrap();
        assert!(!m.contains("nbsp;"), "{m}");
        assert!(m.contains('\u{a0}'), "{m}");
    }

    #[test]
    fn attributes_are_separated() {
        let m = render(r"\bigl( x \bigr)", false).unwrap();
        assert!(!m.contains("\"minsize"), "{m}");
        assert!(m.contains("\" minsize"), "{m}");
    }

    #[test]
    fn relations_are_escaped() {
        let m = render(r"0 < \tau > 1", false).unwrap();
        assert!(
            m.contains("<mo>&lt;</mo>") && m.contains("<mo>&gt;</mo>"),
            "{m}"
        );
    }

    #[test]
    fn operator_names_with_scripts_keep_two_children() {
        for (latex, display, tag) in [
            (r"z\max_i |w_i|", false, "msub"),
            (r"z \max_i |w_i|", true, "munder"),
            (r"a\sin^2 x", false, "msup"),
        ] {
            let m = render(latex, display).unwrap();
            assert!(
                m.contains(&format!("<mspace width=\"0.1667em\" /><{tag}><mi>")),
                "{m}"
            );
            assert!(!m.contains(&format!("<{tag}><mspace")), "{m}");
        }
    }

    #[test]
    fn slash_and_period_are_not_spaced() {
        let m = render(r"2/\sqrt{n}.", false).unwrap();
        assert!(
            m.contains("<mn>2</mn><mo lspace=\"0em\" rspace=\"0em\">/</mo><msqrt>"),
            "{m}"
        );
        assert!(
            m.ends_with("<mo lspace=\"0em\" rspace=\"0em\">.</mo></math>"),
            "{m}"
        );
    }

    #[test]
    fn labels_are_taken_out() {
        assert_eq!(
            take_label(r"a = b \label{pd-form} + c"),
            ("a = b  + c".to_string(), Some("pd-form".to_string()))
        );
        assert_eq!(take_label("a"), ("a".to_string(), None));
    }

    #[test]
    fn bad_latex_is_an_error_naming_the_formula() {
        let err = render(r"\frac{a}", false).unwrap_err().to_string();
        assert!(err.contains(r"\frac{a}"), "{err}");
    }
}

//! Citations: `{{cite KEY}}` in a chapter, `{{bibliography}}` in the
//! References chapter, entries in the book's BibTeX file.
//!
//! The entries are parsed and formatted by `hayagriva` in the IEEE style
//! (its CSL style and English locale ship inside the crate, so nothing is
//! fetched). They are numbered in the order the book first cites them, and
//! only cited entries are listed.

use anyhow::{Result, anyhow, bail};
use hayagriva::archive::{ArchivedStyle, locales};
use hayagriva::citationberg::{FontStyle, FontWeight, Locale, LocaleCode, Style, VerticalAlign};
use hayagriva::{
    BibliographyDriver, BibliographyRequest, CitationItem, CitationRequest, ElemChild,
    ElemChildren, Formatting, Library,
};
use std::collections::BTreeMap;

/// The BibTeX file, relative to the book's `src`.
pub const BIB_FILE: &str = "references.bib";

/// The directive of the chapter that lists the references.
pub const BIBLIOGRAPHY: &str = "{{bibliography}}";

/// The style the references are written in.
const STYLE: ArchivedStyle = ArchivedStyle::InstituteOfElectricalAndElectronicsEngineers;

/// The anchor of an entry in the References chapter.
pub fn anchor(key: &str) -> String {
    format!("ref-{key}")
}

/// One formatted entry.
#[derive(Debug, Clone)]
struct Reference {
    key: String,
    /// The label the citations show, `[1]`.
    label: String,
    /// The entry as HTML.
    html: String,
}

/// The cited entries of the book, numbered and formatted.
#[derive(Debug, Default)]
pub struct Bibliography {
    references: Vec<Reference>,
    /// Every key of the BibTeX file, cited or not.
    known: Vec<String>,
}

impl Bibliography {
    /// Parses `bibtex` (named `file` in errors) and formats the entries of
    /// `cited`, numbered in that order. Keys the file lacks are skipped:
    /// the citation that uses one reports it, with its chapter and line.
    pub fn build(bibtex: &str, file: &str, cited: &[String]) -> Result<Bibliography> {
        let library = parse(bibtex, file)?;
        let known: Vec<String> = library.keys().map(str::to_string).collect();
        let entries: Vec<_> = cited.iter().filter_map(|k| library.get(k)).collect();
        if entries.is_empty() {
            return Ok(Bibliography {
                references: Vec::new(),
                known,
            });
        }
        let Style::Independent(style) = STYLE.get() else {
            bail!("the citation style {STYLE:?} is not an independent CSL style");
        };
        let locales = english();
        let mut driver = BibliographyDriver::new();
        for entry in &entries {
            driver.citation(CitationRequest::from_items(
                vec![CitationItem::with_entry(*entry)],
                &style,
                &locales,
            ));
        }
        let rendered = driver.finish(BibliographyRequest::new(&style, None, &locales));
        let items = rendered
            .bibliography
            .ok_or_else(|| anyhow!("the citation style {STYLE:?} writes no bibliography"))?
            .items;
        let labels: BTreeMap<String, String> = entries
            .iter()
            .zip(&rendered.citations)
            .map(|(entry, c)| (entry.key().to_string(), plain(&c.citation)))
            .collect();
        let references = items
            .into_iter()
            .map(|item| {
                let label = labels.get(&item.key).cloned().unwrap_or_default();
                let mut html = String::new();
                write_html(&item.content, &mut html);
                Reference {
                    key: item.key,
                    label,
                    html: html.trim().to_string(),
                }
            })
            .collect();
        Ok(Bibliography { references, known })
    }

    /// The label of a cited entry (`[1]`); an error names the key and the
    /// file when the file has no such entry.
    pub fn label(&self, key: &str) -> Result<&str> {
        if let Some(r) = self.references.iter().find(|r| r.key == key) {
            return Ok(&r.label);
        }
        if self.known.iter().any(|k| k == key) {
            bail!("`{key}` is in {BIB_FILE} but was not collected as cited");
        }
        bail!("{BIB_FILE} has no entry `{key}`");
    }

    /// The References chapter's list, as one HTML block.
    pub fn html(&self) -> String {
        let mut out = String::from("<div class=\"references\">\n");
        for r in &self.references {
            out.push_str(&format!(
                "<p class=\"reference\" id=\"{}\"><span class=\"reference-label\">{}</span> \
                 <span class=\"reference-text\">{}</span></p>\n",
                escape(&anchor(&r.key)),
                escape(&r.label),
                r.html
            ));
        }
        out.push_str("</div>\n");
        out
    }
}

/// The US English locale of the style archive. Only it is parsed: all
/// sixty would cost about a tenth of a second per build. Blobs are
/// candidates when their bytes name `en-US`, and a candidate counts only if
/// it parses as that locale; without one, every locale is loaded.
fn english() -> Vec<Locale> {
    let wanted = LocaleCode::en_us();
    let name = wanted.0.as_bytes();
    hayagriva::archive::LOCALES
        .iter()
        .filter(|bytes| bytes.windows(name.len()).any(|w| w == name))
        .filter_map(|bytes| ciborium::from_reader::<Locale, _>(*bytes).ok())
        .find(|locale| locale.lang.as_ref() == Some(&wanted))
        .map_or_else(locales, |locale| vec![locale])
}

/// Parses BibTeX; errors name the file and line.
fn parse(bibtex: &str, file: &str) -> Result<Library> {
    let line = |offset: usize| bibtex[..offset.min(bibtex.len())].lines().count().max(1);
    hayagriva::io::from_biblatex_str(bibtex).map_err(|errors| {
        let list: Vec<String> = errors
            .iter()
            .map(|e| match e {
                hayagriva::io::BibLaTeXError::Parse(p) => {
                    format!("{file}:{}: {}", line(p.span.start), p.kind)
                }
                hayagriva::io::BibLaTeXError::Type(t) => {
                    format!("{file}:{}: {}", line(t.span.start), t.kind)
                }
            })
            .collect();
        anyhow!("cannot read the bibliography: {}", list.join("; "))
    })
}

/// The text of rendered elements, without formatting.
fn plain(children: &ElemChildren) -> String {
    let mut out = String::new();
    children
        .write_buf(&mut out, hayagriva::BufWriteFormat::Plain)
        .expect("writing to a String cannot fail");
    out
}

/// Writes rendered elements as HTML, escaping their text (hayagriva's own
/// HTML writer does not) and turning formatting into `<em>`, `<strong>`,
/// `<sup>` and `<sub>`.
fn write_html(children: &ElemChildren, out: &mut String) {
    for child in &children.0 {
        match child {
            ElemChild::Text(t) => formatted(&t.text, &t.formatting, out),
            ElemChild::Markup(m) => out.push_str(&escape(m)),
            ElemChild::Elem(e) => write_html(&e.children, out),
            ElemChild::Link { text, url } => {
                out.push_str(&format!("<a href=\"{}\">", escape(url)));
                formatted(&text.text, &text.formatting, out);
                out.push_str("</a>");
            }
            ElemChild::Transparent { .. } => {}
        }
    }
}

fn formatted(text: &str, f: &Formatting, out: &mut String) {
    let mut tags = Vec::new();
    if f.font_style == FontStyle::Italic {
        tags.push("em");
    }
    if f.font_weight == FontWeight::Bold {
        tags.push("strong");
    }
    match f.vertical_align {
        VerticalAlign::Sup => tags.push("sup"),
        VerticalAlign::Sub => tags.push("sub"),
        _ => {}
    }
    for t in &tags {
        out.push_str(&format!("<{t}>"));
    }
    out.push_str(&escape(text));
    for t in tags.iter().rev() {
        out.push_str(&format!("</{t}>"));
    }
}

/// Escapes text for HTML, and the characters Markdown would read as markup
/// (the list goes into a chapter's Markdown).
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '*' | '_' | '`' | '[' | ']' | '\\' | '$' => out.push_str(&format!("&#{};", c as u32)),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const BIB: &str = r#"
@article{ijspeert2013,
  author  = {Ijspeert, Auke Jan and Nakanishi, Jun and Hoffmann, Heiko and Pastor, Peter and Schaal, Stefan},
  title   = {Dynamical Movement Primitives: Learning Attractor Models for Motor Behaviors},
  journal = {Neural Computation},
  volume  = {25},
  number  = {2},
  pages   = {328--373},
  year    = {2013},
  doi     = {10.1162/NECO_a_00393},
}
@book{rasmussen2006,
  author    = {Rasmussen, Carl Edward and Williams, Christopher K. I.},
  title     = {Gaussian Processes for Machine Learning},
  publisher = {MIT Press},
  address   = {Cambridge, MA},
  year      = {2006},
}
"#;

    #[test]
    fn entries_are_numbered_in_citation_order_and_formatted_as_ieee() {
        let cited = vec!["rasmussen2006".to_string(), "ijspeert2013".to_string()];
        let bib = Bibliography::build(BIB, "test.bib", &cited).unwrap();
        assert_eq!(bib.label("rasmussen2006").unwrap(), "[1]");
        assert_eq!(bib.label("ijspeert2013").unwrap(), "[2]");
        let html = bib.html();
        let first = html.find("id=\"ref-rasmussen2006\"").unwrap();
        let second = html.find("id=\"ref-ijspeert2013\"").unwrap();
        assert!(first < second, "{html}");
        // IEEE: initials first, the title in quotes, the journal in italics.
        assert!(html.contains("A. J. Ijspeert"), "{html}");
        assert!(
            html.contains(
                "“Dynamical Movement Primitives: Learning Attractor Models for Motor Behaviors,”"
            ),
            "{html}"
        );
        assert!(html.contains("<em>Neural Computation</em>"), "{html}");
        assert!(html.contains("vol. 25"), "{html}");
        // Underscores (in the DOI) are entities, not Markdown emphasis.
        assert!(!html.contains('_'), "{html}");
    }

    #[test]
    fn uncited_entries_are_left_out_and_unknown_keys_are_errors() {
        let bib = Bibliography::build(BIB, "test.bib", &["ijspeert2013".to_string()]).unwrap();
        assert!(!bib.html().contains("rasmussen2006"));
        let err = bib.label("nope").unwrap_err().to_string();
        assert_eq!(err, "references.bib has no entry `nope`");
    }

    #[test]
    fn bad_bibtex_names_file_and_line() {
        let bad = "@article{a,\n  title = {A},\n  year = {2013},\n}\n@book{b,\n  title = {B\n";
        let err = Bibliography::build(bad, "refs.bib", &[])
            .unwrap_err()
            .to_string();
        assert!(err.contains("refs.bib:6: unexpected end of file"), "{err}");
    }

    #[test]
    fn the_english_locale_is_found_alone() {
        let found = english();
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].lang, Some(LocaleCode::en_us()));
    }
}

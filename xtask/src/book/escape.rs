//! Text from outside the book (file paths, the student's name, error
//! messages that quote them) made safe for the place it lands in.
//!
//! The chapters are Markdown with inline HTML, `$…$` TeX and our
//! `{{…}}` directives, and the directives' output is rendered as all of
//! these. A value from outside must stay what it is, shown as written,
//! whatever characters it holds: a path with backticks, a name with `|`, `$`,
//! `{{` or `<script>`.

/// Characters that mean something to Markdown (emphasis, links, lists,
/// headings, tables, smart punctuation's `--`, `...` and quotes), HTML, TeX
/// or our directives, written as numeric character references in [`text`].
/// CommonMark treats a character reference as the literal character, never
/// as markup, and the math finder and the book check see no `$` or `{{`.
const SPECIAL: &str = "\\`*_[]{}<>#+-.!|~$&\"'";

/// The class of the `<span>` that [`text`] puts around outside text, so
/// that the book check knows a `$` or `{{` in it is meant (a name may hold
/// them) and not TeX or a directive left unrendered.
pub const VERBATIM_CLASS: &str = "verbatim";

/// `s` as literal text inside Markdown prose or a table cell, in a
/// `<span class="verbatim">`.
///
/// Every character in [`SPECIAL`] becomes a character reference, a line
/// break (LF, CR LF or CR) becomes `<br>`, other control characters become
/// U+FFFD (the replacement character browsers show for them anyway).
pub fn text(s: &str) -> String {
    let mut out = format!("<span class=\"{VERBATIM_CLASS}\">");
    let mut chars = s.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\r' => {
                if chars.peek() == Some(&'\n') {
                    chars.next();
                }
                out.push_str("<br>");
            }
            '\n' => out.push_str("<br>"),
            c if SPECIAL.contains(c) => out.push_str(&format!("&#{};", c as u32)),
            c if c.is_control() && c != '\t' => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out.push_str("</span>");
    out
}

/// `s` as the value of a double-quoted HTML attribute: every character in
/// [`SPECIAL`] and the quote become character references, control characters
/// spaces.
pub fn attribute(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            c if SPECIAL.contains(c) || c == '"' => format!("&#{};", c as u32),
            c if c.is_control() => " ".to_string(),
            c => c.to_string(),
        })
        .collect()
}

/// `s` as a Markdown code span: fenced with one backtick more than its
/// longest run of backticks, padded with a space where it starts or ends
/// with a backtick (CommonMark strips one such space on each side). Inside a
/// code span nothing is markup; the Markdown renderer escapes `<`, `>` and
/// `&`. Line breaks become spaces (a code span cannot hold one), and a
/// value with `|` is shown outside a table only (inside a table row,
/// use [`text`]).
pub fn code_span(s: &str) -> String {
    let flat: String = s
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    let mut longest = 0;
    let mut run = 0;
    for c in flat.chars() {
        run = if c == '`' { run + 1 } else { 0 };
        longest = longest.max(run);
    }
    let fence = "`".repeat(longest + 1);
    let pad = if flat.starts_with('`') || flat.ends_with('`') || flat.trim().is_empty() {
        " "
    } else {
        ""
    };
    format!("{fence}{pad}{flat}{pad}{fence}")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Renders Markdown as mdBook does (tables on), after checking that the
    /// math finder sees no formula in it.
    fn render(markdown: &str) -> String {
        assert!(
            crate::book::math::spans(markdown).is_empty(),
            "math in {markdown}"
        );
        let mut options = pulldown_cmark::Options::empty();
        options.insert(pulldown_cmark::Options::ENABLE_TABLES);
        let mut html = String::new();
        pulldown_cmark::html::push_html(
            &mut html,
            pulldown_cmark::Parser::new_ext(markdown, options),
        );
        html
    }

    /// The text of the verbatim spans of `html`, character references decoded.
    fn verbatim(html: &str) -> Vec<String> {
        let open = format!("<span class=\"{VERBATIM_CLASS}\">");
        html.split(&open)
            .skip(1)
            .map(|s| {
                s.split("</span>")
                    .next()
                    .unwrap()
                    .replace("&lt;", "<")
                    .replace("&gt;", ">")
                    .replace("&quot;", "\"")
                    .replace("&amp;", "&")
            })
            .collect()
    }

    #[test]
    fn text_is_shown_as_written_in_prose_and_tables() {
        let hostile = "A|B `c` $x$ {{res a}} <script>alert(1)</script> *em* [l](u) &amp; \\ -- ...";
        let prose = render(&format!("Name: {}\n", text(hostile)));
        assert!(!prose.contains("<script"), "{prose}");
        assert!(!prose.contains("<em>") && !prose.contains("<a "), "{prose}");
        assert_eq!(verbatim(&prose), vec![hostile.to_string()], "{prose}");
        let cell = render(&format!(
            "| a | b |\n| --- | --- |\n| {} | end |\n",
            text(hostile)
        ));
        assert_eq!(
            cell.matches("<td>").count(),
            2,
            "the `|` split no cell: {cell}"
        );
        assert!(cell.contains("<td>end</td>"), "{cell}");
        assert_eq!(verbatim(&cell), vec![hostile.to_string()], "{cell}");
        let lines = render(&format!(
            "| a |\n| --- |\n| {} |\n",
            text("x\n# heading\ry")
        ));
        assert!(!lines.contains("<h1"), "{lines}");
        assert_eq!(
            verbatim(&lines),
            vec!["x<br># heading<br>y".to_string()],
            "{lines}"
        );
    }

    #[test]
    fn a_code_span_holds_any_number_of_backticks() {
        for path in [
            "data/x.txt",
            "a`b",
            "``a``",
            "`<script>alert(1)</script>`",
            "` `",
            "",
        ] {
            let html = render(&format!("see {}.\n", code_span(path)));
            let inner = html
                .split_once("<code>")
                .and_then(|(_, rest)| rest.split_once("</code>"))
                .map(|(inner, _)| inner)
                .unwrap_or_else(|| panic!("{path:?}: no code span in {html}"));
            let expected = html_escape(path);
            assert_eq!(inner.trim(), expected.trim(), "{path:?}: {html}");
            assert!(!html.contains("<script"), "{html}");
        }
    }

    fn html_escape(s: &str) -> String {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
    }
}

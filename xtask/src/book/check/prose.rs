//! The editor's checks of a page's prose: no sentence said twice, and no
//! figure or table reference left outside a sentence.
//!
//! The prose is the page's text outside code blocks, tables, scripts and
//! styles, figure and table captions, and answer boxes (which state the answer that
//! the text after them explains); a formula counts as one word. It is split
//! into blocks at paragraphs, list items and headings, and each
//! block into sentences at a full stop, question or exclamation mark followed
//! by a space. A sentence of [`REPEAT_WORDS`] words or more may appear once
//! on a page. A sentence made only of references ("(Figure 4, Figure 5).")
//! has lost the sentence it belongs to.

use super::{Token, attribute, closing};
use html5ever::{LocalName, local_name};
use std::collections::BTreeSet;

/// The shortest sentence the repeat check counts: shorter ones ("The
/// accuracy is acceptable.") may recur by design.
pub const REPEAT_WORDS: usize = 12;

/// What a formula becomes in a sentence: one word.
const FORMULA: &str = "formula";

/// The class of an answer box, which the repeat check leaves out.
const ANSWER: &str = "answer";

/// The classes of the blocks whose text is never the page's prose.
const NOT_PROSE: [&str; 1] = ["table-caption"];

/// Whether an element is left out of the prose as a whole (`answers`: and
/// whether answer boxes are).
fn left_out(tag: &html5ever::tokenizer::Tag, answers: bool) -> bool {
    let has_class = |c: &str| {
        attribute(tag, "class").is_some_and(|classes| classes.split_whitespace().any(|x| x == c))
    };
    (answers && has_class(ANSWER))
        || NOT_PROSE.iter().any(|c| has_class(c))
        || matches!(
            tag.name,
            local_name!("pre")
                | local_name!("table")
                | local_name!("script")
                | local_name!("style")
                | local_name!("figcaption")
                | local_name!("math")
        )
}

/// Whether an element starts and ends a block of its own.
fn is_block(name: &LocalName) -> bool {
    matches!(
        *name,
        local_name!("p")
            | local_name!("li")
            | local_name!("h1")
            | local_name!("h2")
            | local_name!("h3")
            | local_name!("h4")
            | local_name!("h5")
            | local_name!("h6")
            | local_name!("div")
            | local_name!("summary")
            | local_name!("blockquote")
            | local_name!("figure")
    )
}

/// The page's prose (see the module docs) as blocks of text, whitespace
/// collapsed; with the answer boxes' unless `without_answers`.
fn blocks(tokens: &[Token], without_answers: bool) -> Vec<String> {
    let mut blocks = vec![String::new()];
    let mut at = 0;
    while at < tokens.len() {
        match &tokens[at] {
            Token::Start(tag) if !tag.self_closing && left_out(tag, without_answers) => {
                at = closing(tokens, at);
                if tag.name == local_name!("math") {
                    let block = blocks.last_mut().expect("there is a block");
                    block.push(' ');
                    block.push_str(FORMULA);
                    block.push(' ');
                } else {
                    blocks.push(String::new());
                }
            }
            Token::Start(tag) if is_block(&tag.name) => blocks.push(String::new()),
            Token::End(name) if is_block(name) => blocks.push(String::new()),
            Token::Start(tag) if tag.name == local_name!("br") => blocks.push(String::new()),
            Token::Start(_) | Token::End(_) => {}
            Token::Text(text) => blocks.last_mut().expect("there is a block").push_str(text),
        }
        at += 1;
    }
    blocks
        .iter()
        // ASCII whitespace only: a no-break space ("Eq. (2.1)") must not
        // become a space that ends a sentence.
        .map(|b| b.split_ascii_whitespace().collect::<Vec<_>>().join(" "))
        .filter(|b| !b.is_empty())
        .collect()
}

/// The sentences of one block: split after `.`, `?` or `!` followed by a
/// space (and a closing quote or parenthesis before it stays with it).
fn sentences(block: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut start = 0;
    let bytes = block.as_bytes();
    for (i, &b) in bytes.iter().enumerate() {
        let ends = matches!(b, b'.' | b'?' | b'!') && bytes.get(i + 1) == Some(&b' ');
        if ends {
            out.push(block[start..=i].trim());
            start = i + 1;
        }
    }
    out.push(block[start..].trim());
    out.retain(|s| !s.is_empty());
    out
}

/// The sentences of the page's prose given as its tokens, without the
/// answer boxes' if `without_answers`.
pub fn prose_sentences(tokens: &[Token], without_answers: bool) -> Vec<String> {
    blocks(tokens, without_answers)
        .iter()
        .flat_map(|b| {
            sentences(b)
                .into_iter()
                .map(str::to_string)
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Sentences of [`REPEAT_WORDS`] words or more that appear more than once
/// among `sentences`, each named once, in the order of their second
/// appearance.
pub fn repeated(sentences: &[String]) -> Vec<String> {
    let mut seen = BTreeSet::new();
    let mut named = BTreeSet::new();
    let mut problems = Vec::new();
    for s in sentences {
        let words = s.split_whitespace().count();
        if words < REPEAT_WORDS {
            continue;
        }
        if !seen.insert(s.as_str()) && named.insert(s.as_str()) {
            problems.push(format!(
                "a sentence of {words} words is said twice on the page: \u{201c}{s}\u{201d}"
            ));
        }
    }
    problems
}

/// Whether `piece` is one reference: `Figure 4`, `Table 12`, `Figures 4`.
fn is_reference(piece: &str) -> bool {
    let mut words = piece.split_whitespace();
    let (Some(kind), Some(number), None) = (words.next(), words.next(), words.next()) else {
        return false;
    };
    matches!(kind, "Figure" | "Figures" | "Table" | "Tables")
        && !number.is_empty()
        && number.chars().all(|c| c.is_ascii_digit())
}

/// Whether a sentence is made only of figure and table references, with
/// commas, "and" and parentheses between them.
pub fn only_references(sentence: &str) -> bool {
    let inner = sentence
        .trim_end_matches(['.', ';', ':'])
        .trim()
        .trim_start_matches('(')
        .trim_end_matches(')');
    let pieces: Vec<&str> = inner
        .split([',', ';'])
        .flat_map(|p| p.split(" and "))
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .collect();
    // After "Figures 4" a bare number is a reference too ("Figures 4 and 5").
    let mut plural = false;
    !pieces.is_empty()
        && pieces.iter().all(|p| {
            let bare = plural && !p.is_empty() && p.chars().all(|c| c.is_ascii_digit());
            let one = is_reference(p);
            if one {
                plural = p.starts_with("Figures") || p.starts_with("Tables");
            }
            one || bare
        })
}

/// The sentences among `sentences` that hold only references.
pub fn dangling(sentences: &[String]) -> Vec<String> {
    sentences
        .iter()
        .filter(|s| only_references(s))
        .map(|s| {
            format!(
                "\u{201c}{s}\u{201d} stands outside a sentence: put the reference into the \
                 sentence it belongs to"
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::tokens;
    use super::*;

    #[test]
    fn a_long_sentence_said_twice_is_found_once_and_short_ones_may_recur() {
        let long = "The residuals of the fit are correlated in time on every joint of the robot.";
        let html = format!(
            "<main><p>{long} The accuracy is acceptable.</p><ul><li>{long}</li></ul>\
             <p>The accuracy is acceptable. {long}</p></main>"
        );
        let found = repeated(&prose_sentences(&tokens(&html), true));
        assert_eq!(found.len(), 1, "{found:?}");
        assert!(found[0].contains("15 words"), "{found:?}");
    }

    #[test]
    fn answer_boxes_captions_code_and_formulas_are_not_prose() {
        let long =
            "The model explains at least ninety percent of the variance of every joint here.";
        let html = format!(
            "<main><div class=\"answer\"><p>{long}</p></div><p>{long}</p>\
             <figure><figcaption>{long}</figcaption></figure>\
             <div class=\"table-caption\"><p>{long}</p></div><pre><code>{long}</code></pre></main>"
        );
        assert!(repeated(&prose_sentences(&tokens(&html), true)).is_empty());
        // A formula is one word, so two sentences that differ only in their
        // formulas read as the same sentence.
        let with_math = "<p>We fit <math><mi>x</mi></math> to the data of all three joints of the robot at once.</p>\
             <p>We fit <math><mi>y</mi></math> to the data of all three joints of the robot at once.</p>";
        assert_eq!(
            repeated(&prose_sentences(&tokens(with_math), true)).len(),
            1
        );
    }

    #[test]
    fn references_outside_a_sentence_are_found() {
        let html = "<div class=\"answer\"><p>The DMP follows the demonstration. (Figure 4, Figure 5).</p></div>\
             <p>Figure 1, Figure 2 and Figure 3 compare measured and predicted forces.</p>\
             <p>The gains are listed. Table 2.</p><p>See Figure 3 for the phase.</p>";
        let found = dangling(&prose_sentences(&tokens(html), false));
        assert_eq!(found.len(), 2, "{found:?}");
        assert!(found[0].contains("(Figure 4, Figure 5)."), "{found:?}");
        assert!(found[1].contains("Table 2."), "{found:?}");
        assert!(only_references("(Figure 4 and Table 5)"));
        assert!(only_references("(Figures 4 and 5)."));
        assert!(!only_references("(Figure 4 and 5)."));
        // A no-break space inside "Eq. (2.1)" does not end the sentence.
        let nbsp =
            "<p>As Eq.\u{a0}(2.1) says, the phase decays to zero at every joint and time.</p>";
        assert_eq!(prose_sentences(&tokens(nbsp), false).len(), 1);
    }
}

//! `{{res KEY FMT}}`: numbers from the computation, written into prose.
//!
//! Every number a chapter states comes from `results.json` through a
//! placeholder, so prose cannot drift from the results. KEY is a dotted path
//! (`spinbot.rmse.0`); FMT is `.N` (N decimals), `eN` (scientific, N
//! decimals) or `sN` (N significant digits) for numbers. A string value
//! without FMT is inserted verbatim: that is how the code chooses the
//! sentences that judge a result, where the chapter does not choose its
//! wording itself with a condition on a boolean result (`{{#if KEY}}`, see
//! the directive module). Text that comes from outside the book (a
//! path, a name) takes a FMT that says where it lands, and is escaped for
//! it: `code` (a code span), `text` (prose or a table cell), `field` (a
//! title-page field: the text, or a blank to fill in by hand when empty).
//!
//! A stage that could not run leaves `{"unavailable": REASON}` where its
//! results would be; looking up a key below it is an error that gives the
//! reason (a chapter shows the reason instead with `{{needs KEY}}`, see the
//! preprocessor).
//!
//! A condition `{{#if KEY}}` looks KEY up the same way; its value must be a
//! JSON boolean ([`condition`]).
//!
//! A placeholder stands inline in its sentence, and the whitespace around
//! it is the sentence's own: unlike a condition, it strips none, and a `~`
//! in its braces (`{{~res KEY}}`) is malformed (see the directive module).

use anyhow::{Result, anyhow, bail};
use serde_json::Value;

/// How a number is to be written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Format {
    /// As short as round-trips (integers without a decimal point).
    Shortest,
    /// Fixed number of decimals.
    Decimals(usize),
    /// Scientific notation with this many decimals in the mantissa.
    Scientific(usize),
    /// This many significant digits, scientific only when very large or small.
    Significant(usize),
    /// Outside text as a code span.
    Code,
    /// Outside text as literal prose (also safe in a table cell).
    Text,
    /// Outside text as a title-page field: [`Format::Text`], or a blank to
    /// fill in by hand when the text is empty.
    Field,
}

/// What an empty [`Format::Field`] shows: a line to write on (styled in
/// `theme/report.css`).
pub const BLANK_FIELD: &str = "<span class=\"blank-field\"></span>";

/// The key under which a stage that could not run states why.
pub const UNAVAILABLE: &str = "unavailable";

impl Format {
    /// Parses `.N`, `eN`, `sN`, `code`, `text` or `field`.
    pub fn parse(spec: &str) -> Result<Format> {
        const FORMATS: &str = ".N, eN, sN, code, text, field";
        let digits = |s: &str| {
            s.parse::<usize>()
                .map_err(|_| anyhow!("format `{spec}` is not one of {FORMATS}"))
        };
        match spec {
            "code" => return Ok(Format::Code),
            "text" => return Ok(Format::Text),
            "field" => return Ok(Format::Field),
            _ => {}
        }
        match spec.split_at_checked(1) {
            Some((".", n)) => Ok(Format::Decimals(digits(n)?)),
            Some(("e", n)) => Ok(Format::Scientific(digits(n)?)),
            Some(("s", n)) if digits(n)? > 0 => Ok(Format::Significant(digits(n)?)),
            _ => bail!("format `{spec}` is not one of {FORMATS} (N ≥ 1 for sN)"),
        }
    }
}

/// Where the number will stand: prose (HTML) or inside a LaTeX formula.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Context {
    Prose,
    Math,
}

/// Why a stage's results are missing: the reason it stored under
/// [`UNAVAILABLE`], if `value` is such a marker.
pub fn unavailable(value: &Value) -> Option<&str> {
    value.get(UNAVAILABLE).and_then(Value::as_str)
}

/// The reason a stage gave for not computing `key` (or a section above
/// it), `None` when `key` was computed; an error when it names nothing.
pub fn unavailable_reason(results: &Value, key: &str) -> Result<Option<String>> {
    let mut v = results;
    for part in key.split('.') {
        if let Some(reason) = unavailable(v) {
            return Ok(Some(reason.to_string()));
        }
        v = v
            .get(part)
            .ok_or_else(|| anyhow!("results.json has no value `{key}` (no `{part}`)"))?;
    }
    Ok(unavailable(v).map(str::to_string))
}

/// Looks a dotted path up in the results.
///
/// Below a stage's [`UNAVAILABLE`] marker the error gives the marker's reason.
pub fn lookup<'a>(results: &'a Value, key: &str) -> Result<&'a Value> {
    let mut v = results;
    let mut walked = Vec::new();
    for part in key.split('.') {
        if let Some(reason) = unavailable(v) {
            bail!(
                "`{}` could not be computed for this build: {reason} (a chapter shows this \
                 reason in place of its results with {{{{needs {}}}}})",
                walked.join("."),
                walked.join(".")
            );
        }
        v = match v {
            Value::Object(map) => map.get(part),
            Value::Array(items) => part.parse::<usize>().ok().and_then(|i| items.get(i)),
            _ => None,
        }
        .ok_or_else(|| anyhow!("results.json has no value `{key}` (no `{part}`)"))?;
        walked.push(part);
    }
    if let Some(reason) = unavailable(v) {
        bail!("`{key}` could not be computed for this build: {reason}");
    }
    Ok(v)
}

/// The value of the condition KEY: the boolean at that dotted path, or an
/// error naming the key and what stands there instead.
pub fn condition(results: &Value, key: &str) -> Result<bool> {
    match lookup(results, key)? {
        Value::Bool(b) => Ok(*b),
        other => bail!(
            "a condition needs `true` or `false`, but `{key}` is {}",
            describe(other)
        ),
    }
}

/// The boolean list KEY of `results`, for a `{{#list KEY}}`.
pub fn flags(results: &Value, key: &str) -> Result<Vec<bool>> {
    let value = lookup(results, key)?;
    value
        .as_array()
        .and_then(|items| {
            items
                .iter()
                .map(Value::as_bool)
                .collect::<Option<Vec<bool>>>()
        })
        .ok_or_else(|| {
            anyhow!(
                "a list needs a list of `true` and `false`, but `{key}` is {}",
                describe(value)
            )
        })
}

/// What a value is, in a few words, for an error message.
fn describe(value: &Value) -> String {
    /// Characters of a text shown.
    const SHOWN: usize = 40;
    match value {
        Value::Null => "null".to_string(),
        Value::Bool(b) => format!("the boolean {b}"),
        Value::Number(n) => format!("the number {n}"),
        Value::String(s) if s.chars().count() > SHOWN => {
            format!("the text {:?}…", s.chars().take(SHOWN).collect::<String>())
        }
        Value::String(s) => format!("the text {s:?}"),
        Value::Array(_) => "a list".to_string(),
        Value::Object(_) => "a table".to_string(),
    }
}

/// Writes a result value as text for the given context.
pub fn render(value: &Value, format: Format, context: Context) -> Result<String> {
    let outside = matches!(format, Format::Code | Format::Text | Format::Field);
    if outside && context == Context::Math {
        bail!(
            "text from outside the book (format `code`, `text`, `field`) cannot stand in a formula"
        );
    }
    match value {
        Value::String(s) => Ok(match format {
            Format::Code => crate::book::escape::code_span(s),
            Format::Text => crate::book::escape::text(s),
            Format::Field if s.trim().is_empty() => BLANK_FIELD.to_string(),
            Format::Field => crate::book::escape::text(s),
            _ => s.clone(),
        }),
        _ if outside => bail!("the formats `code`, `text` and `field` are for strings"),
        Value::Bool(b) => Ok(if *b { "yes" } else { "no" }.to_string()),
        Value::Number(n) => {
            let x = n
                .as_f64()
                .ok_or_else(|| anyhow!("number {n} is not representable"))?;
            Ok(number(x, format, context))
        }
        Value::Null => {
            bail!("the value is null: NaN, infinite, or not defined for this build's data")
        }
        Value::Array(_) | Value::Object(_) => {
            bail!("the value is a list or a table, not a single number or text")
        }
    }
}

/// Formats one number with the book's formatter
/// ([`crate::exhibits::prose::number`]).
pub fn number(x: f64, format: Format, context: Context) -> String {
    use crate::exhibits::prose::{Notation, Place};
    let notation = match format {
        Format::Shortest | Format::Code | Format::Text | Format::Field => Notation::Shortest,
        Format::Decimals(d) => Notation::Decimals(d),
        Format::Scientific(d) => Notation::Scientific(d),
        Format::Significant(s) => Notation::Significant(s),
    };
    let place = match context {
        Context::Prose => Place::Text,
        Context::Math => Place::Math,
    };
    crate::exhibits::prose::number(x, notation, place)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn formats_map_onto_the_books_number_formatter() {
        let p = Context::Prose;
        assert_eq!(number(-0.5, Format::Decimals(1), p), "\u{2212}0.5");
        assert_eq!(
            number(0.000123, Format::Significant(2), Context::Math),
            r"1.2 \times 10^{-4}"
        );
        assert_eq!(
            number(2.5e4, Format::Scientific(1), p),
            "2.5&#8239;×&#8239;10<sup>4</sup>"
        );
    }

    #[test]
    fn lookup_walks_objects_and_arrays() {
        let r = json!({"spinbot": {"rmse": [1.5, 2.0]}});
        assert_eq!(lookup(&r, "spinbot.rmse.1").unwrap(), &json!(2.0));
        let err = lookup(&r, "spinbot.r2").unwrap_err().to_string();
        assert!(err.contains("spinbot.r2"), "{err}");
        assert!(render(&json!([1]), Format::Shortest, Context::Prose).is_err());
    }

    #[test]
    fn outside_text_is_escaped_for_its_place() {
        let p = Context::Prose;
        let path = json!("a`b`<i>.txt");
        assert_eq!(render(&path, Format::Code, p).unwrap(), "``a`b`<i>.txt``");
        let name = render(&json!("$x$ | {{y}}"), Format::Text, p).unwrap();
        assert!(
            !name.contains('$') && !name.contains('|') && !name.contains("{{"),
            "{name}"
        );
        assert_eq!(render(&json!("  "), Format::Field, p).unwrap(), BLANK_FIELD);
        assert_eq!(
            render(&json!("Ada"), Format::Field, p).unwrap(),
            render(&json!("Ada"), Format::Text, p).unwrap()
        );
        assert!(render(&json!("x"), Format::Code, Context::Math).is_err());
        assert!(render(&json!(1.5), Format::Text, p).is_err());
        assert_eq!(Format::parse("code").unwrap(), Format::Code);
    }

    #[test]
    fn a_condition_is_a_boolean_and_anything_else_is_named() {
        let r = json!({"a": {"yes": true, "no": false, "n": 3, "s": "fine", "l": [1, 2],
                             "z": null, "t": {"b": true}}});
        assert!(condition(&r, "a.yes").unwrap());
        assert!(!condition(&r, "a.no").unwrap());
        for (key, found) in [
            ("a.n", "the number 3"),
            ("a.s", "the text \"fine\""),
            ("a.l", "a list"),
            ("a.z", "null"),
            ("a.t", "a table"),
        ] {
            let err = condition(&r, key).unwrap_err().to_string();
            assert!(
                err.contains(&format!("`{key}` is {found}")) && err.contains("`true` or `false`"),
                "{key}: {err}"
            );
        }
        let err = condition(&r, "a.nope").unwrap_err().to_string();
        assert!(err.contains("no value `a.nope`"), "{err}");
        let long = json!({"s": "x".repeat(100)});
        let err = condition(&long, "s").unwrap_err().to_string();
        assert!(err.ends_with(&format!("{:?}…", "x".repeat(40))), "{err}");
    }

    #[test]
    fn bad_format_is_rejected() {
        assert!(Format::parse(".3").is_ok());
        assert!(Format::parse("x3").is_err());
        assert!(Format::parse("s0").is_err());
    }
}

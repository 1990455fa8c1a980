//! Everything a report run produces, held in memory until the run succeeds.
//!
//! Stages add results (for `results.json`), figures (SVG + CSV) and tables
//! (Markdown) here; nothing touches the disk until every stage has finished,
//! so a failed computation leaves the previous book as it was.

use anyhow::{Context, Result};
use rlbook::report::plot::Figure;
use serde::Serialize;
use serde_json::{Map, Value};
use std::collections::BTreeMap;

/// A figure's entry in `results.json` `figures`.
#[derive(Debug, Clone, Serialize)]
pub struct FigureEntry {
    pub id: String,
    pub title: String,
    /// Path of the SVG, relative to `book/src/generated/`.
    pub svg: String,
    /// Path of the CSV, relative to `book/src/generated/`.
    pub csv: String,
    /// The CSV's header, `t` first.
    pub columns: Vec<String>,
    /// An animation's strip of frames, shown in print instead of it;
    /// relative to `book/src/generated/`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frames: Option<String>,
}

/// A list with more numbers than this is a time series, not a result.
pub const SERIES_LEN: usize = 200;

/// How many numbers a JSON value holds, all depths counted.
fn count_numbers(v: &Value) -> usize {
    match v {
        Value::Number(_) => 1,
        Value::Array(items) => items.iter().map(count_numbers).sum(),
        Value::Object(map) => map.values().map(count_numbers).sum(),
        _ => 0,
    }
}

/// Removes every array field holding more than [`SERIES_LEN`] numbers.
fn drop_series(v: &mut Value) {
    if let Value::Object(map) = v {
        map.retain(|_, field| !(field.is_array() && count_numbers(field) > SERIES_LEN));
        map.values_mut().for_each(drop_series);
    }
}

/// `value` as JSON without its time series, or an error naming the first
/// non-finite number in it (its dotted key below `key`).
fn checked_value(key: &str, value: &impl Serialize) -> Result<Value> {
    if let Some((path, x)) = first_non_finite(value) {
        let path = if path.is_empty() {
            key.to_string()
        } else {
            format!("{key}.{path}")
        };
        anyhow::bail!(
            "the result `{path}` is {x}, not a finite number: the computation broke down on \
             these data"
        );
    }
    let mut value = serde_json::to_value(value).with_context(|| format!("serializing `{key}`"))?;
    drop_series(&mut value);
    Ok(value)
}

/// The dotted path and value of the first NaN or infinite `f64` in `value`.
///
/// JSON has no NaN and writes it as `null`, like a missing value; TOML keeps
/// NaN and infinity as numbers, so `value` is serialized to a TOML value
/// tree (which leaves out `None` fields) and searched. A value TOML cannot
/// represent (a bare number or list, `None` inside a list) is not searched;
/// the stages' results are structs of numbers, strings, lists, optional
/// fields and unit enums, which it represents.
fn first_non_finite(value: &impl Serialize) -> Option<(String, f64)> {
    fn walk(v: &toml::Value, path: &mut Vec<String>) -> Option<(String, f64)> {
        match v {
            toml::Value::Float(x) if !x.is_finite() => Some((path.join("."), *x)),
            toml::Value::Array(items) => items.iter().enumerate().find_map(|(i, item)| {
                path.push(i.to_string());
                let found = walk(item, path);
                path.pop();
                found
            }),
            toml::Value::Table(table) => table.iter().find_map(|(k, item)| {
                path.push(k.clone());
                let found = walk(item, path);
                path.pop();
                found
            }),
            _ => None,
        }
    }
    let tree = toml::Value::try_from(value).ok()?;
    walk(&tree, &mut Vec::new())
}

/// The results, figures and files of one run.
#[derive(Default)]
pub struct Outputs {
    results: Map<String, Value>,
    figures: Vec<FigureEntry>,
    files: BTreeMap<String, Vec<u8>>,
}

impl Outputs {
    /// Puts a serializable value under `key` of `results.json`.
    ///
    /// Fields that hold a time series (more than [`SERIES_LEN`] numbers) are
    /// left out: they are the data of figures and live in the figures' CSV
    /// files, which keeps `results.json` small enough to read.
    ///
    /// A NaN or infinite number anywhere in `value` is an error naming its
    /// key: JSON would silently write it as `null`.
    pub fn result(&mut self, key: &str, value: impl Serialize) -> Result<()> {
        let value = checked_value(key, &value)?;
        self.results.insert(key.to_string(), value);
        Ok(())
    }

    /// Puts a serializable value under `field` of the section `key`, checked
    /// as [`Outputs::result`] checks.
    pub fn section_field(&mut self, key: &str, field: &str, value: impl Serialize) -> Result<()> {
        let value = checked_value(&format!("{key}.{field}"), &value)?;
        self.section(key).insert(field.to_string(), value);
        Ok(())
    }

    /// Marks the result at the dotted `key` as not computed, with the reason
    /// the book shows (see [`crate::placeholders::UNAVAILABLE`]).
    pub fn mark_unavailable(&mut self, key: &str, reason: &str) {
        let marker = serde_json::json!({ crate::placeholders::UNAVAILABLE: reason });
        match key.split_once('.') {
            Some((section, field)) => {
                self.section(section).insert(field.to_string(), marker);
            }
            None => {
                self.results.insert(key.to_string(), marker);
            }
        }
    }

    /// Mutable access to a section of `results.json` (created empty if needed).
    pub fn section(&mut self, key: &str) -> &mut Map<String, Value> {
        let entry = self
            .results
            .entry(key.to_string())
            .or_insert_with(|| Value::Object(Map::new()));
        if !entry.is_object() {
            *entry = Value::Object(Map::new());
        }
        entry.as_object_mut().expect("just made an object")
    }

    /// Renders a figure to `<id>.svg` and `<id>.csv` and lists it.
    pub fn figure(&mut self, figure: &Figure) -> Result<()> {
        let svg = figure
            .to_svg()
            .with_context(|| format!("figure `{}`", figure.id))?;
        self.svg_figure(figure, svg)
    }

    /// Lists a figure whose SVG was drawn by other means (a stick-figure strip,
    /// an animation): writes `svg` as `<id>.svg` and the columns of `data`
    /// (its id and title name the figure; its layers are ignored) as `<id>.csv`.
    pub fn svg_figure(&mut self, data: &Figure, svg: String) -> Result<()> {
        data.validate()
            .with_context(|| format!("figure `{}`", data.id))?;
        let mut columns = vec!["t".to_string()];
        columns.extend(data.columns.iter().map(|c| c.name.clone()));
        let entry = FigureEntry {
            id: data.id.clone(),
            title: data.title.clone(),
            svg: format!("{}.svg", data.id),
            csv: format!("{}.csv", data.id),
            columns,
            frames: None,
        };
        self.file(&entry.svg, svg.into_bytes());
        self.file(&entry.csv, data.to_csv().into_bytes());
        self.figures.push(entry);
        Ok(())
    }

    /// Lists an animation like [`Outputs::svg_figure`], with the strip of
    /// still frames that print shows instead, written as `<id>-frames.svg`.
    pub fn animation(&mut self, data: &Figure, svg: String, frames: String) -> Result<()> {
        self.svg_figure(data, svg)?;
        let name = format!("{}-frames.svg", data.id);
        self.file(&name, frames.into_bytes());
        if let Some(entry) = self.figures.last_mut() {
            entry.frames = Some(name);
        }
        Ok(())
    }

    /// Adds a file (a Markdown table, say) under `generated/`.
    pub fn file(&mut self, name: &str, bytes: Vec<u8>) {
        self.files.insert(name.to_string(), bytes);
    }

    /// Adds everything another stage produced. Sections present in both
    /// (`spinbot`, extended by the model comparison) are merged key by key.
    pub fn merge(&mut self, other: Outputs) {
        for (key, value) in other.results {
            match (self.results.get_mut(&key), value) {
                (Some(Value::Object(mine)), Value::Object(theirs)) => mine.extend(theirs),
                (_, value) => {
                    self.results.insert(key, value);
                }
            }
        }
        self.figures.extend(other.figures);
        self.files.extend(other.files);
    }

    /// The complete `results.json` value, figures included.
    pub fn results_json(&self) -> Result<Value> {
        let mut all = self.results.clone();
        all.insert("figures".into(), serde_json::to_value(&self.figures)?);
        Ok(Value::Object(all))
    }

    /// The `results.json` value and every file to write under `generated/`,
    /// `results.json` included.
    pub fn into_parts(self) -> Result<(Value, BTreeMap<String, Vec<u8>>)> {
        let results = self.results_json()?;
        let mut json = serde_json::to_string_pretty(&results)?;
        json.push('\n');
        let mut files = self.files;
        files.insert("results.json".into(), json.into_bytes());
        Ok((results, files))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn series_stay_out_of_results_but_short_lists_stay_in() {
        let mut out = Outputs::default();
        let long: Vec<f64> = vec![0.5; SERIES_LEN + 1];
        out.result(
            "x",
            json!({"theta": [1, 2, 3], "t": long, "inner": {"phi": [long, long], "g": 9.8}}),
        )
        .unwrap();
        let r = out.results_json().unwrap();
        assert_eq!(r["x"]["theta"], json!([1, 2, 3]));
        assert!(r["x"].get("t").is_none());
        assert!(r["x"]["inner"].get("phi").is_none());
        assert_eq!(r["x"]["inner"]["g"], json!(9.8));
        assert_eq!(r["figures"], json!([]));
    }

    #[test]
    fn a_non_finite_number_is_an_error_naming_its_key() {
        #[derive(Serialize)]
        struct Inner {
            r2: [f64; 3],
            truth: Option<f64>,
        }
        #[derive(Serialize)]
        enum Kind {
            Homework,
        }
        #[derive(Serialize)]
        struct Report {
            kind: Kind,
            fits: Vec<Inner>,
        }
        let mut out = Outputs::default();
        let fine = Report {
            kind: Kind::Homework,
            fits: vec![Inner {
                r2: [0.5, 1.0, 0.0],
                truth: None,
            }],
        };
        out.result("x", &fine).unwrap();
        let broken = Report {
            kind: Kind::Homework,
            fits: vec![
                Inner {
                    r2: [0.5, 1.0, 0.0],
                    truth: Some(2.0),
                },
                Inner {
                    r2: [0.5, f64::NAN, 0.0],
                    truth: None,
                },
            ],
        };
        let err = out.result("spinbot", &broken).unwrap_err().to_string();
        assert!(err.contains("`spinbot.fits.1.r2.1` is NaN"), "{err}");
        let err = out
            .section_field("spinbot", "forward", f64::INFINITY)
            .unwrap_err()
            .to_string();
        assert!(err.contains("`spinbot.forward` is inf"), "{err}");
    }

    #[test]
    fn unavailable_results_carry_their_reason() {
        let mut out = Outputs::default();
        out.result("spinbot", json!({"g": 9.8})).unwrap();
        out.mark_unavailable("spinbot.forward", "q3 is 0");
        out.mark_unavailable("pendulum", "no arm");
        let r = out.results_json().unwrap();
        assert_eq!(r["spinbot"]["forward"]["unavailable"], "q3 is 0");
        assert_eq!(r["spinbot"]["g"], json!(9.8));
        assert_eq!(r["pendulum"]["unavailable"], "no arm");
    }

    #[test]
    fn merging_joins_sections_and_keeps_order() {
        let mut a = Outputs::default();
        a.result("spinbot", json!({"g": 9.8})).unwrap();
        a.file("a.md", b"a".to_vec());
        let mut b = Outputs::default();
        b.section("spinbot").insert("models".into(), json!([1]));
        b.result("dmp", json!({"x": 1})).unwrap();
        b.file("b.md", b"b".to_vec());
        a.merge(b);
        let r = a.results_json().unwrap();
        assert_eq!(r["spinbot"], json!({"g": 9.8, "models": [1]}));
        assert_eq!(r["dmp"]["x"], json!(1));
        assert_eq!(a.into_parts().unwrap().1.len(), 3);
    }
}

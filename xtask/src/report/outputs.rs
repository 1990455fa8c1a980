//! Everything a report run produces, held in memory until the run succeeds.
//!
//! Stages add results (for `results.json`), figures (SVG + CSV) and tables
//! (Markdown) here; nothing touches the disk until every stage has finished,
//! so a failed computation leaves the previous book as it was.

use crate::exhibits::plot::Figure;
use crate::exhibits::{Drawing, Exhibits};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::collections::BTreeMap;

/// A figure's entry in `results.json` `figures`, written by the run and
/// read by the preprocessor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FigureEntry {
    pub id: String,
    pub title: String,
    /// What the figure shows, in numbers: its image's text alternative
    /// ([`Figure::description`]).
    pub alt: String,
    /// Path of the SVG, relative to `book/src/generated/`.
    pub svg: String,
    /// Path of the CSV, relative to `book/src/generated/`.
    pub csv: String,
    /// The CSV's header, `t` first.
    pub columns: Vec<String>,
    /// An animation's strip of frames, shown in print instead of it;
    /// relative to `book/src/generated/`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frames: Option<String>,
}

/// `value` as JSON, or an error naming the first non-finite number in it
/// (its dotted key below `key`).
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
    serde_json::to_value(value).with_context(|| format!("serializing `{key}`"))
}

/// The dotted path and value of the first NaN or infinite `f64` in `value`.
///
/// JSON has no NaN and writes it as `null`, like a missing value, so the
/// search cannot read the JSON: `value` is serialized into [`NonFinite`],
/// which sees every number and stops at the first that is not finite. The
/// path names struct fields, map keys, list indices and enum variants, as
/// the JSON nests them; `None` is passed over.
fn first_non_finite(value: &impl Serialize) -> Option<(String, f64)> {
    match value.serialize(&mut NonFinite { path: Vec::new() }) {
        Err(Stop::Found(path, x)) => Some((path, x)),
        Ok(()) | Err(Stop::Unserializable(_)) => None,
    }
}

/// A serializer that writes nothing: it walks a value and stops with
/// [`Stop::Found`] at its first non-finite float.
struct NonFinite {
    /// The keys and indices from the value's root to where it is.
    path: Vec<String>,
}

/// Why [`NonFinite`] stopped.
#[derive(Debug)]
enum Stop {
    /// A non-finite float, at its dotted path.
    Found(String, f64),
    /// The value's own `Serialize` failed; serializing it to JSON will say why.
    Unserializable(String),
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stop::Found(path, x) => write!(f, "`{path}` is {x}"),
            Stop::Unserializable(why) => f.write_str(why),
        }
    }
}

impl std::error::Error for Stop {}

impl serde::ser::Error for Stop {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        Stop::Unserializable(msg.to_string())
    }
}

impl NonFinite {
    /// Walks `value` one step further down, at `key`.
    fn below<T: Serialize + ?Sized>(&mut self, key: String, value: &T) -> Result<(), Stop> {
        self.path.push(key);
        value.serialize(&mut *self)?;
        self.path.pop();
        Ok(())
    }
}

/// The methods of a serializer for values that hold no number.
macro_rules! ignore {
    ($($method:ident($($t:ty),*);)*) => {
        $(fn $method(self, $(_: $t),*) -> Result<(), Stop> {
            Ok(())
        })*
    };
}

impl<'a> serde::Serializer for &'a mut NonFinite {
    type Ok = ();
    type Error = Stop;
    type SerializeSeq = Items<'a>;
    type SerializeTuple = Items<'a>;
    type SerializeTupleStruct = Items<'a>;
    type SerializeTupleVariant = Items<'a>;
    type SerializeMap = Items<'a>;
    type SerializeStruct = Items<'a>;
    type SerializeStructVariant = Items<'a>;

    ignore! {
        serialize_bool(bool); serialize_i8(i8); serialize_i16(i16); serialize_i32(i32);
        serialize_i64(i64); serialize_i128(i128); serialize_u8(u8); serialize_u16(u16);
        serialize_u32(u32); serialize_u64(u64); serialize_u128(u128); serialize_char(char);
        serialize_str(&str); serialize_bytes(&[u8]); serialize_none(); serialize_unit();
        serialize_unit_struct(&'static str);
        serialize_unit_variant(&'static str, u32, &'static str);
    }

    fn serialize_f32(self, x: f32) -> Result<(), Stop> {
        self.serialize_f64(f64::from(x))
    }

    fn serialize_f64(self, x: f64) -> Result<(), Stop> {
        if x.is_finite() {
            Ok(())
        } else {
            Err(Stop::Found(self.path.join("."), x))
        }
    }

    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<(), Stop> {
        value.serialize(self)
    }

    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        value: &T,
    ) -> Result<(), Stop> {
        value.serialize(self)
    }

    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        value: &T,
    ) -> Result<(), Stop> {
        self.below(variant.to_string(), value)
    }

    fn serialize_seq(self, _: Option<usize>) -> Result<Items<'a>, Stop> {
        Ok(Items::new(self, false))
    }

    fn serialize_tuple(self, _: usize) -> Result<Items<'a>, Stop> {
        Ok(Items::new(self, false))
    }

    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Items<'a>, Stop> {
        Ok(Items::new(self, false))
    }

    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Items<'a>, Stop> {
        self.path.push(variant.to_string());
        Ok(Items::new(self, true))
    }

    fn serialize_map(self, _: Option<usize>) -> Result<Items<'a>, Stop> {
        Ok(Items::new(self, false))
    }

    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Items<'a>, Stop> {
        Ok(Items::new(self, false))
    }

    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Items<'a>, Stop> {
        self.path.push(variant.to_string());
        Ok(Items::new(self, true))
    }
}

/// The elements, entries or fields of one list, map or struct being walked.
struct Items<'a> {
    walker: &'a mut NonFinite,
    /// The next element's index.
    index: usize,
    /// The key of the map entry whose value comes next.
    key: String,
    /// Whether the path holds an enum variant's name, taken off at the end.
    in_variant: bool,
}

impl<'a> Items<'a> {
    fn new(walker: &'a mut NonFinite, in_variant: bool) -> Self {
        Items {
            walker,
            index: 0,
            key: String::new(),
            in_variant,
        }
    }

    fn element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Stop> {
        self.index += 1;
        self.walker.below((self.index - 1).to_string(), value)
    }

    fn end(self) -> Result<(), Stop> {
        if self.in_variant {
            self.walker.path.pop();
        }
        Ok(())
    }
}

/// Implements the serde traits of [`Items`] that walk elements by index.
macro_rules! elements {
    ($($tr:ident :: $method:ident),*) => {$(
        impl serde::ser::$tr for Items<'_> {
            type Ok = ();
            type Error = Stop;
            fn $method<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Stop> {
                self.element(value)
            }
            fn end(self) -> Result<(), Stop> {
                Items::end(self)
            }
        }
    )*};
}

elements!(
    SerializeSeq::serialize_element,
    SerializeTuple::serialize_element,
    SerializeTupleStruct::serialize_field,
    SerializeTupleVariant::serialize_field
);

/// Implements the serde traits of [`Items`] that walk named fields.
macro_rules! fields {
    ($($tr:ident),*) => {$(
        impl serde::ser::$tr for Items<'_> {
            type Ok = ();
            type Error = Stop;
            fn serialize_field<T: Serialize + ?Sized>(
                &mut self,
                key: &'static str,
                value: &T,
            ) -> Result<(), Stop> {
                self.walker.below(key.to_string(), value)
            }
            fn end(self) -> Result<(), Stop> {
                Items::end(self)
            }
        }
    )*};
}

fields!(SerializeStruct, SerializeStructVariant);

impl serde::ser::SerializeMap for Items<'_> {
    type Ok = ();
    type Error = Stop;

    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), Stop> {
        // A key is written as JSON writes it: a string as itself.
        self.key = match serde_json::to_value(key) {
            Ok(Value::String(key)) => key,
            Ok(key) => key.to_string(),
            Err(e) => return Err(Stop::Unserializable(e.to_string())),
        };
        Ok(())
    }

    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Stop> {
        self.walker.below(std::mem::take(&mut self.key), value)
    }

    fn end(self) -> Result<(), Stop> {
        Items::end(self)
    }
}

/// What the book is built from: the values of `results.json` (its
/// `figures` list included, as the file has it) and the figures, typed.
#[derive(Debug, Clone)]
pub struct Results {
    /// The whole `results.json`.
    pub values: Value,
    /// Its `figures`.
    pub figures: Vec<FigureEntry>,
}

impl Results {
    /// Parses the text of a `results.json`; `file` names it in errors.
    pub fn from_json(text: &str, file: &str) -> Result<Results> {
        let values: Value =
            serde_json::from_str(text).with_context(|| format!("{file} is not valid JSON"))?;
        let figures = match values.get("figures") {
            Some(f) => serde_json::from_value(f.clone())
                .with_context(|| format!("{file}: the list `figures`"))?,
            None => Vec::new(),
        };
        Ok(Results { values, figures })
    }
}

/// The results, figures and files of one run. Serialized (by the stage
/// cache) without its files, which [`Outputs::files`] lists.
#[derive(Default, Serialize, Deserialize)]
pub struct Outputs {
    results: Map<String, Value>,
    figures: Vec<FigureEntry>,
    #[serde(skip)]
    files: BTreeMap<String, Vec<u8>>,
    /// Values left for a section that several stages fill, by part name;
    /// not in `results.json` until [`Outputs::take_part`] hands them to the
    /// code that builds the section.
    parts: Map<String, Value>,
}

/// The keys of several JSON objects in one object, as `#[serde(flatten)]`
/// would put them; a key two of them hold is an error naming it and
/// `section`.
pub fn merged_objects(section: &str, objects: impl IntoIterator<Item = Value>) -> Result<Value> {
    let mut all = Map::new();
    for object in objects {
        let Value::Object(fields) = object else {
            anyhow::bail!("a part of `{section}` is not a JSON object");
        };
        for (key, value) in fields {
            if all.insert(key.clone(), value).is_some() {
                anyhow::bail!("two parts of `{section}` both hold `{key}`");
            }
        }
    }
    Ok(Value::Object(all))
}

impl Outputs {
    /// Puts a serializable value under `key` of `results.json` (the
    /// reports leave their time series out of it: those are the data of
    /// figures and live in the figures' CSV files).
    ///
    /// A NaN or infinite number anywhere in `value` is an error naming its
    /// key: JSON would silently write it as `null`.
    pub fn result(&mut self, key: &str, value: impl Serialize) -> Result<()> {
        let value = checked_value(key, &value)?;
        self.results.insert(key.to_string(), value);
        Ok(())
    }

    /// Puts `value` under `key` of `results.json` with the chapter's words
    /// about it laid over it ([`crate::exhibits::overlay`]); checked as in
    /// [`Outputs::result`].
    pub fn result_with_words(
        &mut self,
        key: &str,
        value: impl Serialize,
        words: Value,
    ) -> Result<()> {
        let mut value = serde_json::to_value(value)?;
        crate::exhibits::overlay(&mut value, words);
        self.result(key, value)
    }

    /// Puts a value that is already JSON under `key` of `results.json`,
    /// unchecked: it is built from parts, checked when they were left.
    pub fn result_value(&mut self, key: &str, value: Value) {
        self.results.insert(key.to_string(), value);
    }

    /// Leaves a value for a section that several stages fill, under the part
    /// `name`; as in [`Outputs::result`], a non-finite number is an error,
    /// and it names the number's key below `section`, where it will stand.
    pub fn part(&mut self, name: &str, section: &str, value: impl Serialize) -> Result<()> {
        let value = checked_value(section, &value)?;
        self.parts.insert(name.to_string(), value);
        Ok(())
    }

    /// Takes the part `name` out again (`None` if no stage left it).
    pub fn take_part(&mut self, name: &str) -> Option<Value> {
        self.parts.remove(name)
    }

    /// Marks the result at the dotted `key` as not computed, with the reason
    /// the book shows (see [`crate::book::placeholders::UNAVAILABLE`]).
    pub fn mark_unavailable(&mut self, key: &str, reason: &str) {
        let marker = serde_json::json!({ crate::book::placeholders::UNAVAILABLE: reason });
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
        self.listed(figure, svg, None)
    }

    /// Writes a drawing's SVG as `<id>.svg`, its data as `<id>.csv` and, for
    /// an animation, the strip of still frames that print shows instead as
    /// `<id>-frames.svg`, and lists it.
    pub fn drawing(&mut self, drawing: &Drawing) -> Result<()> {
        let frames = drawing.frames.as_ref().map(|frames| {
            let name = format!("{}-frames.svg", drawing.data.id);
            self.file(&name, frames.clone().into_bytes());
            name
        });
        self.listed(&drawing.data, drawing.svg.clone(), frames)
    }

    /// Writes every figure, drawing and table of a report.
    pub fn exhibits(&mut self, exhibits: &Exhibits) -> Result<()> {
        for figure in &exhibits.figures {
            self.figure(figure)?;
        }
        for drawing in &exhibits.drawings {
            self.drawing(drawing)?;
        }
        for table in &exhibits.tables {
            self.file(
                &format!("{}.md", table.id),
                table.to_markdown().into_bytes(),
            );
        }
        Ok(())
    }

    /// Writes `svg` and the columns of `data` as CSV, and lists the figure.
    fn listed(&mut self, data: &Figure, svg: String, frames: Option<String>) -> Result<()> {
        data.validate()
            .with_context(|| format!("figure `{}`", data.id))?;
        let mut columns = vec!["t".to_string()];
        columns.extend(data.columns.iter().map(|c| c.name.clone()));
        let entry = FigureEntry {
            id: data.id.clone(),
            title: data.title.clone(),
            alt: data.description(),
            svg: format!("{}.svg", data.id),
            csv: format!("{}.csv", data.id),
            columns,
            frames,
        };
        self.file(&entry.svg, svg.into_bytes());
        self.file(&entry.csv, data.to_csv().into_bytes());
        self.figures.push(entry);
        Ok(())
    }

    /// Adds a file (a Markdown table, say) under `generated/`.
    pub fn file(&mut self, name: &str, bytes: Vec<u8>) {
        self.files.insert(name.to_string(), bytes);
    }

    /// The files added so far, by name under `generated/`.
    pub fn files(&self) -> &BTreeMap<String, Vec<u8>> {
        &self.files
    }

    /// Adds everything another stage produced (each result key has one
    /// stage that writes it).
    pub fn merge(&mut self, other: Outputs) {
        self.results.extend(other.results);
        self.figures.extend(other.figures);
        self.files.extend(other.files);
        self.parts.extend(other.parts);
    }

    /// The complete `results.json` value, figures included.
    pub fn results_json(&self) -> Result<Value> {
        let mut all = self.results.clone();
        all.insert("figures".into(), serde_json::to_value(&self.figures)?);
        Ok(Value::Object(all))
    }

    /// The results and every file to write under `generated/`,
    /// `results.json` included.
    pub fn into_parts(self) -> Result<(Results, BTreeMap<String, Vec<u8>>)> {
        let values = self.results_json()?;
        let mut json = serde_json::to_string_pretty(&values)?;
        json.push('\n');
        let mut files = self.files;
        files.insert("results.json".into(), json.into_bytes());
        let results = Results {
            values,
            figures: self.figures,
        };
        Ok((results, files))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn results_keep_every_field_however_long() {
        let mut out = Outputs::default();
        let long: Vec<f64> = vec![0.5; 201];
        out.result("x", json!({"theta": [1, 2, 3], "t": long}))
            .unwrap();
        let r = out.results_json().unwrap();
        assert_eq!(r["x"]["theta"], json!([1, 2, 3]));
        assert_eq!(r["x"]["t"].as_array().map(Vec::len), Some(201));
        assert_eq!(r["figures"], json!([]));
    }

    #[test]
    fn a_drawing_is_listed_with_its_data_and_its_frames() {
        let data = Figure::new("anim", "An arm", "t [s]", "q [rad]", vec![0.0, 1.0])
            .data("q1", vec![0.5, -0.5]);
        let mut out = Outputs::default();
        out.drawing(&Drawing {
            data,
            svg: "<svg/>".into(),
            frames: Some("<svg>frames</svg>".into()),
        })
        .unwrap();
        let (results, files) = out.into_parts().unwrap();
        let entry = &results.figures[0];
        assert_eq!(entry.columns, ["t", "q1"]);
        assert_eq!(entry.frames.as_deref(), Some("anim-frames.svg"));
        assert_eq!(files["anim.svg"], b"<svg/>");
        assert_eq!(files["anim-frames.svg"], b"<svg>frames</svg>");
        assert!(String::from_utf8_lossy(&files["anim.csv"]).contains("0.5"));
        let json = String::from_utf8(files["results.json"].clone()).unwrap();
        let back = Results::from_json(&json, "results.json").unwrap();
        assert_eq!(&back.figures, &results.figures);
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
            .result("spinbot", json!({"forward": 1.0}))
            .and_then(|()| out.result("forward", [f64::INFINITY]))
            .unwrap_err()
            .to_string();
        assert!(err.contains("`forward.0` is inf"), "{err}");
    }

    #[test]
    fn a_non_finite_number_beside_a_missing_value_is_found() {
        #[derive(Serialize)]
        struct Summary {
            settle_time: Vec<Option<f64>>,
            overshoot: f64,
        }
        #[derive(Serialize)]
        enum Fit {
            Linear { slope: f64 },
        }
        let mut out = Outputs::default();
        let beside = Summary {
            settle_time: vec![Some(0.4), None],
            overshoot: f64::NAN,
        };
        let err = out.result("dmp", &beside).unwrap_err().to_string();
        assert!(err.contains("`dmp.overshoot` is NaN"), "{err}");
        let inside = Summary {
            settle_time: vec![None, Some(f64::NEG_INFINITY)],
            overshoot: 0.1,
        };
        let err = out.result("dmp", &inside).unwrap_err().to_string();
        assert!(err.contains("`dmp.settle_time.1` is -inf"), "{err}");
        let fits = BTreeMap::from([("q1", Fit::Linear { slope: f64::NAN })]);
        let err = out.result("fits", &fits).unwrap_err().to_string();
        assert!(err.contains("`fits.q1.Linear.slope` is NaN"), "{err}");
        out.result("dmp", vec![Some(1.0), None]).unwrap();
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
    fn merging_keeps_every_stages_results_and_files() {
        let mut a = Outputs::default();
        a.result("spinbot", json!({"g": 9.8})).unwrap();
        a.file("a.md", b"a".to_vec());
        let mut b = Outputs::default();
        b.result("dmp", json!({"x": 1})).unwrap();
        b.file("b.md", b"b".to_vec());
        a.merge(b);
        let r = a.results_json().unwrap();
        assert_eq!(r["spinbot"], json!({"g": 9.8}));
        assert_eq!(r["dmp"]["x"], json!(1));
        assert_eq!(a.into_parts().unwrap().1.len(), 3);
    }
}

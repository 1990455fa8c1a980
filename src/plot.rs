//! Figures of the report: line plots as SVG, and the data behind them as CSV.
//!
//! Every figure the homework asks for (forces per joint in 2.1 f, DMP
//! reproductions in 2.2 c–e, ProMP distributions in 2.2 f–i) is one
//! [`Figure`]: a shared time axis, named data columns, and layers that draw
//! those columns (lines, ±kσ bands, horizontal reference levels, markers).
//! The same columns are written as CSV, so a reader can re-plot any figure.
//! Rendering is pure (SVG into a `String`) and needs no system fonts.

use plotters::prelude::*;
use plotters::series::DashedLineSeries;
use std::fmt;

/// A figure: time axis, data columns and what to draw of them.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Stable identifier, used for file names and cross-references.
    pub id: String,
    /// Caption and plot title.
    pub title: String,
    /// Horizontal axis label, with unit.
    pub x_label: String,
    /// Vertical axis label, with unit.
    pub y_label: String,
    /// The horizontal coordinate of every row (the CSV's `t` column).
    pub t: Vec<f64>,
    /// Data columns, one value per entry of `t`.
    pub columns: Vec<Column>,
    /// What is drawn, in drawing order.
    pub layers: Vec<Layer>,
}

/// A named column of data.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    pub name: String,
    pub values: Vec<f64>,
}

/// How a line is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Style {
    /// Index into the colour palette; `None` draws light grey (for many thin lines).
    pub color: Option<usize>,
    /// Stroke width in pixels.
    pub width: u32,
    /// Dashed rather than solid.
    pub dashed: bool,
}

impl Style {
    /// A solid line in palette colour `color`.
    pub fn solid(color: usize) -> Self {
        Style {
            color: Some(color),
            width: 2,
            dashed: false,
        }
    }
    /// A dashed line in palette colour `color`.
    pub fn dashed(color: usize) -> Self {
        Style {
            dashed: true,
            ..Style::solid(color)
        }
    }
    /// A thin grey line, for one of many demonstrations.
    pub fn faint() -> Self {
        Style {
            color: None,
            width: 1,
            dashed: false,
        }
    }
}

/// One drawing layer of a figure.
#[derive(Debug, Clone, PartialEq)]
pub enum Layer {
    /// Draws column `column` against `t`.
    Line {
        column: String,
        label: Option<String>,
        style: Style,
    },
    /// Shades `center ± k·half_width` (both columns).
    Band {
        center: String,
        half_width: String,
        k: f64,
        label: Option<String>,
        color: usize,
    },
    /// A horizontal reference line (a goal, say), over the whole axis.
    Level {
        y: f64,
        label: Option<String>,
        style: Style,
    },
    /// A dot at every value of a column (drawn over its line; no legend entry).
    Points { column: String, color: usize },
    /// A single marked point (a via point, say).
    Marker {
        x: f64,
        y: f64,
        label: Option<String>,
        color: usize,
    },
}

/// Why a figure cannot be drawn.
#[derive(Debug, Clone, PartialEq)]
pub enum PlotError {
    /// A column's length differs from the time axis.
    Length {
        column: String,
        len: usize,
        expected: usize,
    },
    /// A layer names a column that does not exist.
    UnknownColumn(String),
    /// A value to draw is NaN or infinite.
    NotFinite { column: String, index: usize },
    /// Two columns share a name.
    DuplicateColumn(String),
    /// The drawing backend failed.
    Backend(String),
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlotError::Length {
                column,
                len,
                expected,
            } => write!(
                f,
                "column `{column}` has {len} values but the time axis has {expected}"
            ),
            PlotError::UnknownColumn(c) => write!(f, "no column named `{c}`"),
            PlotError::NotFinite { column, index } => {
                write!(f, "column `{column}` is not finite at row {index}")
            }
            PlotError::DuplicateColumn(c) => write!(f, "two columns are named `{c}`"),
            PlotError::Backend(e) => write!(f, "drawing failed: {e}"),
        }
    }
}

impl std::error::Error for PlotError {}

/// Colour-blind-safe palette (Okabe and Ito), darkest first.
const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 0, 0),
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
];
/// A closed interval `(low, high)` of one axis.
type Range = (f64, f64);

const FAINT: RGBColor = RGBColor(170, 170, 170);

/// The two pieces of a legend's 20 px line sample: touching for a solid
/// line, with a gap for a dashed one.
fn legend_pieces(dashed: bool) -> [(i32, i32); 2] {
    if dashed {
        [(0, 8), (12, 20)]
    } else {
        [(0, 10), (10, 20)]
    }
}

fn color(c: Option<usize>) -> RGBColor {
    c.map_or(FAINT, |i| PALETTE[i % PALETTE.len()])
}

impl Figure {
    /// An empty figure over the time axis `t`.
    pub fn new(id: &str, title: &str, x_label: &str, y_label: &str, t: Vec<f64>) -> Self {
        Figure {
            id: id.to_string(),
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            t,
            columns: Vec::new(),
            layers: Vec::new(),
        }
    }

    /// Adds a data column that is written to the CSV but not drawn by itself.
    pub fn data(mut self, name: &str, values: Vec<f64>) -> Self {
        self.columns.push(Column {
            name: name.to_string(),
            values,
        });
        self
    }

    /// Adds a column and draws it as a line with a legend entry.
    pub fn line(self, name: &str, values: Vec<f64>, label: &str, style: Style) -> Self {
        self.data(name, values).draw(name, Some(label), style)
    }

    /// Draws an existing column; `label` `None` keeps it out of the legend.
    pub fn draw(mut self, column: &str, label: Option<&str>, style: Style) -> Self {
        self.layers.push(Layer::Line {
            column: column.to_string(),
            label: label.map(str::to_string),
            style,
        });
        self
    }

    /// Shades `center ± k·half_width` between two existing columns.
    pub fn band(
        mut self,
        center: &str,
        half_width: &str,
        k: f64,
        label: &str,
        color: usize,
    ) -> Self {
        self.layers.push(Layer::Band {
            center: center.to_string(),
            half_width: half_width.to_string(),
            k,
            label: Some(label.to_string()),
            color,
        });
        self
    }

    /// Draws a horizontal reference line at `y`.
    pub fn level(mut self, y: f64, label: &str, style: Style) -> Self {
        self.layers.push(Layer::Level {
            y,
            label: Some(label.to_string()),
            style,
        });
        self
    }

    /// Puts a dot on every value of an existing column (for a few discrete
    /// points, such as one value per model).
    pub fn points(mut self, column: &str, color: usize) -> Self {
        self.layers.push(Layer::Points {
            column: column.to_string(),
            color,
        });
        self
    }

    /// Marks the point `(x, y)`.
    pub fn marker(mut self, x: f64, y: f64, label: &str, color: usize) -> Self {
        self.layers.push(Layer::Marker {
            x,
            y,
            label: Some(label.to_string()),
            color,
        });
        self
    }

    /// The column called `name`.
    pub fn column(&self, name: &str) -> Result<&[f64], PlotError> {
        self.columns
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.values.as_slice())
            .ok_or_else(|| PlotError::UnknownColumn(name.to_string()))
    }

    /// Checks lengths, names and finiteness of everything that is drawn.
    pub fn validate(&self) -> Result<(), PlotError> {
        for (i, c) in self.columns.iter().enumerate() {
            if c.values.len() != self.t.len() {
                return Err(PlotError::Length {
                    column: c.name.clone(),
                    len: c.values.len(),
                    expected: self.t.len(),
                });
            }
            if c.name == "t" || self.columns[..i].iter().any(|o| o.name == c.name) {
                return Err(PlotError::DuplicateColumn(c.name.clone()));
            }
            if let Some(index) = c.values.iter().position(|v| !v.is_finite()) {
                return Err(PlotError::NotFinite {
                    column: c.name.clone(),
                    index,
                });
            }
        }
        if let Some(index) = self.t.iter().position(|v| !v.is_finite()) {
            return Err(PlotError::NotFinite {
                column: "t".to_string(),
                index,
            });
        }
        for layer in &self.layers {
            match layer {
                Layer::Line { column, .. } | Layer::Points { column, .. } => {
                    self.column(column)?;
                }
                Layer::Band {
                    center, half_width, ..
                } => {
                    self.column(center)?;
                    self.column(half_width)?;
                }
                Layer::Level { .. } | Layer::Marker { .. } => {}
            }
        }
        Ok(())
    }

    /// The CSV: a header row `t,<columns...>`, then one row per time.
    ///
    /// Numbers are written in Rust's shortest round-trip form, so the file
    /// holds exactly the values that were plotted.
    pub fn to_csv(&self) -> String {
        let mut out = String::from("t");
        for c in &self.columns {
            out.push(',');
            out.push_str(&c.name);
        }
        out.push('\n');
        for (k, t) in self.t.iter().enumerate() {
            out.push_str(&t.to_string());
            for c in &self.columns {
                out.push(',');
                out.push_str(&c.values[k].to_string());
            }
            out.push('\n');
        }
        out
    }

    /// Bounds of everything drawn, padded by 5 % vertically.
    fn ranges(&self) -> Result<(Range, Range), PlotError> {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        let mut see = |v: f64| {
            lo = lo.min(v);
            hi = hi.max(v);
        };
        for layer in &self.layers {
            match layer {
                Layer::Line { column, .. } | Layer::Points { column, .. } => {
                    self.column(column)?.iter().for_each(|&v| see(v))
                }
                Layer::Band {
                    center,
                    half_width,
                    k,
                    ..
                } => {
                    let c = self.column(center)?;
                    let h = self.column(half_width)?;
                    for (c, h) in c.iter().zip(h) {
                        see(c - k * h);
                        see(c + k * h);
                    }
                }
                Layer::Level { y, .. } => see(*y),
                Layer::Marker { y, .. } => see(*y),
            }
        }
        if !lo.is_finite() {
            (lo, hi) = (-1.0, 1.0);
        }
        let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 };
        let t0 = self.t.first().copied().unwrap_or(0.0);
        let t1 = self.t.last().copied().unwrap_or(1.0).max(t0 + f64::EPSILON);
        Ok(((t0, t1), (lo - pad, hi + pad)))
    }

    /// The corner of the plot where the legend hides the fewest drawn points.
    fn legend_corner(&self, (t0, t1): Range, (y0, y1): Range) -> SeriesLabelPosition {
        // The legend box covers roughly this share of the plot in each direction.
        let (w, h) = (0.32 * (t1 - t0), 0.3 * (y1 - y0));
        let corners = [
            (SeriesLabelPosition::UpperRight, t1 - w, y1 - h),
            (SeriesLabelPosition::UpperLeft, t0, y1 - h),
            (SeriesLabelPosition::LowerRight, t1 - w, y0),
            (SeriesLabelPosition::LowerLeft, t0, y0),
        ];
        let mut counts = [0usize; 4];
        for layer in &self.layers {
            let mut count = |t: f64, y: f64| {
                for (i, (_, ct, cy)) in corners.iter().enumerate() {
                    if (*ct..=*ct + w).contains(&t) && (*cy..=*cy + h).contains(&y) {
                        counts[i] += 1;
                    }
                }
            };
            match layer {
                Layer::Line { column, .. } | Layer::Points { column, .. } => {
                    if let Ok(values) = self.column(column) {
                        self.t.iter().zip(values).for_each(|(&t, &y)| count(t, y));
                    }
                }
                Layer::Band {
                    center,
                    half_width,
                    k,
                    ..
                } => {
                    if let (Ok(c), Ok(hw)) = (self.column(center), self.column(half_width)) {
                        for ((&t, &m), &s) in self.t.iter().zip(c).zip(hw) {
                            count(t, m + k * s);
                            count(t, m - k * s);
                            count(t, m);
                        }
                    }
                }
                Layer::Level { y, .. } => {
                    self.t.iter().step_by(10).for_each(|&t| count(t, *y));
                }
                Layer::Marker { x, y, .. } => {
                    // A marker must stay visible: weigh it heavily.
                    for _ in 0..1000 {
                        count(*x, *y);
                    }
                }
            }
        }
        let best = (0..4).min_by_key(|&i| counts[i]).unwrap_or(0);
        corners[best].0.clone()
    }

    /// Draws the figure as an SVG document of 860 × 480 pixels.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        self.validate()?;
        let ((t0, t1), (y0, y1)) = self.ranges()?;
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (860, 480)).into_drawing_area();
            let backend = |e: &dyn fmt::Display| PlotError::Backend(e.to_string());
            root.fill(&WHITE).map_err(|e| backend(&e))?;
            let mut chart = ChartBuilder::on(&root)
                .caption(&self.title, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(44)
                .y_label_area_size(64)
                .build_cartesian_2d(t0..t1, y0..y1)
                .map_err(|e| backend(&e))?;
            chart
                .configure_mesh()
                .x_desc(&self.x_label)
                .y_desc(&self.y_label)
                .light_line_style(RGBColor(235, 235, 235))
                .label_style(("sans-serif", 14))
                .axis_desc_style(("sans-serif", 15))
                .draw()
                .map_err(|e| backend(&e))?;

            for layer in &self.layers {
                match layer {
                    Layer::Line {
                        column,
                        label,
                        style,
                    } => {
                        let values = self.column(column)?;
                        let points: Vec<(f64, f64)> =
                            self.t.iter().copied().zip(values.iter().copied()).collect();
                        let shape = color(style.color).stroke_width(style.width);
                        let anno = if style.dashed {
                            chart
                                .draw_series(DashedLineSeries::new(points, 8, 5, shape))
                                .map_err(|e| backend(&e))?
                        } else {
                            chart
                                .draw_series(LineSeries::new(points, shape))
                                .map_err(|e| backend(&e))?
                        };
                        if let Some(label) = label {
                            let [a, b] = legend_pieces(style.dashed);
                            anno.label(label).legend(move |(x, y)| {
                                EmptyElement::at((x, y))
                                    + PathElement::new(vec![(a.0, 0), (a.1, 0)], shape)
                                    + PathElement::new(vec![(b.0, 0), (b.1, 0)], shape)
                            });
                        }
                    }
                    Layer::Band {
                        center,
                        half_width,
                        k,
                        label,
                        color: c,
                    } => {
                        let c_vals = self.column(center)?;
                        let h = self.column(half_width)?;
                        let fill = color(Some(*c)).mix(0.22);
                        let mut outline: Vec<(f64, f64)> = self
                            .t
                            .iter()
                            .zip(c_vals.iter().zip(h))
                            .map(|(&t, (&m, &s))| (t, m + k * s))
                            .collect();
                        outline.extend(
                            self.t
                                .iter()
                                .zip(c_vals.iter().zip(h))
                                .rev()
                                .map(|(&t, (&m, &s))| (t, m - k * s)),
                        );
                        let anno = chart
                            .draw_series(std::iter::once(Polygon::new(outline, fill.filled())))
                            .map_err(|e| backend(&e))?;
                        if let Some(label) = label {
                            anno.label(label).legend(move |(x, y)| {
                                Rectangle::new([(x, y - 5), (x + 20, y + 5)], fill.filled())
                            });
                        }
                    }
                    Layer::Level { y, label, style } => {
                        let shape = color(style.color).stroke_width(style.width);
                        let anno = chart
                            .draw_series(DashedLineSeries::new(
                                vec![(t0, *y), (t1, *y)],
                                4,
                                4,
                                shape,
                            ))
                            .map_err(|e| backend(&e))?;
                        if let Some(label) = label {
                            let [a, b] = legend_pieces(true);
                            anno.label(label).legend(move |(x, y)| {
                                EmptyElement::at((x, y))
                                    + PathElement::new(vec![(a.0, 0), (a.1, 0)], shape)
                                    + PathElement::new(vec![(b.0, 0), (b.1, 0)], shape)
                            });
                        }
                    }
                    Layer::Points { column, color: c } => {
                        let style = color(Some(*c)).filled();
                        let values = self.column(column)?;
                        chart
                            .draw_series(
                                self.t
                                    .iter()
                                    .zip(values)
                                    .map(|(&x, &y)| Circle::new((x, y), 4, style)),
                            )
                            .map_err(|e| backend(&e))?;
                    }
                    Layer::Marker {
                        x,
                        y,
                        label,
                        color: c,
                    } => {
                        let style = color(Some(*c)).filled();
                        let anno = chart
                            .draw_series(std::iter::once(Circle::new((*x, *y), 5, style)))
                            .map_err(|e| backend(&e))?;
                        if let Some(label) = label {
                            anno.label(label)
                                .legend(move |(x, y)| Circle::new((x + 10, y), 5, style));
                        }
                    }
                }
            }
            if self.layers.iter().any(|l| match l {
                Layer::Points { .. } => false,
                Layer::Line { label, .. }
                | Layer::Band { label, .. }
                | Layer::Level { label, .. }
                | Layer::Marker { label, .. } => label.is_some(),
            }) {
                chart
                    .configure_series_labels()
                    .position(self.legend_corner((t0, t1), (y0, y1)))
                    .background_style(WHITE.mix(0.85))
                    .border_style(RGBColor(200, 200, 200))
                    .label_font(("sans-serif", 14))
                    .draw()
                    .map_err(|e| backend(&e))?;
            }
            root.present().map_err(|e| backend(&e))?;
        }
        Ok(svg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demo() -> Figure {
        let t: Vec<f64> = (0..50).map(|k| k as f64 * 0.1).collect();
        let y: Vec<f64> = t.iter().map(|t| t.sin()).collect();
        Figure::new("x", "Sine", "t [s]", "y [rad]", t)
            .line("sine", y.clone(), "sin t", Style::solid(1))
            .data("std", vec![0.1; 50])
            .band("sine", "std", 2.0, "±2σ", 2)
            .level(0.5, "goal", Style::dashed(3))
    }

    #[test]
    fn points_draw_a_dot_per_value() {
        let t = vec![1.0, 2.0, 3.0];
        let plain = Figure::new("p", "P", "x", "y", t.clone()).line(
            "a",
            vec![0.5, 0.2, 0.1],
            "a",
            Style::solid(0),
        );
        let dotted = plain.clone().points("a", 0);
        let circles = |svg: &str| svg.matches("<circle").count();
        assert_eq!(
            circles(&dotted.to_svg().unwrap()) - circles(&plain.to_svg().unwrap()),
            3
        );
        assert_eq!(
            plain.points("b", 0).to_svg(),
            Err(PlotError::UnknownColumn("b".into()))
        );
    }

    #[test]
    fn csv_has_t_first_and_a_row_per_time() {
        let csv = demo().to_csv();
        let mut lines = csv.lines();
        assert_eq!(lines.next(), Some("t,sine,std"));
        assert_eq!(lines.count(), 50);
        assert!(csv.contains("\n0.1,0.09983341664682815,0.1\n"));
    }

    #[test]
    fn svg_has_title_labels_and_legend() {
        let svg = demo().to_svg().unwrap();
        assert!(svg.starts_with("<svg"));
        for text in ["Sine", "t [s]", "y [rad]", "sin t", "goal"] {
            assert!(svg.contains(text), "missing {text}");
        }
        assert_eq!(svg, demo().to_svg().unwrap(), "rendering is deterministic");
    }

    #[test]
    fn bad_figures_are_refused() {
        let f = demo().data("short", vec![1.0]);
        assert!(matches!(f.to_svg(), Err(PlotError::Length { .. })));
        let f = demo().draw("nope", None, Style::faint());
        assert_eq!(f.to_svg(), Err(PlotError::UnknownColumn("nope".into())));
        let f = demo().line("sine", vec![0.0; 50], "again", Style::faint());
        assert_eq!(f.validate(), Err(PlotError::DuplicateColumn("sine".into())));
        let mut v = vec![0.0; 50];
        v[3] = f64::NAN;
        let f = demo().line("nan", v, "nan", Style::faint());
        assert!(matches!(
            f.validate(),
            Err(PlotError::NotFinite { index: 3, .. })
        ));
    }
}

//! Figures of the report: line plots as SVG, and the data behind them as CSV.
//!
//! Every figure the homework asks for (forces per joint in 2.1 f, DMP
//! reproductions in 2.2 c–e, ProMP distributions in 2.2 f–i) is one
//! [`Figure`]: a shared horizontal axis, named data columns, and layers that
//! draw those columns (lines, ±kσ bands, horizontal reference levels,
//! markers with error bars), optionally with a second, lower [`Panel`] on the
//! same horizontal axis (an error plot under a comparison, say). The same
//! columns are written as CSV, so a reader can re-plot any figure.
//!
//! The caption belongs to the page, not to the image: the SVG carries no
//! title. The legend sits in a band below the axes, so it never hides data.
//! Sizes are chosen for reading: the SVG is [`WIDTH`] pixels wide with text of
//! [`TEXT_PX`] pixels, so on a phone (about 340 px of column) the smallest
//! text is still 9 px, and in print it fits the A4 column at its natural size.
//! Rendering is pure (SVG into a `String`) and needs no system fonts.

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::series::DashedLineSeries;
use std::fmt;

/// Width of every figure's SVG, px.
pub const WIDTH: u32 = 560;
/// Height of a figure's main axes area (tick labels and axis titles
/// included, legend excluded), px.
pub const AXES_HEIGHT: u32 = 340;
/// Height of a lower panel, px.
pub const PANEL_HEIGHT: u32 = 150;
/// Size of all text in a figure (ticks, axis titles, legend), px.
pub const TEXT_PX: f64 = 15.5;
/// A line series with more points than this is thinned for drawing (never
/// in the CSV) to the first, lowest, highest and last point of every pixel
/// column: the drawn curve is unchanged at screen resolution.
pub const MAX_DRAWN_POINTS: usize = 4 * WIDTH as usize;

/// plotters writes `font-size` as the requested size divided by 1.24.
const PLOTTERS_FONT_SCALE: f64 = 1.24;
/// Height of one legend row, px.
const LEGEND_ROW: i32 = 22;
/// Length of a legend's line sample, px.
const LEGEND_SAMPLE: i32 = 26;
/// Average advance of a sans-serif character relative to the font size, an
/// upper estimate used to lay out legend entries (SVG gives no metrics).
const CHAR_ADVANCE: f64 = 0.56;
/// Left end of the plotting area (room for tick labels and the axis title), px.
const Y_LABEL_AREA: u32 = 70;
/// Room under the main axes for tick labels and the axis title, px.
const X_LABEL_AREA: u32 = 46;
/// Number of labelled ticks asked of each axis.
const TICKS: usize = 8;

/// A figure: horizontal axis, data columns and what to draw of them.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Stable identifier, used for file names and cross-references.
    pub id: String,
    /// Caption (shown by the page under the image, not inside it).
    pub title: String,
    /// Horizontal axis label, with unit.
    pub x_label: String,
    /// Vertical axis label of the main axes, with unit.
    pub y_label: String,
    /// The horizontal coordinate of every row (the CSV's first column).
    pub t: Vec<f64>,
    /// Data columns, one value per entry of `t`.
    pub columns: Vec<Column>,
    /// What is drawn on the main axes, in drawing order.
    pub layers: Vec<Layer>,
    /// A second set of axes under the main one, sharing its horizontal axis.
    pub panel: Option<Panel>,
    /// Header of the CSV's first column; by default the horizontal axis label.
    pub x_name: Option<String>,
    /// A magnified window of the main axes, drawn inside them.
    pub inset: Option<Inset>,
}

/// A magnified window of a figure's main axes: the same layers over a
/// smaller range, drawn in a corner of the plot (where a detail, like a
/// via point's error bar, is too small to see at full scale).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inset {
    /// Horizontal range shown.
    pub x: (f64, f64),
    /// Vertical range shown.
    pub y: (f64, f64),
    /// Where in the main plotting area the inset sits.
    pub corner: Corner,
}

/// A corner of a plotting area.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Corner {
    UpperLeft,
    UpperRight,
    LowerLeft,
    LowerRight,
}

/// Size of an inset, px.
const INSET_SIZE: (u32, u32) = (230, 118);
/// Room for an inset's tick labels, px.
const INSET_LABEL_AREA: (u32, u32) = (56, 26);

/// A lower panel: its own vertical axis and layers over the figure's columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Vertical axis label, with unit.
    pub y_label: String,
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
    /// Index into the colour palette; `None` draws grey (for many thin
    /// lines, and for references).
    pub color: Option<usize>,
    /// Stroke width in pixels.
    pub width: u32,
    /// Dashed rather than solid.
    pub dashed: bool,
    /// Dotted (takes precedence over `dashed`): the style of references.
    pub dotted: bool,
}

impl Style {
    /// A solid line in palette colour `color`.
    pub fn solid(color: usize) -> Self {
        Style {
            color: Some(color),
            width: 2,
            dashed: false,
            dotted: false,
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
            dotted: false,
        }
    }
    /// A thin grey dotted line: a goal, a limit, a target, anything the data
    /// are compared against rather than data themselves.
    pub fn reference() -> Self {
        Style {
            color: None,
            width: 1,
            dashed: false,
            dotted: true,
        }
    }
}

/// One drawing layer.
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
    /// A single marked point (a via point, say), with an optional vertical
    /// error bar of half-length `error`.
    Marker {
        x: f64,
        y: f64,
        error: Option<f64>,
        label: Option<String>,
        color: usize,
    },
}

/// Why a figure cannot be drawn.
#[derive(Debug, Clone, PartialEq)]
pub enum PlotError {
    /// A column's length differs from the horizontal axis.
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
                "column `{column}` has {len} values but the horizontal axis has {expected}"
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

/// The grey of faint lines and references.
const GREY: RGBColor = RGBColor(150, 150, 150);
/// Opacity of a band's fill.
const BAND_OPACITY: f64 = 0.22;

/// A closed interval `(low, high)` of one axis.
type Range = (f64, f64);

fn color(c: Option<usize>) -> RGBColor {
    c.map_or(GREY, |i| PALETTE[i % PALETTE.len()])
}

fn font(px: f64) -> (&'static str, f64) {
    ("sans-serif", px * PLOTTERS_FONT_SCALE)
}

fn backend(e: &dyn fmt::Display) -> PlotError {
    PlotError::Backend(e.to_string())
}

/// What a legend entry shows beside its text.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Sample {
    Line(Style),
    Band(usize),
    Marker { color: usize, error: bool },
}

impl Layer {
    /// The columns this layer draws.
    fn columns(&self) -> Vec<&str> {
        match self {
            Layer::Line { column, .. } | Layer::Points { column, .. } => vec![column],
            Layer::Band {
                center, half_width, ..
            } => vec![center, half_width],
            Layer::Level { .. } | Layer::Marker { .. } => Vec::new(),
        }
    }

    /// The legend entry of this layer, if it has a label.
    fn legend(&self) -> Option<(&str, Sample)> {
        match self {
            Layer::Line { label, style, .. } | Layer::Level { label, style, .. } => {
                let style = match self {
                    // A level is always drawn dashed or dotted.
                    Layer::Level { .. } if !style.dotted => Style {
                        dashed: true,
                        ..*style
                    },
                    _ => *style,
                };
                label.as_deref().map(|l| (l, Sample::Line(style)))
            }
            Layer::Band { label, color, .. } => label.as_deref().map(|l| (l, Sample::Band(*color))),
            Layer::Marker {
                label,
                color,
                error,
                ..
            } => label.as_deref().map(|l| {
                (
                    l,
                    Sample::Marker {
                        color: *color,
                        error: error.is_some(),
                    },
                )
            }),
            Layer::Points { .. } => None,
        }
    }
}

impl Panel {
    /// An empty lower panel with this vertical axis label.
    pub fn new(y_label: &str) -> Self {
        Panel {
            y_label: y_label.to_string(),
            layers: Vec::new(),
        }
    }

    /// Draws an existing column of the figure; `label` `None` keeps it out of the legend.
    pub fn draw(mut self, column: &str, label: Option<&str>, style: Style) -> Self {
        self.layers.push(Layer::Line {
            column: column.to_string(),
            label: label.map(str::to_string),
            style,
        });
        self
    }

    /// Draws a horizontal reference line at `y`.
    pub fn level(mut self, y: f64, label: Option<&str>, style: Style) -> Self {
        self.layers.push(Layer::Level {
            y,
            label: label.map(str::to_string),
            style,
        });
        self
    }
}

impl Figure {
    /// An empty figure over the horizontal axis `t`.
    pub fn new(id: &str, title: &str, x_label: &str, y_label: &str, t: Vec<f64>) -> Self {
        Figure {
            id: id.to_string(),
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            t,
            columns: Vec::new(),
            layers: Vec::new(),
            panel: None,
            x_name: None,
            inset: None,
        }
    }

    /// Magnifies `x` × `y` of the main axes in an inset at `corner`.
    pub fn inset(mut self, x: (f64, f64), y: (f64, f64), corner: Corner) -> Self {
        self.inset = Some(Inset { x, y, corner });
        self
    }

    /// Names the CSV's first column (by default the horizontal axis label).
    pub fn x_name(mut self, name: &str) -> Self {
        self.x_name = Some(name.to_string());
        self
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

    /// Draws a horizontal reference line at `y` (dashed, or dotted for [`Style::reference`]).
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
            error: None,
            label: Some(label.to_string()),
            color,
        });
        self
    }

    /// Marks the point `(x, y)` with a vertical error bar `y ± error`.
    pub fn marker_with_error(
        mut self,
        x: f64,
        y: f64,
        error: f64,
        label: &str,
        color: usize,
    ) -> Self {
        self.layers.push(Layer::Marker {
            x,
            y,
            error: Some(error),
            label: Some(label.to_string()),
            color,
        });
        self
    }

    /// Adds a lower panel over the same horizontal axis.
    pub fn panel(mut self, panel: Panel) -> Self {
        self.panel = Some(panel);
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

    /// Every layer of the figure, the main axes' first.
    fn all_layers(&self) -> impl Iterator<Item = &Layer> {
        self.layers
            .iter()
            .chain(self.panel.iter().flat_map(|p| p.layers.iter()))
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
        for layer in self.all_layers() {
            for column in layer.columns() {
                self.column(column)?;
            }
        }
        Ok(())
    }

    /// The unit of an axis label `name [unit]`, unless it is dimensionless (`[–]`).
    fn unit_of(label: &str) -> Option<&str> {
        let unit = label.rsplit_once('[')?.1.strip_suffix(']')?.trim();
        (!unit.is_empty() && unit != "–" && unit != "-").then_some(unit)
    }

    /// The CSV header of each column: its name and, where it has one, the
    /// unit of the axis it is drawn on (the main axis for undrawn columns).
    fn csv_header(&self) -> Vec<String> {
        let x = self.x_name.clone().unwrap_or_else(|| {
            let dimensionless = Self::unit_of(&self.x_label).is_none();
            match self.x_label.rsplit_once(" [") {
                Some((name, _)) if dimensionless => name.to_string(),
                _ => self.x_label.clone(),
            }
        });
        let panel_unit = |name: &str| {
            let panel = self.panel.as_ref()?;
            panel
                .layers
                .iter()
                .any(|l| l.columns().contains(&name))
                .then(|| Self::unit_of(&panel.y_label))
        };
        let mut header = vec![x];
        for c in &self.columns {
            let unit = panel_unit(&c.name).unwrap_or_else(|| Self::unit_of(&self.y_label));
            header.push(match unit {
                Some(u) => format!("{} [{u}]", c.name),
                None => c.name.clone(),
            });
        }
        header.iter().map(|h| csv_field(h)).collect()
    }

    /// The CSV: a header row (the horizontal coordinate, then the columns,
    /// each with its unit), then one row per value of `t`.
    ///
    /// Numbers are written in Rust's shortest round-trip form, so the file
    /// holds exactly the values that were plotted.
    pub fn to_csv(&self) -> String {
        let mut out = self.csv_header().join(",");
        out.push('\n');
        // Written straight into the buffer: one allocation, not one per number.
        use std::fmt::Write as _;
        out.reserve(self.t.len() * (self.columns.len() + 1) * 20);
        for (k, t) in self.t.iter().enumerate() {
            let _ = write!(out, "{t}");
            for c in &self.columns {
                let _ = write!(out, ",{}", c.values[k]);
            }
            out.push('\n');
        }
        out
    }

    /// Every `(x, y)` a set of layers draws, for the axis ranges.
    fn samples<'a>(&'a self, layers: &'a [Layer]) -> impl Iterator<Item = (f64, f64)> + 'a {
        layers.iter().flat_map(move |layer| -> Vec<(f64, f64)> {
            match layer {
                Layer::Line { column, .. } | Layer::Points { column, .. } => self
                    .column(column)
                    .map(|v| self.t.iter().copied().zip(v.iter().copied()).collect())
                    .unwrap_or_default(),
                Layer::Band {
                    center,
                    half_width,
                    k,
                    ..
                } => match (self.column(center), self.column(half_width)) {
                    (Ok(c), Ok(h)) => self
                        .t
                        .iter()
                        .zip(c.iter().zip(h))
                        .flat_map(|(&t, (&m, &s))| [(t, m - k * s), (t, m + k * s)])
                        .collect(),
                    _ => Vec::new(),
                },
                Layer::Level { y, .. } => vec![(f64::NAN, *y)],
                Layer::Marker { x, y, error, .. } => {
                    let e = error.unwrap_or(0.0);
                    vec![(*x, y - e), (*x, y + e)]
                }
            }
        })
    }

    /// The vertical range of a set of layers, padded by 5 %.
    fn y_range(&self, layers: &[Layer]) -> Range {
        let (lo, hi) = self
            .samples(layers)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, y)| {
                (lo.min(y), hi.max(y))
            });
        let (lo, hi) = if lo.is_finite() {
            (lo, hi)
        } else {
            (-1.0, 1.0)
        };
        let pad = if hi > lo {
            0.05 * (hi - lo)
        } else {
            0.5 * lo.abs().max(1.0)
        };
        (lo - pad, hi + pad)
    }

    /// The horizontal range: the data's, widened to include markers.
    fn x_range(&self) -> Range {
        let mut t0 = self.t.first().copied().unwrap_or(0.0);
        let mut t1 = self.t.last().copied().unwrap_or(1.0);
        for layer in self.all_layers() {
            if let Layer::Marker { x, .. } = layer {
                t0 = t0.min(*x);
                t1 = t1.max(*x);
            }
        }
        if t1 <= t0 {
            (t0 - 0.5, t0 + 0.5)
        } else {
            (t0, t1)
        }
    }

    /// The legend entries, each distinct (label, sample) once, in drawing order.
    fn legend(&self) -> Vec<(String, Sample)> {
        let mut entries: Vec<(String, Sample)> = Vec::new();
        for (label, sample) in self.all_layers().filter_map(Layer::legend) {
            if !entries.iter().any(|(l, s)| l == label && *s == sample) {
                entries.push((label.to_string(), sample));
            }
        }
        entries
    }

    /// The legend laid out in rows that fit the figure's width: each entry's
    /// row and its left edge, px.
    fn legend_layout(entries: &[(String, Sample)]) -> Vec<(usize, i32)> {
        let usable = WIDTH as i32 - Y_LABEL_AREA as i32 - 8;
        let mut placed = Vec::with_capacity(entries.len());
        let (mut row, mut x) = (0usize, 0i32);
        for (label, _) in entries {
            let width = LEGEND_SAMPLE
                + 8
                + (CHAR_ADVANCE * TEXT_PX * label.chars().count() as f64).ceil() as i32
                + 18;
            if x > 0 && x + width > usable {
                row += 1;
                x = 0;
            }
            placed.push((row, Y_LABEL_AREA as i32 + x));
            x += width;
        }
        placed
    }

    /// Draws the figure as an SVG document [`WIDTH`] pixels wide.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        self.validate()?;
        let entries = self.legend();
        let placed = Self::legend_layout(&entries);
        let legend_rows = placed.last().map_or(0, |(row, _)| row + 1);
        let legend_height = if legend_rows == 0 {
            0
        } else {
            legend_rows as u32 * LEGEND_ROW as u32 + 8
        };
        let panel_height = if self.panel.is_some() {
            PANEL_HEIGHT
        } else {
            0
        };
        let height = AXES_HEIGHT + panel_height + legend_height;
        let x_range = self.x_range();
        let mut svg = String::new();
        let main_area;
        {
            let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| backend(&e))?;
            let (axes, legend_area) = root.split_vertically(AXES_HEIGHT + panel_height);
            let main = match &self.panel {
                None => self.draw_axes(&axes, &self.layers, &self.y_label, x_range, true)?,
                Some(panel) => {
                    let (top, bottom) = axes.split_vertically(AXES_HEIGHT - X_LABEL_AREA / 2);
                    let main = self.draw_axes(&top, &self.layers, &self.y_label, x_range, false)?;
                    self.draw_axes(&bottom, &panel.layers, &panel.y_label, x_range, true)?;
                    main
                }
            };
            main_area = main;
            for ((label, sample), (row, x)) in entries.iter().zip(&placed) {
                let y = 4 + LEGEND_ROW / 2 + *row as i32 * LEGEND_ROW;
                draw_legend_entry(&legend_area, label, *sample, (*x, y))?;
            }
            root.present().map_err(|e| backend(&e))?;
        }
        if let Some(inset) = self.inset {
            let nested = self.inset_svg(&inset, main_area)?;
            let end = svg
                .rfind("</svg>")
                .ok_or_else(|| backend(&"no closing </svg>"))?;
            svg.insert_str(end, &nested);
        }
        Ok(svg)
    }

    /// The inset as nested `<svg>` elements placed in the plotting area
    /// `area`: a frame with its own ticks, and over it the data, in an
    /// element exactly the size of the inset's plotting area. A nested
    /// `<svg>` clips what it holds to its viewport, so curves leaving the
    /// magnified window end at its border.
    fn inset_svg(&self, inset: &Inset, area: PixelRect) -> Result<String, PlotError> {
        let (w, h) = INSET_SIZE;
        let (ax, ay) = (area.0.start, area.1.start);
        let (aw, ah) = (area.0.end - ax, area.1.end - ay);
        let gap = 8;
        let x = match inset.corner {
            Corner::UpperLeft | Corner::LowerLeft => ax + gap,
            Corner::UpperRight | Corner::LowerRight => ax + aw - w as i32 - gap,
        };
        let y = match inset.corner {
            Corner::UpperLeft | Corner::UpperRight => ay + gap,
            Corner::LowerLeft | Corner::LowerRight => ay + ah - h as i32 - gap,
        };
        let mut frame = String::new();
        let data_area;
        {
            let root = SVGBackend::with_string(&mut frame, (w, h)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| backend(&e))?;
            let mut chart = ChartBuilder::on(&root)
                .margin_top(6)
                .margin_right(8)
                .x_label_area_size(INSET_LABEL_AREA.1)
                .y_label_area_size(INSET_LABEL_AREA.0)
                .build_cartesian_2d(inset.x.0..inset.x.1, inset.y.0..inset.y.1)
                .map_err(|e| backend(&e))?;
            let (xd, yd) = (decimals(inset.x, 3), decimals(inset.y, 3));
            chart
                .configure_mesh()
                .x_labels(3)
                .y_labels(3)
                .x_label_formatter(&|v| tick(*v, xd))
                .y_label_formatter(&|v| tick(*v, yd))
                .light_line_style(RGBColor(238, 238, 238))
                .label_style(font(TEXT_PX))
                .draw()
                .map_err(|e| backend(&e))?;
            data_area = chart.plotting_area().get_pixel_range();
            root.draw(&Rectangle::new(
                [(0, 0), (w as i32 - 1, h as i32 - 1)],
                RGBColor(120, 120, 120).stroke_width(1),
            ))
            .map_err(|e| backend(&e))?;
            root.present().map_err(|e| backend(&e))?;
        }
        let (dw, dh) = (
            (data_area.0.end - data_area.0.start) as u32,
            (data_area.1.end - data_area.1.start) as u32,
        );
        let mut data = String::new();
        {
            let root = SVGBackend::with_string(&mut data, (dw, dh)).into_drawing_area();
            let mut chart = ChartBuilder::on(&root)
                .build_cartesian_2d(inset.x.0..inset.x.1, inset.y.0..inset.y.1)
                .map_err(|e| backend(&e))?;
            for layer in &self.layers {
                self.draw_layer(&mut chart, layer, inset.x)?;
            }
            root.present().map_err(|e| backend(&e))?;
        }
        let place = |doc: &str, (px, py): (i32, i32), (pw, ph): (u32, u32)| -> String {
            let body = doc.split_once('\n').map_or("", |(_, rest)| rest);
            format!(
                "<svg x=\"{px}\" y=\"{py}\" width=\"{pw}\" height=\"{ph}\" \
                 viewBox=\"0 0 {pw} {ph}\" overflow=\"hidden\">\n{body}"
            )
        };
        Ok(place(&frame, (x, y), (w, h))
            + &place(
                &data,
                (x + data_area.0.start, y + data_area.1.start),
                (dw, dh),
            ))
    }

    /// Draws one set of axes with its layers; `x_axis` puts the horizontal
    /// tick labels and axis title under it.
    fn draw_axes(
        &self,
        area: &DrawingArea<SVGBackend, Shift>,
        layers: &[Layer],
        y_label: &str,
        (t0, t1): Range,
        x_axis: bool,
    ) -> Result<PixelRect, PlotError> {
        let (y0, y1) = self.y_range(layers);
        let mut chart = ChartBuilder::on(area)
            .margin_top(10)
            .margin_right(16)
            .x_label_area_size(if x_axis { X_LABEL_AREA } else { 6 })
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(t0..t1, y0..y1)
            .map_err(|e| backend(&e))?;
        // Very small or very large values: ticks in units of 10^e, which the
        // axis title states, so a label never needs more than a few digits.
        let scale = axis_exponent((y0, y1));
        let factor = 10f64.powi(scale);
        let y_label = scaled_label(y_label, scale);
        let x_decimals = decimals((t0, t1), TICKS);
        let y_decimals = decimals((y0 / factor, y1 / factor), TICKS);
        let x_ticks = |v: &f64| tick(*v, x_decimals);
        let y_ticks = |v: &f64| tick(*v / factor, y_decimals);
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(y_label)
            .x_labels(TICKS)
            .y_labels(TICKS)
            .x_label_formatter(&x_ticks)
            .y_label_formatter(&y_ticks)
            .light_line_style(RGBColor(238, 238, 238))
            .label_style(font(TEXT_PX))
            .axis_desc_style(font(TEXT_PX));
        if x_axis {
            mesh.x_desc(&self.x_label);
        } else {
            mesh.x_label_formatter(&|_| String::new());
        }
        mesh.draw().map_err(|e| backend(&e))?;
        for layer in layers {
            self.draw_layer(&mut chart, layer, (t0, t1))?;
        }
        Ok(chart.plotting_area().get_pixel_range())
    }

    fn draw_layer(
        &self,
        chart: &mut ChartContext<SVGBackend, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
        layer: &Layer,
        (t0, t1): Range,
    ) -> Result<(), PlotError> {
        match layer {
            Layer::Line { column, style, .. } => {
                let values = self.column(column)?;
                let points = thinned(&self.t, values, (t0, t1));
                draw_polyline(chart, points, *style)
            }
            Layer::Band {
                center,
                half_width,
                k,
                color: c,
                ..
            } => {
                let (c_vals, h) = (self.column(center)?, self.column(half_width)?);
                let fill = color(Some(*c)).mix(BAND_OPACITY);
                let upper: Vec<f64> = c_vals.iter().zip(h).map(|(m, s)| m + k * s).collect();
                let lower: Vec<f64> = c_vals.iter().zip(h).map(|(m, s)| m - k * s).collect();
                let mut outline = thinned(&self.t, &upper, (t0, t1));
                let mut bottom = thinned(&self.t, &lower, (t0, t1));
                bottom.reverse();
                outline.extend(bottom);
                chart
                    .draw_series(std::iter::once(Polygon::new(outline, fill.filled())))
                    .map_err(|e| backend(&e))?;
                Ok(())
            }
            Layer::Level { y, style, .. } => {
                let style = if style.dotted {
                    *style
                } else {
                    Style {
                        dashed: true,
                        ..*style
                    }
                };
                draw_polyline(chart, vec![(t0, *y), (t1, *y)], style)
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
                Ok(())
            }
            Layer::Marker {
                x,
                y,
                error,
                color: c,
                ..
            } => {
                let stroke = color(Some(*c)).stroke_width(2);
                if let Some(e) = error {
                    // The bar, and caps a fixed share of the axis wide.
                    let cap = 0.008 * (t1 - t0);
                    let segments = [
                        vec![(*x, y - e), (*x, y + e)],
                        vec![(x - cap, y - e), (x + cap, y - e)],
                        vec![(x - cap, y + e), (x + cap, y + e)],
                    ];
                    chart
                        .draw_series(segments.into_iter().map(|s| PathElement::new(s, stroke)))
                        .map_err(|e| backend(&e))?;
                }
                chart
                    .draw_series(std::iter::once(Circle::new(
                        (*x, *y),
                        5,
                        color(Some(*c)).filled(),
                    )))
                    .map_err(|e| backend(&e))?;
                Ok(())
            }
        }
    }
}

/// A CSV field, quoted when it holds a comma, a quote or a line break (RFC 4180).
fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// The pixel rectangle of a plotting area: columns, rows.
type PixelRect = (std::ops::Range<i32>, std::ops::Range<i32>);

/// Decimals that write every tick plotters puts on `range` (asking for
/// `ticks` of them) exactly: the fewest, up to 9, at which each tick value
/// reads as itself.
fn decimals((lo, hi): Range, ticks: usize) -> usize {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return 0;
    }
    let points = RangedCoordf64::from(lo..hi).key_points(ticks);
    let step = points
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(hi - lo, f64::min);
    (0..9)
        .find(|&d| {
            let unit = 10f64.powi(d as i32);
            points
                .iter()
                .all(|p| ((p * unit).round() / unit - p).abs() <= 1e-6 * step)
        })
        .unwrap_or(9)
}

/// The power of ten in which to count an axis whose values are all tiny
/// (below 10⁻²) or huge (10⁵ and above); 0 otherwise.
fn axis_exponent((lo, hi): Range) -> i32 {
    let top = lo.abs().max(hi.abs());
    if !(top.is_finite() && top > 0.0) || (1e-2..1e5).contains(&top) {
        0
    } else {
        top.log10().floor() as i32
    }
}

/// An axis title with its values counted in units of `10^exponent`:
/// `error [rad]` becomes `error [10⁻³ rad]`.
fn scaled_label(label: &str, exponent: i32) -> String {
    if exponent == 0 {
        return label.to_string();
    }
    let power = format!("10{}", crate::report::prose::superscript(exponent));
    match label.rsplit_once('[') {
        Some((name, unit)) if unit.ends_with(']') => {
            let unit = unit.trim_end_matches(']').trim();
            if unit.is_empty() || unit == "–" {
                format!("{name}[{power}]")
            } else {
                format!("{name}[{power} {unit}]")
            }
        }
        _ => format!("{label} [{power}]"),
    }
}

/// A tick label: fixed decimals, a true minus sign, and never "−0".
fn tick(v: f64, decimals: usize) -> String {
    crate::report::prose::fixed(v, decimals)
}

/// The points of a series to draw: all of them when there are few, else per
/// pixel column the first, lowest, highest and last (in order of `t`).
fn thinned(t: &[f64], y: &[f64], (t0, t1): Range) -> Vec<(f64, f64)> {
    if t.len() <= MAX_DRAWN_POINTS {
        return t.iter().copied().zip(y.iter().copied()).collect();
    }
    let columns = WIDTH as f64;
    let column_of = |x: f64| (((x - t0) / (t1 - t0)) * columns).floor() as i64;
    let mut out = Vec::with_capacity(4 * WIDTH as usize);
    let mut start = 0;
    while start < t.len() {
        let c = column_of(t[start]);
        let mut end = start + 1;
        while end < t.len() && column_of(t[end]) == c {
            end += 1;
        }
        let bucket = start..end;
        let (lo, hi) = bucket.clone().fold((start, start), |(lo, hi), k| {
            (
                if y[k] < y[lo] { k } else { lo },
                if y[k] > y[hi] { k } else { hi },
            )
        });
        let mut keep = [start, lo, hi, end - 1];
        keep.sort_unstable();
        let mut last = None;
        for k in keep {
            if last != Some(k) {
                out.push((t[k], y[k]));
                last = Some(k);
            }
        }
        start = end;
    }
    out
}

/// Dash and gap lengths of a dashed line, and of a dotted one, px.
const DASH: (u32, u32) = (8, 5);
const DOT: (u32, u32) = (2, 3);

fn draw_polyline(
    chart: &mut ChartContext<SVGBackend, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    points: Vec<(f64, f64)>,
    style: Style,
) -> Result<(), PlotError> {
    let shape = color(style.color).stroke_width(style.width);
    let result = if style.dotted {
        chart.draw_series(DashedLineSeries::new(points, DOT.0, DOT.1, shape))
    } else if style.dashed {
        chart.draw_series(DashedLineSeries::new(points, DASH.0, DASH.1, shape))
    } else {
        chart.draw_series(LineSeries::new(points, shape))
    };
    result.map(|_| ()).map_err(|e| backend(&e))
}

/// One legend entry: its sample at `(x, y)` (y the row's middle) and its text.
fn draw_legend_entry(
    area: &DrawingArea<SVGBackend, Shift>,
    label: &str,
    sample: Sample,
    (x, y): (i32, i32),
) -> Result<(), PlotError> {
    let draw = |e: &dyn fmt::Display| backend(e);
    match sample {
        Sample::Line(style) => {
            let shape = color(style.color).stroke_width(style.width.max(2));
            let pieces: Vec<(i32, i32)> = if style.dotted {
                (0..LEGEND_SAMPLE)
                    .step_by((DOT.0 + DOT.1) as usize)
                    .map(|a| (a, a + DOT.0 as i32))
                    .collect()
            } else if style.dashed {
                vec![(0, 10), (15, LEGEND_SAMPLE)]
            } else {
                vec![(0, LEGEND_SAMPLE)]
            };
            for (a, b) in pieces {
                area.draw(&PathElement::new(vec![(x + a, y), (x + b, y)], shape))
                    .map_err(|e| draw(&e))?;
            }
        }
        Sample::Band(c) => {
            area.draw(&Rectangle::new(
                [(x, y - 6), (x + LEGEND_SAMPLE, y + 6)],
                color(Some(c)).mix(BAND_OPACITY).filled(),
            ))
            .map_err(|e| draw(&e))?;
        }
        Sample::Marker { color: c, error } => {
            let middle = x + LEGEND_SAMPLE / 2;
            if error {
                let stroke = color(Some(c)).stroke_width(2);
                area.draw(&PathElement::new(
                    vec![(middle, y - 8), (middle, y + 8)],
                    stroke,
                ))
                .map_err(|e| draw(&e))?;
                for end in [y - 8, y + 8] {
                    area.draw(&PathElement::new(
                        vec![(middle - 5, end), (middle + 5, end)],
                        stroke,
                    ))
                    .map_err(|e| draw(&e))?;
                }
            }
            area.draw(&Circle::new((middle, y), 5, color(Some(c)).filled()))
                .map_err(|e| draw(&e))?;
        }
    }
    let style = TextStyle::from(font(TEXT_PX)).pos(plotters::style::text_anchor::Pos::new(
        plotters::style::text_anchor::HPos::Left,
        plotters::style::text_anchor::VPos::Center,
    ));
    area.draw(&Text::new(
        label.to_string(),
        (x + LEGEND_SAMPLE + 8, y),
        style,
    ))
    .map_err(|e| draw(&e))?;
    Ok(())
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
            .level(0.5, "goal", Style::reference())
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
    fn csv_names_the_axis_and_gives_units() {
        let csv = demo().to_csv();
        let mut lines = csv.lines();
        assert_eq!(lines.next(), Some("t [s],sine [rad],std [rad]"));
        assert_eq!(lines.count(), 50);
        assert!(csv.contains("\n0.1,0.09983341664682815,0.1\n"));
        let models = Figure::new("m", "M", "model (1 a, 2 b)", "log10 ratio [–]", vec![1.0]).line(
            "u1",
            vec![0.5],
            "u1",
            Style::solid(0),
        );
        assert!(models.to_csv().starts_with("\"model (1 a, 2 b)\",u1\n"));
        let named = models.x_name("model");
        assert!(named.to_csv().starts_with("model,u1\n"));
    }

    #[test]
    fn svg_has_labels_and_legend_but_no_title() {
        let svg = demo().to_svg().unwrap();
        assert!(svg.starts_with("<svg"));
        for text in ["t [s]", "y [rad]", "sin t", "goal", "±2σ"] {
            assert!(svg.contains(text), "missing {text}");
        }
        assert!(!svg.contains("\nSine\n"), "the caption is the page's");
        assert_eq!(svg, demo().to_svg().unwrap(), "rendering is deterministic");
    }

    #[test]
    fn ticks_never_read_minus_zero() {
        assert_eq!(tick(-0.0001, 1), "0.0");
        assert_eq!(tick(-0.0, 0), "0");
        assert_eq!(tick(-0.25, 2), "\u{2212}0.25");
        assert_eq!(tick(3.0, 0), "3");
        assert_eq!(decimals((0.0, 3.0), TICKS), 1);
        assert_eq!(decimals((0.0, 100.0), TICKS), 0);
        assert_eq!(decimals((-0.004, 0.004), TICKS), 3);
        assert_eq!(axis_exponent((-0.0035, 0.0033)), -3);
        assert_eq!(axis_exponent((-3.0, 2.0)), 0);
        assert_eq!(axis_exponent((0.0, 4.2e6)), 6);
        assert_eq!(scaled_label("error [rad]", -3), "error [10⁻³ rad]");
        assert_eq!(scaled_label("ratio [–]", 6), "ratio [10⁶]");
        // An axis around zero with sub-unit ticks: no label may read "-0.0".
        let t: Vec<f64> = (0..100).map(|k| k as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|t| 0.3 * (6.0 * t).sin()).collect();
        let svg = Figure::new("z", "Z", "t [s]", "y [rad]", t)
            .line("y", y, "y", Style::solid(1))
            .to_svg()
            .unwrap();
        let labels: Vec<&str> = svg.lines().filter(|l| !l.starts_with('<')).collect();
        assert!(labels.contains(&"0.0"), "{labels:?}");
        assert!(labels.contains(&"\u{2212}0.2"), "{labels:?}");
        for label in labels {
            assert!(!label.starts_with('-'), "ASCII minus in {label}");
            assert!(
                label
                    .trim_start_matches('\u{2212}')
                    .parse::<f64>()
                    .map_or(true, |v| v != 0.0 || !label.starts_with('\u{2212}')),
                "{label}"
            );
        }
    }

    #[test]
    fn equal_legend_entries_appear_once() {
        let t = vec![0.0, 1.0];
        let fig = Figure::new("g", "G", "t [s]", "q [rad]", t)
            .line("a", vec![0.0, 1.0], "rollout", Style::solid(1))
            .level(0.3, "goal", Style::reference())
            .level(0.8, "goal", Style::reference());
        assert_eq!(fig.legend().len(), 2);
        let svg = fig.to_svg().unwrap();
        assert_eq!(svg.matches("\ngoal\n").count(), 1, "{svg}");
    }

    #[test]
    fn a_lower_panel_shares_the_axis_and_adds_height() {
        let t: Vec<f64> = (0..20).map(f64::from).collect();
        let plain = Figure::new("p", "P", "t [s]", "q [rad]", t.clone())
            .line("q", t.clone(), "q", Style::solid(1))
            .data("e", vec![0.01; 20]);
        let with_panel = plain.clone().panel(
            Panel::new("error [rad]")
                .draw("e", Some("error"), Style::solid(2))
                .level(0.0, None, Style::reference()),
        );
        let height = |svg: &str| -> u32 {
            let h = svg.split("height=\"").nth(1).unwrap();
            h[..h.find('"').unwrap()].parse().unwrap()
        };
        let (a, b) = (plain.to_svg().unwrap(), with_panel.to_svg().unwrap());
        assert_eq!(height(&b), height(&a) + PANEL_HEIGHT);
        assert!(b.contains("error [rad]"));
        assert!(with_panel.to_csv().starts_with("t [s],q [rad],e [rad]\n"));
        let broken = plain.panel(Panel::new("x").draw("nope", None, Style::faint()));
        assert_eq!(
            broken.validate(),
            Err(PlotError::UnknownColumn("nope".into()))
        );
    }

    #[test]
    fn long_series_are_thinned_without_losing_extremes() {
        let n = 100_000;
        let t: Vec<f64> = (0..n).map(|k| k as f64 / n as f64).collect();
        let mut y: Vec<f64> = t.iter().map(|t| (40.0 * t).sin()).collect();
        y[54_321] = 7.0;
        let drawn = thinned(&t, &y, (0.0, 1.0));
        assert!(drawn.len() <= 4 * WIDTH as usize, "{}", drawn.len());
        assert!(drawn.contains(&(t[54_321], 7.0)));
        assert_eq!(drawn.first(), Some(&(t[0], y[0])));
        assert_eq!(drawn.last(), Some(&(t[n - 1], y[n - 1])));
        assert!(drawn.windows(2).all(|w| w[0].0 <= w[1].0));
        let short: Vec<f64> = t[..10].to_vec();
        assert_eq!(thinned(&short, &y[..10], (0.0, 1.0)).len(), 10);
    }

    #[test]
    fn error_bars_and_markers_widen_the_range() {
        let fig = Figure::new("m", "M", "t [s]", "q [rad]", vec![0.0, 1.0])
            .line("q", vec![0.0, 1.0], "q", Style::solid(1))
            .marker_with_error(2.0, 3.0, 0.5, "via point", 2);
        assert_eq!(fig.x_range(), (0.0, 2.0));
        let (_, hi) = fig.y_range(&fig.layers);
        assert!(hi >= 3.5);
        assert!(fig.to_svg().unwrap().contains("via point"));
    }

    #[test]
    fn an_inset_magnifies_in_a_clipping_viewport() {
        let t: Vec<f64> = (0..200).map(|k| k as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|t| (3.0 * t).sin()).collect();
        let fig = Figure::new("i", "I", "t [s]", "q [rad]", t)
            .line("q", y, "q", Style::solid(1))
            .marker_with_error(1.0, 0.14, 0.01, "via", 0)
            .inset((0.9, 1.1), (0.1, 0.2), Corner::LowerLeft);
        let svg = fig.to_svg().unwrap();
        // The root plus the inset's frame and its data viewport.
        assert_eq!(svg.matches("<svg").count(), 3, "{svg}");
        assert_eq!(svg.matches("overflow=\"hidden\"").count(), 2);
        assert!(svg.trim_end().ends_with("</svg>"));
        let without = Figure { inset: None, ..fig };
        assert_eq!(without.to_svg().unwrap().matches("<svg").count(), 1);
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

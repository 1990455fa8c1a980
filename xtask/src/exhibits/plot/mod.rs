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

use plotters::prelude::*;
use std::fmt;

mod axis;
mod csv;
mod describe;
mod legend;
mod svg;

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
    /// The style of series `i` of many: solid in each palette colour, then
    /// dashed in each again, so that no two of the first `2 × PALETTE.len()`
    /// series look alike.
    pub fn nth(i: usize) -> Self {
        if i < PALETTE.len() {
            Style::solid(i)
        } else {
            Style::dashed(i)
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
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// A column's length differs from the horizontal axis.
    #[error("column `{column}` has {len} values but the horizontal axis has {expected}")]
    Length {
        column: String,
        len: usize,
        expected: usize,
    },
    /// A layer names a column that does not exist.
    #[error("no column named `{0}`")]
    UnknownColumn(String),
    /// A value to draw is NaN or infinite.
    #[error("column `{column}` is not finite at row {index}")]
    NotFinite { column: String, index: usize },
    /// Two columns share a name.
    #[error("two columns are named `{0}`")]
    DuplicateColumn(String),
    /// The drawing backend failed.
    #[error("drawing failed: {0}")]
    Backend(String),
}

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

/// Margins of the main axes inside their area (top, right), px.
const AXES_MARGIN: (u32, u32) = (10, 16);
/// The grey of the light grid lines.
const GRID: RGBColor = RGBColor(238, 238, 238);

/// How every figure looks, for pictures drawn elsewhere in the same style
/// (the page's explorers): sizes, margins, palette, line and dash widths.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Look {
    pub width: u32,
    pub axes_height: u32,
    pub y_label_area: u32,
    pub x_label_area: u32,
    pub margin_top: u32,
    pub margin_right: u32,
    pub text_px: f64,
    pub ticks: usize,
    /// CSS colours of the palette, in palette order.
    pub palette: Vec<String>,
    pub grey: String,
    pub grid: String,
    pub band_opacity: f64,
    pub line_width: u32,
    pub dash: (u32, u32),
    pub dot: (u32, u32),
}

fn css(c: RGBColor) -> String {
    format!("rgb({},{},{})", c.0, c.1, c.2)
}

/// The look of the book's figures.
pub fn look() -> Look {
    Look {
        width: WIDTH,
        axes_height: AXES_HEIGHT,
        y_label_area: Y_LABEL_AREA,
        x_label_area: X_LABEL_AREA,
        margin_top: AXES_MARGIN.0,
        margin_right: AXES_MARGIN.1,
        text_px: TEXT_PX,
        ticks: TICKS,
        palette: PALETTE.iter().copied().map(css).collect(),
        grey: css(GREY),
        grid: css(GRID),
        band_opacity: BAND_OPACITY,
        line_width: Style::solid(0).width,
        dash: legend::DASH,
        dot: legend::DOT,
    }
}

fn color(c: Option<usize>) -> RGBColor {
    c.map_or(GREY, |i| PALETTE[i % PALETTE.len()])
}

fn font(px: f64) -> (&'static str, f64) {
    ("sans-serif", px * PLOTTERS_FONT_SCALE)
}

fn backend(e: &dyn fmt::Display) -> PlotError {
    PlotError::Backend(e.to_string())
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
    fn the_styles_of_many_series_are_distinct_for_twice_the_palette() {
        let styles: Vec<Style> = (0..2 * PALETTE.len()).map(Style::nth).collect();
        for (a, sa) in styles.iter().enumerate() {
            for sb in &styles[a + 1..] {
                let same = sa.dashed == sb.dashed
                    && sa.color.map(|c| c % PALETTE.len()) == sb.color.map(|c| c % PALETTE.len());
                assert!(!same, "{sa:?} and {sb:?} look alike");
            }
        }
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

//! Drawing a figure as SVG: the axes and their layers, the lower panel, the
//! inset, and the legend band.

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::series::DashedLineSeries;

use super::axis::{
    SIMPLIFY_TOLERANCE_PX, axis_exponent, decimals, scaled_label, simplified, thinned, tick,
};
use super::legend::{DASH, DOT, Legend};
use super::{
    AXES_HEIGHT, AXES_MARGIN, BAND_OPACITY, Corner, Figure, GRID, Inset, Layer, PANEL_HEIGHT,
    PlotError, Range, Style, TEXT_PX, TICKS, WIDTH, X_LABEL_AREA, Y_LABEL_AREA, backend, color,
    font,
};

/// Size of an inset, px.
const INSET_SIZE: (u32, u32) = (230, 118);
/// Room for an inset's tick labels, px.
const INSET_LABEL_AREA: (u32, u32) = (56, 26);

/// The pixel rectangle of a plotting area: columns, rows.
type PixelRect = (std::ops::Range<i32>, std::ops::Range<i32>);

/// The chart type every layer is drawn on.
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A layer resolved against the figure's columns: what it draws, in data
/// coordinates. Resolving is the one walk over the layers; the axis ranges
/// and the drawing both read its result.
enum Drawn<'a> {
    Line {
        y: &'a [f64],
        style: Style,
    },
    Band {
        lower: Vec<f64>,
        upper: Vec<f64>,
        color: usize,
    },
    Level {
        y: f64,
        style: Style,
    },
    Points {
        y: &'a [f64],
        color: usize,
    },
    Marker {
        x: f64,
        y: f64,
        error: Option<f64>,
        color: usize,
    },
}

/// The vertical range of what is drawn, padded by 5 %.
fn y_range(drawn: &[Drawn]) -> Range {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut take = |y: f64| {
        lo = lo.min(y);
        hi = hi.max(y);
    };
    for d in drawn {
        match d {
            Drawn::Line { y, .. } | Drawn::Points { y, .. } => {
                y.iter().copied().for_each(&mut take)
            }
            Drawn::Band { lower, upper, .. } => {
                for (l, u) in lower.iter().zip(upper) {
                    take(*l);
                    take(*u);
                }
            }
            Drawn::Level { y, .. } => take(*y),
            Drawn::Marker { y, error, .. } => {
                let e = error.unwrap_or(0.0);
                take(y - e);
                take(y + e);
            }
        }
    }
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

impl Figure {
    /// Resolves `layers` against the columns (already validated).
    fn resolve<'a>(&'a self, layers: &'a [Layer]) -> Result<Vec<Drawn<'a>>, PlotError> {
        layers
            .iter()
            .map(|layer| {
                Ok(match layer {
                    Layer::Line { column, style, .. } => Drawn::Line {
                        y: self.column(column)?,
                        style: *style,
                    },
                    Layer::Band {
                        center,
                        half_width,
                        k,
                        color,
                        ..
                    } => {
                        let (c, h) = (self.column(center)?, self.column(half_width)?);
                        Drawn::Band {
                            lower: c.iter().zip(h).map(|(m, s)| m - k * s).collect(),
                            upper: c.iter().zip(h).map(|(m, s)| m + k * s).collect(),
                            color: *color,
                        }
                    }
                    // A level is always drawn dashed, or dotted as a reference.
                    Layer::Level { y, style, .. } => Drawn::Level {
                        y: *y,
                        style: Style {
                            dashed: !style.dotted,
                            ..*style
                        },
                    },
                    Layer::Points { column, color } => Drawn::Points {
                        y: self.column(column)?,
                        color: *color,
                    },
                    Layer::Marker {
                        x, y, error, color, ..
                    } => Drawn::Marker {
                        x: *x,
                        y: *y,
                        error: *error,
                        color: *color,
                    },
                })
            })
            .collect()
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

    /// Draws the figure as an SVG document [`WIDTH`] pixels wide.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        self.validate()?;
        let legend = Legend::of(self);
        let main = self.resolve(&self.layers)?;
        let panel = match &self.panel {
            Some(p) => Some((p, self.resolve(&p.layers)?)),
            None => None,
        };
        let panel_height = if panel.is_some() { PANEL_HEIGHT } else { 0 };
        let height = AXES_HEIGHT + panel_height + legend.height();
        let x_range = self.x_range();
        let mut svg = String::new();
        let main_area;
        {
            let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| backend(&e))?;
            let (axes, legend_area) = root.split_vertically(AXES_HEIGHT + panel_height);
            main_area = match &panel {
                None => self.draw_axes(&axes, &main, &self.y_label, x_range, true)?,
                Some((p, lower)) => {
                    let (top, bottom) = axes.split_vertically(AXES_HEIGHT - X_LABEL_AREA / 2);
                    let area = self.draw_axes(&top, &main, &self.y_label, x_range, false)?;
                    self.draw_axes(&bottom, lower, &p.y_label, x_range, true)?;
                    area
                }
            };
            legend.draw(&legend_area)?;
            root.present().map_err(|e| backend(&e))?;
        }
        if let Some(inset) = self.inset {
            let nested = self.inset_svg(&inset, &main, main_area)?;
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
    fn inset_svg(
        &self,
        inset: &Inset,
        drawn: &[Drawn],
        area: PixelRect,
    ) -> Result<String, PlotError> {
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
            for d in drawn {
                self.draw_layer(&mut chart, d, inset.x)?;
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
        drawn: &[Drawn],
        y_label: &str,
        (t0, t1): Range,
        x_axis: bool,
    ) -> Result<PixelRect, PlotError> {
        let (y0, y1) = y_range(drawn);
        let mut chart = ChartBuilder::on(area)
            .margin_top(AXES_MARGIN.0)
            .margin_right(AXES_MARGIN.1)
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
            .light_line_style(GRID)
            .label_style(font(TEXT_PX))
            .axis_desc_style(font(TEXT_PX));
        if x_axis {
            mesh.x_desc(&self.x_label);
        } else {
            mesh.x_label_formatter(&|_| String::new());
        }
        mesh.draw().map_err(|e| backend(&e))?;
        for d in drawn {
            self.draw_layer(&mut chart, d, (t0, t1))?;
        }
        Ok(chart.plotting_area().get_pixel_range())
    }

    /// Draws one resolved layer over the horizontal range `(t0, t1)`.
    fn draw_layer(&self, chart: &mut Chart, drawn: &Drawn, range: Range) -> Result<(), PlotError> {
        match drawn {
            Drawn::Line { y, style } => draw_polyline(chart, thinned(&self.t, y, range), *style),
            Drawn::Band {
                lower,
                upper,
                color,
            } => self.draw_band(chart, lower, upper, *color, range),
            Drawn::Level { y, style } => {
                draw_polyline(chart, vec![(range.0, *y), (range.1, *y)], *style)
            }
            Drawn::Points { y, color } => self.draw_points(chart, y, *color),
            Drawn::Marker { x, y, error, color } => {
                draw_marker(chart, (*x, *y), *error, *color, range)
            }
        }
    }

    /// A band: the area between `lower` and `upper`, shaded.
    fn draw_band(
        &self,
        chart: &mut Chart,
        lower: &[f64],
        upper: &[f64],
        c: usize,
        range: Range,
    ) -> Result<(), PlotError> {
        let fill = color(Some(c)).mix(BAND_OPACITY);
        let mut outline = drawn_points(chart, thinned(&self.t, upper, range));
        let mut bottom = drawn_points(chart, thinned(&self.t, lower, range));
        bottom.reverse();
        outline.extend(bottom);
        chart
            .draw_series(std::iter::once(Polygon::new(outline, fill.filled())))
            .map_err(|e| backend(&e))?;
        Ok(())
    }

    /// A dot at every value.
    fn draw_points(&self, chart: &mut Chart, y: &[f64], c: usize) -> Result<(), PlotError> {
        let style = color(Some(c)).filled();
        chart
            .draw_series(
                self.t
                    .iter()
                    .zip(y)
                    .map(|(&x, &y)| Circle::new((x, y), 4, style)),
            )
            .map_err(|e| backend(&e))?;
        Ok(())
    }
}

/// A marked point with its optional error bar `y ± error`.
fn draw_marker(
    chart: &mut Chart,
    (x, y): (f64, f64),
    error: Option<f64>,
    c: usize,
    (t0, t1): Range,
) -> Result<(), PlotError> {
    let stroke = color(Some(c)).stroke_width(2);
    if let Some(e) = error {
        // The bar, and caps a fixed share of the axis wide.
        let cap = 0.008 * (t1 - t0);
        let segments = [
            vec![(x, y - e), (x, y + e)],
            vec![(x - cap, y - e), (x + cap, y - e)],
            vec![(x - cap, y + e), (x + cap, y + e)],
        ];
        chart
            .draw_series(segments.into_iter().map(|s| PathElement::new(s, stroke)))
            .map_err(|e| backend(&e))?;
    }
    chart
        .draw_series(std::iter::once(Circle::new(
            (x, y),
            5,
            color(Some(c)).filled(),
        )))
        .map_err(|e| backend(&e))?;
    Ok(())
}

/// The points of `points` that change the drawn line by more than
/// [`SIMPLIFY_TOLERANCE_PX`] of the chart's pixels (measured before the
/// backend rounds them).
fn drawn_points(chart: &Chart, points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let (px, py) = chart.plotting_area().get_pixel_range();
    let (x, y) = (chart.x_range(), chart.y_range());
    let sx = f64::from(px.end - px.start) / (x.end - x.start);
    let sy = f64::from(py.end - py.start) / (y.end - y.start);
    if !(sx.is_finite() && sy.is_finite()) {
        return points;
    }
    let pixels: Vec<(f64, f64)> = points.iter().map(|&(x, y)| (x * sx, y * sy)).collect();
    simplified(&pixels, SIMPLIFY_TOLERANCE_PX)
        .into_iter()
        .map(|i| points[i])
        .collect()
}

fn draw_polyline(
    chart: &mut Chart,
    points: Vec<(f64, f64)>,
    style: Style,
) -> Result<(), PlotError> {
    let points = drawn_points(chart, points);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_bars_and_markers_widen_the_range() {
        let fig = Figure::new("m", "M", "t [s]", "q [rad]", vec![0.0, 1.0])
            .line("q", vec![0.0, 1.0], "q", Style::solid(1))
            .marker_with_error(2.0, 3.0, 0.5, "via point", 2);
        assert_eq!(fig.x_range(), (0.0, 2.0));
        let (_, hi) = y_range(&fig.resolve(&fig.layers).unwrap());
        assert!(hi >= 3.5);
        assert!(fig.to_svg().unwrap().contains("via point"));
    }
}

//! The legend: one entry per distinct label and sample, laid out in rows
//! in a band below the axes.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::fmt;

use super::{
    BAND_OPACITY, Figure, Layer, PlotError, Style, TEXT_PX, WIDTH, Y_LABEL_AREA, backend, color,
    font,
};

/// Dash and gap lengths of a dashed line, and of a dotted one, px.
pub(super) const DASH: (u32, u32) = (8, 5);
pub(super) const DOT: (u32, u32) = (2, 3);

/// Height of one legend row, px.
const LEGEND_ROW: i32 = 22;
/// Length of a legend's line sample, px.
const LEGEND_SAMPLE: i32 = 26;
/// Average advance of a sans-serif character relative to the font size, an
/// upper estimate used to lay out legend entries (SVG gives no metrics).
const CHAR_ADVANCE: f64 = 0.56;

/// What a legend entry shows beside its text.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Sample {
    Line(Style),
    Band(usize),
    Marker { color: usize, error: bool },
}

impl Layer {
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

/// A figure's legend: each distinct (label, sample) once, in drawing
/// order, laid out in rows that fit the figure's width.
pub(super) struct Legend {
    entries: Vec<(String, Sample)>,
    /// Each entry's row and left edge, px.
    placed: Vec<(usize, i32)>,
}

impl Legend {
    /// The legend of every layer of `figure`, the lower panel's included.
    pub(super) fn of(figure: &Figure) -> Legend {
        let mut entries: Vec<(String, Sample)> = Vec::new();
        for (label, sample) in figure.all_layers().filter_map(Layer::legend) {
            if !entries.iter().any(|(l, s)| l == label && *s == sample) {
                entries.push((label.to_string(), sample));
            }
        }
        let usable = WIDTH as i32 - Y_LABEL_AREA as i32 - 8;
        let mut placed = Vec::with_capacity(entries.len());
        let (mut row, mut x) = (0usize, 0i32);
        for (label, _) in &entries {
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
        Legend { entries, placed }
    }

    /// Height of the band the legend needs under the axes, px (0 without entries).
    pub(super) fn height(&self) -> u32 {
        match self.placed.last() {
            None => 0,
            Some((row, _)) => (row + 1) as u32 * LEGEND_ROW as u32 + 8,
        }
    }

    /// Draws the legend into its band.
    pub(super) fn draw(&self, area: &DrawingArea<SVGBackend, Shift>) -> Result<(), PlotError> {
        for ((label, sample), (row, x)) in self.entries.iter().zip(&self.placed) {
            let y = 4 + LEGEND_ROW / 2 + *row as i32 * LEGEND_ROW;
            draw_entry(area, label, *sample, (*x, y))?;
        }
        Ok(())
    }
}

/// One legend entry: its sample at `(x, y)` (y the row's middle) and its text.
fn draw_entry(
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

    #[test]
    fn equal_legend_entries_appear_once() {
        let t = vec![0.0, 1.0];
        let fig = Figure::new("g", "G", "t [s]", "q [rad]", t)
            .line("a", vec![0.0, 1.0], "rollout", Style::solid(1))
            .level(0.3, "goal", Style::reference())
            .level(0.8, "goal", Style::reference());
        assert_eq!(Legend::of(&fig).entries.len(), 2);
        let svg = fig.to_svg().unwrap();
        assert_eq!(svg.matches("\ngoal\n").count(), 1, "{svg}");
    }
}

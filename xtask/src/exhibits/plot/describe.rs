//! What a figure shows, in numbers: the text alternative of its image.
//!
//! A reader who cannot see the image gets what its horizontal axis spans
//! and, for every labelled series, the range it covers (a band: its widest
//! half-width; a level or a marker: where it lies; the lines without a legend
//! entry: how many and their range together), computed from the
//! figure's own columns, in the main axes and then in the lower panel. The
//! caption says what the figure is; this says what it shows.

use super::Style;
use super::{Figure, Layer};
use crate::exhibits::prose::{Notation, Place, number};

/// How the numbers of a description are written: three significant digits,
/// in plain text; zero as `0`.
fn significant(x: f64) -> String {
    if x == 0.0 {
        "0".to_string()
    } else {
        number(x, Notation::Significant(3), Place::Plain)
    }
}

/// The smallest and largest finite value of `values`.
fn range(values: &[f64]) -> Option<(f64, f64)> {
    values
        .iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, &v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// The range that covers both `a` and `b`.
fn union(a: Option<(f64, f64)>, b: Option<(f64, f64)>) -> Option<(f64, f64)> {
    match (a, b) {
        (Some((lo, hi)), Some((l, h))) => Some((lo.min(l), hi.max(h))),
        (one, None) | (None, one) => one,
    }
}

/// `lo to hi` in the description's digits, or one number when they agree.
fn span((lo, hi): (f64, f64)) -> String {
    let (lo, hi) = (significant(lo), significant(hi));
    if lo == hi {
        lo
    } else {
        format!("{lo} to {hi}")
    }
}

impl Figure {
    /// The figure's text alternative (see the module docs), for instance
    /// "u₁ [N] against t [s] from 0 to 0.198: logged: −19.6 to 50.8;
    /// predicted by the model: −19.7 to 49.8."
    pub fn description(&self) -> String {
        let mut text = format!("{} against {}", self.y_label, self.x_label);
        match range(&self.t) {
            Some(t) => text.push_str(&format!(" from {}", span(t))),
            // An empty figure (a bench not yet run) says so, in numbers.
            None => text.push_str(": no data yet, 0 points"),
        }
        let main = self.series(&self.layers);
        if !main.is_empty() {
            text.push_str(": ");
            text.push_str(&main.join("; "));
        }
        if let Some(panel) = &self.panel {
            let lower = self.series(&panel.layers);
            if !lower.is_empty() {
                text.push_str(&format!(". Below, {}: {}", panel.y_label, lower.join("; ")));
            }
        }
        text.push('.');
        text
    }

    /// What each labelled layer among `layers` covers, then the unlabelled
    /// lines together. An unlabelled line drawn like a labelled one (one of
    /// many demonstrations, say) counts as that label's.
    fn series(&self, layers: &[Layer]) -> Vec<String> {
        // How many lines pass `wanted`, and the range they cover together.
        let lines = |wanted: &dyn Fn(&Option<String>, &Style) -> bool| {
            layers
                .iter()
                .filter_map(|layer| match layer {
                    Layer::Line {
                        column,
                        label,
                        style,
                    } if wanted(label, style) => self.column(column).ok(),
                    _ => None,
                })
                .fold((0, None), |(n, covered), column| {
                    (n + 1, union(covered, range(column)))
                })
        };
        let labelled_styles: Vec<Style> = layers
            .iter()
            .filter_map(|layer| match layer {
                Layer::Line {
                    label: Some(_),
                    style,
                    ..
                } => Some(*style),
                _ => None,
            })
            .collect();
        let (n, rest) = lines(&|label, style| label.is_none() && !labelled_styles.contains(style));
        let mut parts: Vec<String> = layers
            .iter()
            .filter_map(|layer| match layer {
                Layer::Line {
                    column,
                    label: Some(label),
                    style,
                } => {
                    let (others, covered) = lines(&|other, s| other.is_none() && s == style);
                    let r = union(covered, range(self.column(column).ok()?))?;
                    Some(match others {
                        0 => format!("{label}: {}", span(r)),
                        n => format!("{label} ({} lines): {}", n + 1, span(r)),
                    })
                }
                Layer::Band {
                    half_width,
                    k,
                    label: Some(label),
                    ..
                } => {
                    let (_, widest) = range(self.column(half_width).ok()?)?;
                    Some(format!("{label}: up to ±{}", significant(k * widest)))
                }
                Layer::Level {
                    y,
                    label: Some(label),
                    ..
                } => Some(format!("{label}: at {}", significant(*y))),
                Layer::Marker {
                    x,
                    y,
                    label: Some(label),
                    ..
                } => Some(format!(
                    "{label}: at ({}, {})",
                    significant(*x),
                    significant(*y)
                )),
                _ => None,
            })
            .collect();
        if let Some(r) = rest {
            let more = if parts.is_empty() { "" } else { " more" };
            parts.push(match n {
                1 => format!("one{more} line: {}", span(r)),
                n => format!("{n}{more} lines: {}", span(r)),
            });
        }
        parts
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Panel, Style};
    use super::*;

    #[test]
    fn a_description_gives_each_labelled_series_its_range() {
        let fig = Figure::new("f", "A caption.", "t [s]", "u [N]", vec![0.0, 0.1, 0.2])
            .line(
                "measured",
                vec![-3.104, 24.0, 5.0],
                "measured",
                Style::solid(0),
            )
            .line("model", vec![1.0, 2.0, 3.0], "model", Style::dashed(1))
            .data("hidden", vec![7.0, 8.0, 9.0])
            .level(9.81, "g", Style::reference())
            .panel(Panel::new("error [N]").draw("hidden", Some("error"), Style::solid(2)));
        assert_eq!(
            fig.description(),
            "u [N] against t [s] from 0 to 0.200: measured: \u{2212}3.10 to 24.0; model: 1.00 \
             to 3.00; g: at 9.81. Below, error [N]: error: 7.00 to 9.00."
        );
        assert_ne!(fig.description(), fig.title);
        // Lines without a legend entry are counted together.
        let base = Figure::new("m", "Basis.", "t [s]", "φ", vec![0.0, 1.0])
            .line("a", vec![0.0, 1.0], "a", Style::solid(0))
            .data("b", vec![0.25, 0.5])
            .data("c", vec![0.0, 0.75]);
        let mut many = base.clone();
        many.layers.extend(["b", "c"].map(|c| Layer::Line {
            column: c.into(),
            label: None,
            style: Style::faint(),
        }));
        assert_eq!(
            many.description(),
            "φ against t [s] from 0 to 1.00: a: 0 to 1.00; 2 more lines: 0 to 0.750."
        );
        assert!(!base.description().contains("more line"));
        let empty = Figure::new("e", "Nothing yet.", "n", "t [s]", Vec::new());
        assert_eq!(
            empty.description(),
            "t [s] against n: no data yet, 0 points."
        );
    }
}

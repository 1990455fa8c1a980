//! A figure's data as CSV: the horizontal coordinate and every column,
//! each headed by its name and unit, in a short form that reads back as the
//! same number.

use super::Figure;

impl Figure {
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
    /// Numbers are written by `zmij` with the fewest significant digits that
    /// read back as the same number (`1.0`, `0.002`, an exponent for very
    /// small and very large ones), so the file holds exactly the values that
    /// were plotted.
    pub fn to_csv(&self) -> String {
        let mut out = self.csv_header().join(",");
        out.push('\n');
        // Written straight into the buffer: one allocation, not one per number.
        out.reserve(self.t.len() * (self.columns.len() + 1) * 20);
        let mut number = zmij::Buffer::new();
        for (k, t) in self.t.iter().enumerate() {
            out.push_str(number.format(*t));
            for c in &self.columns {
                out.push(',');
                out.push_str(number.format(c.values[k]));
            }
            out.push('\n');
        }
        out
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

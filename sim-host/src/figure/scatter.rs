//! Scatter panels side by side: predicted against true values, one panel per component,
//! with the 1:1 line (the trainer's predicted-vs-true figure), or one quantity against
//! another on their own ranges (`sim-host consistency`).

use std::path::Path;

use plotters::prelude::*;

use super::ticks::data_range;
use super::{Axes, AxisTicks, FigureError, PALETTE, chart, render};

/// One panel: named point sets drawn as dots over the 1:1 diagonal.
#[derive(Clone, Debug)]
pub struct ScatterPanel<'a> {
    /// Title above the panel.
    pub title: &'a str,
    /// X axis label with unit (the true value).
    pub x_label: &'a str,
    /// Y axis label with unit (the prediction).
    pub y_label: &'a str,
    /// Named point sets, each in its palette colour; non-finite points are left out.
    pub sets: Vec<(&'a str, &'a [(f64, f64)])>,
    /// True: x and y on one range with the 1:1 line (a prediction against its truth);
    /// false: each axis on its own data's range, no line.
    pub diagonal: bool,
}

/// Width and height of one panel.
const PANEL: (u32, u32) = (520, 520);

/// Draws `panels` left to right into one PNG (520 x 520 each); a panel with `diagonal` has x
/// and y on one common range so the diagonal is the 1:1 line.
pub fn write_scatter_panels(path: &Path, panels: &[ScatterPanel<'_>]) -> Result<(), FigureError> {
    if panels.is_empty() {
        return Err(FigureError::new(path, "no panel to draw"));
    }
    let mut ranges = Vec::with_capacity(panels.len());
    for (k, p) in panels.iter().enumerate() {
        let finite = || {
            p.sets
                .iter()
                .flat_map(|(_, pts)| pts.iter())
                .filter(|(x, y)| x.is_finite() && y.is_finite())
        };
        if finite().next().is_none() {
            return Err(FigureError::new(
                path,
                format!("panel {k}: no finite point"),
            ));
        }
        let padded = |(lo, hi): (f64, f64)| (lo - 0.04 * (hi - lo), hi + 0.04 * (hi - lo));
        ranges.push(match p.diagonal {
            true => {
                let r = padded(data_range(finite().flat_map(|&(x, y)| [x, y])));
                (r, r)
            }
            false => (
                padded(data_range(finite().map(|&(x, _)| x))),
                padded(data_range(finite().map(|&(_, y)| y))),
            ),
        });
    }
    let size = (PANEL.0 * panels.len() as u32, PANEL.1);
    render(path, size, |root| {
        let areas = root.split_evenly((1, panels.len()));
        for ((area, p), &(rx, ry)) in areas.iter().zip(panels).zip(&ranges) {
            let axes = Axes {
                x: rx,
                y: ry,
                x_ticks: AxisTicks::linear(rx.0, rx.1, 6),
                y_ticks: AxisTicks::linear(ry.0, ry.1, 6),
                x_label: p.x_label,
                y_label: p.y_label,
                caption: Some(p.title),
            };
            let mut ch = chart(area, &axes)?;
            if p.diagonal {
                ch.draw_series(std::iter::once(PathElement::new(
                    vec![(rx.0, rx.0), (rx.1, rx.1)],
                    BLACK.stroke_width(1),
                )))
                .map_err(|e| e.to_string())?;
            }
            for (k, (name, pts)) in p.sets.iter().enumerate() {
                let colour = PALETTE[k % PALETTE.len()];
                let dots = pts
                    .iter()
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
                    .map(move |&(x, y)| Circle::new((x, y), 1, colour.mix(0.5).filled()));
                ch.draw_series(dots)
                    .map_err(|e| e.to_string())?
                    .label(*name)
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
            }
            ch.configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font((super::FONT_FAMILY, 16))
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_panels_and_refuses_an_empty_one() {
        let dir = tempfile::tempdir().expect("tempdir");
        let a: Vec<(f64, f64)> = (0..500)
            .map(|i| {
                let x = i as f64 * 0.01 - 2.5;
                (x, x + 0.1 * (i as f64).sin())
            })
            .collect();
        let panel = |title| ScatterPanel {
            title,
            x_label: "true [m/s]",
            y_label: "estimate [m/s]",
            sets: vec![("bilstm", &a), ("physics", &a[..100])],
            diagonal: true,
        };
        let p = dir.path().join("scatter.png");
        write_scatter_panels(&p, &[panel("N"), panel("E"), panel("D")]).expect("draw");
        super::super::assert_png(&p, (3 * PANEL.0, PANEL.1));
        let free = ScatterPanel {
            diagonal: false,
            ..panel("against")
        };
        write_scatter_panels(&p, &[free]).expect("draw");
        super::super::assert_png(&p, PANEL);
        let nan = [(f64::NAN, 1.0)];
        let empty = ScatterPanel {
            title: "x",
            x_label: "x",
            y_label: "y",
            sets: vec![("nan", &nan)],
            diagonal: true,
        };
        assert!(write_scatter_panels(&p, &[empty]).is_err());
    }
}

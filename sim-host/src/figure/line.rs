//! Line charts: several named series (loss curves, estimator time series) with a legend,
//! axis labels, a title and an optional log10 y axis.

use std::path::Path;

use plotters::prelude::*;

use super::ticks::{data_range, decade_ticks};
use super::{Axes, AxisTicks, FigureError, PALETTE, chart, render};

/// One named series of (x, y) points; non-finite points (and, on a log axis, y <= 0) are
/// left out.
#[derive(Clone, Copy, Debug)]
pub struct Curve<'a> {
    /// Legend entry.
    pub name: &'a str,
    /// The points, in drawing order.
    pub points: &'a [(f64, f64)],
}

/// A line chart.
#[derive(Clone, Debug)]
pub struct LineChart<'a> {
    /// Title above the chart.
    pub title: &'a str,
    /// X axis label with unit.
    pub x_label: &'a str,
    /// Y axis label with unit.
    pub y_label: &'a str,
    /// Draw y on a log10 axis (decades labelled as powers of ten).
    pub log_y: bool,
    /// The series, each in its palette colour.
    pub series: Vec<Curve<'a>>,
}

const SIZE: (u32, u32) = (900, 560);
/// Height of one panel of a stacked figure.
const PANEL_HEIGHT: u32 = 380;

/// Draws `c` to `path` (PNG, 900 x 560).
pub fn write_line_chart(path: &Path, c: &LineChart<'_>) -> Result<(), FigureError> {
    let prepared = prepare(c).ok_or_else(|| FigureError::new(path, "no finite point to draw"))?;
    render(path, SIZE, |root| draw(root, c, &prepared))
}

/// Draws `charts` stacked top to bottom in one PNG (900 wide, 380 per panel): the three wind
/// components of one time series, for instance.
pub fn write_line_panels(path: &Path, charts: &[LineChart<'_>]) -> Result<(), FigureError> {
    let prepared: Vec<Prepared> = charts
        .iter()
        .enumerate()
        .map(|(k, c)| {
            prepare(c).ok_or_else(|| FigureError::new(path, format!("panel {k}: no finite point")))
        })
        .collect::<Result<_, _>>()?;
    if charts.is_empty() {
        return Err(FigureError::new(path, "no panel to draw"));
    }
    let size = (SIZE.0, PANEL_HEIGHT * charts.len() as u32);
    render(path, size, |root| {
        let areas = root.split_evenly((charts.len(), 1));
        for ((area, c), p) in areas.iter().zip(charts).zip(&prepared) {
            draw(area, c, p)?;
        }
        Ok(())
    })
}

/// A chart's finite points (y mapped to log10 on a log axis) and its axis ranges.
struct Prepared<'a> {
    series: Vec<(&'a str, Vec<(f64, f64)>)>,
    x: (f64, f64),
    y: (f64, f64),
}

fn prepare<'a>(c: &LineChart<'a>) -> Option<Prepared<'a>> {
    let keep = |&(x, y): &(f64, f64)| x.is_finite() && y.is_finite() && (!c.log_y || y > 0.0);
    let map = |(x, y): (f64, f64)| (x, if c.log_y { y.log10() } else { y });
    let series: Vec<(&str, Vec<(f64, f64)>)> = c
        .series
        .iter()
        .map(|s| {
            (
                s.name,
                s.points
                    .iter()
                    .filter(|p| keep(p))
                    .map(|&p| map(p))
                    .collect(),
            )
        })
        .collect();
    if series.iter().all(|(_, p)| p.is_empty()) {
        return None;
    }
    let all = || series.iter().flat_map(|(_, p)| p.iter());
    let x = data_range(all().map(|p| p.0));
    let (y_lo, y_hi) = data_range(all().map(|p| p.1));
    let pad = 0.04 * (y_hi - y_lo);
    // A log axis spans whole decades, so at least two decade ticks are labelled.
    let y = if c.log_y {
        let (lo, hi) = (y_lo.floor(), y_hi.ceil());
        (lo, if hi > lo { hi } else { lo + 1.0 })
    } else {
        (y_lo - pad, y_hi + pad)
    };
    Some(Prepared { series, x, y })
}

fn draw(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    c: &LineChart<'_>,
    p: &Prepared<'_>,
) -> Result<(), String> {
    let y_ticks = if c.log_y {
        let (values, labels) = decade_ticks(p.y.0, p.y.1, 8);
        AxisTicks { values, labels }
    } else {
        AxisTicks::linear(p.y.0, p.y.1, 8)
    };
    let axes = Axes {
        x: p.x,
        y: p.y,
        x_ticks: AxisTicks::linear(p.x.0, p.x.1, 9),
        y_ticks,
        x_label: c.x_label,
        y_label: c.y_label,
        caption: Some(c.title),
    };
    let mut ch = chart(area, &axes)?;
    for (k, (name, points)) in p.series.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        // One path per series (plotters' LineSeries needs a feature we do not build).
        ch.draw_series(std::iter::once(PathElement::new(
            points.clone(),
            colour.stroke_width(2),
        )))
        .map_err(|e| e.to_string())?
        .label(*name)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
    }
    ch.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((super::FONT_FAMILY, 16))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_linear_and_log_charts_and_refuses_an_empty_one() {
        let dir = tempfile::tempdir().expect("tempdir");
        let train: Vec<(f64, f64)> = (1..=200).map(|e| (e as f64, 2.0 / e as f64)).collect();
        let val: Vec<(f64, f64)> = (1..=200)
            .map(|e| (e as f64, 2.5 / (e as f64).sqrt()))
            .collect();
        for log_y in [false, true] {
            let p = dir.path().join(format!("loss_{log_y}.png"));
            let chart = LineChart {
                title: "loss",
                x_label: "epoch",
                y_label: "MSE [m^2/s^2]",
                log_y,
                series: vec![
                    Curve {
                        name: "train",
                        points: &train,
                    },
                    Curve {
                        name: "validation",
                        points: &val,
                    },
                ],
            };
            write_line_chart(&p, &chart).expect("draw");
            super::super::assert_png(&p, SIZE);
        }
        let empty = LineChart {
            title: "t",
            x_label: "x",
            y_label: "y",
            log_y: true,
            series: vec![Curve {
                name: "neg",
                points: &[(0.0, -1.0)],
            }],
        };
        assert!(write_line_chart(&dir.path().join("e.png"), &empty).is_err());
        let stacked = dir.path().join("stacked.png");
        let panel = |title| LineChart {
            title,
            x_label: "t [s]",
            y_label: "U [m/s]",
            log_y: false,
            series: vec![Curve {
                name: "train",
                points: &train,
            }],
        };
        write_line_panels(&stacked, &[panel("N"), panel("E"), panel("D")]).expect("draw");
        super::super::assert_png(&stacked, (SIZE.0, 3 * PANEL_HEIGHT));
        assert!(write_line_panels(&stacked, &[panel("N"), empty]).is_err());
    }
}

//! 2-D field images: panels of one scalar on a common colour scale (truth and reconstruction
//! slices side by side), with a colour bar.

use std::path::Path;

use plotters::prelude::*;

use super::ticks::data_range;
use super::{Axes, AxisTicks, FigureError, YLabels, chart, chart_with_y_labels, render};

/// One panel: a `nx x ny` image, `values[iy * nx + ix]` (x to the right, y up), and its title.
#[derive(Clone, Copy, Debug)]
pub struct FieldPanel<'a> {
    /// Title above the panel, e.g. `truth` or `reconstruction`.
    pub title: &'a str,
    /// The values, row by row from the bottom; non-finite cells are drawn grey.
    pub values: &'a [f64],
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
}

/// A figure of panels sharing axes and one colour scale.
#[derive(Clone, Debug)]
pub struct FieldImage<'a> {
    /// Title above the panels.
    pub title: &'a str,
    /// X axis label with unit.
    pub x_label: &'a str,
    /// Y axis label with unit.
    pub y_label: &'a str,
    /// Extent of the images along x (left edge of the first cell, right edge of the last).
    pub x_range: (f64, f64),
    /// Extent along y.
    pub y_range: (f64, f64),
    /// The colour bar's label with unit, e.g. `U_N [m/s]`.
    pub colour_label: &'a str,
    /// The panels, left to right.
    pub panels: Vec<FieldPanel<'a>>,
}

/// Viridis, sampled at nine points (perceptually uniform, readable in grey).
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// The colour of `u` in [0, 1] (clamped) on the viridis scale.
fn viridis(u: f64) -> RGBColor {
    let x = u.clamp(0.0, 1.0) * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + f * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

const PANEL: (u32, u32) = (520, 500);
const BAR_WIDTH: u32 = 150;

/// Draws `f` to `path` (PNG): the panels left to right, then the colour bar.
pub fn write_field_panels(path: &Path, f: &FieldImage<'_>) -> Result<(), FigureError> {
    if f.panels.is_empty() {
        return Err(FigureError::new(path, "no panel to draw"));
    }
    for p in &f.panels {
        if p.nx == 0 || p.ny == 0 || p.values.len() != p.nx * p.ny {
            return Err(FigureError::new(
                path,
                format!(
                    "panel `{}` has {} values: expected nx * ny = {} x {}",
                    p.title,
                    p.values.len(),
                    p.nx,
                    p.ny
                ),
            ));
        }
    }
    let (lo, hi) = data_range(f.panels.iter().flat_map(|p| p.values.iter().copied()));
    let n = f.panels.len() as u32;
    let size = (PANEL.0 * n + BAR_WIDTH, PANEL.1 + 50);
    render(path, size, |root| {
        let root = root
            .titled(f.title, (super::FONT_FAMILY, 24))
            .map_err(|e| e.to_string())?;
        let (images, bar) = root.split_horizontally(PANEL.0 * n);
        for (panel, area) in f
            .panels
            .iter()
            .zip(images.split_evenly((1, f.panels.len())))
        {
            let axes = Axes {
                x: f.x_range,
                y: f.y_range,
                x_ticks: AxisTicks::linear(f.x_range.0, f.x_range.1, 6),
                y_ticks: AxisTicks::linear(f.y_range.0, f.y_range.1, 6),
                x_label: f.x_label,
                y_label: f.y_label,
                caption: Some(panel.title),
            };
            let mut c = chart(&area, &axes)?;
            let dx = (f.x_range.1 - f.x_range.0) / panel.nx as f64;
            let dy = (f.y_range.1 - f.y_range.0) / panel.ny as f64;
            c.draw_series((0..panel.ny).flat_map(|iy| {
                (0..panel.nx).map(move |ix| {
                    let v = panel.values[iy * panel.nx + ix];
                    let colour = if v.is_finite() {
                        viridis((v - lo) / (hi - lo))
                    } else {
                        RGBColor(160, 160, 160)
                    };
                    // Neighbouring cells share their edge's exact value, so no rounding leaves
                    // a one-pixel gap between rows or columns.
                    let edge_x = |i: usize| f.x_range.0 + i as f64 * dx;
                    let edge_y = |i: usize| f.y_range.0 + i as f64 * dy;
                    Rectangle::new(
                        [(edge_x(ix), edge_y(iy)), (edge_x(ix + 1), edge_y(iy + 1))],
                        colour.filled(),
                    )
                })
            }))
            .map_err(|e| e.to_string())?;
        }
        // The colour bar: a chart whose y axis is the value, filled with the scale.
        let axes = Axes {
            x: (0.0, 1.0),
            y: (lo, hi),
            x_ticks: AxisTicks {
                values: vec![],
                labels: vec![],
            },
            y_ticks: AxisTicks::linear(lo, hi, 8),
            x_label: "",
            y_label: f.colour_label,
            caption: Some(" "),
        };
        let mut c = chart_with_y_labels(&bar, &axes, YLabels::Right)?;
        const STEPS: usize = 128;
        let dv = (hi - lo) / STEPS as f64;
        // Shared exact edges here too: lo + k dv + dv can round apart from lo + (k + 1) dv.
        let edge = |k: usize| lo + k as f64 * dv;
        c.draw_series((0..STEPS).map(|k| {
            Rectangle::new(
                [(0.0, edge(k)), (1.0, edge(k + 1))],
                viridis((k as f64 + 0.5) / STEPS as f64).filled(),
            )
        }))
        .map_err(|e| e.to_string())?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_scale_runs_dark_to_bright() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(-3.0), viridis(0.0));
    }

    /// RGB pixels of a PNG written by [`render`] (8-bit RGB).
    fn pixels(path: &Path) -> (usize, Vec<u8>) {
        let bytes = std::fs::read(path).expect("figure written");
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().expect("valid PNG");
        let mut buf = vec![0u8; reader.output_buffer_size().expect("size")];
        let info = reader.next_frame(&mut buf).expect("frame");
        buf.truncate(info.buffer_size());
        (info.width as usize, buf)
    }

    /// One panel of `values` (`nx` x `ny`) drawn to a PNG in `dir` and read back.
    struct Drawn {
        width: usize,
        height: usize,
        rgb: Vec<u8>,
    }

    impl Drawn {
        fn one_panel(dir: &Path, values: &[f64], nx: usize, ny: usize, colour_label: &str) -> Self {
            let p = dir.join(format!("panel{nx}x{ny}.png"));
            let fig = FieldImage {
                title: "panel",
                x_label: "x [m]",
                y_label: "z [m]",
                x_range: (-105.0, 105.0),
                y_range: (0.0, 1010.0),
                colour_label,
                panels: vec![FieldPanel {
                    title: "one",
                    values,
                    nx,
                    ny,
                }],
            };
            write_field_panels(&p, &fig).expect("draw");
            let (width, rgb) = pixels(&p);
            let height = rgb.len() / (3 * width);
            Self { width, height, rgb }
        }

        fn px(&self, x: usize, y: usize) -> &[u8] {
            &self.rgb[3 * (y * self.width + x)..3 * (y * self.width + x) + 3]
        }

        fn coloured(&self, x: usize, y: usize) -> bool {
            let q = self.px(x, y);
            q.iter().max().unwrap_or(&0) - q.iter().min().unwrap_or(&0) > 40
        }

        /// A white pixel between two coloured ones: a gap rounding left between cells.
        fn white_gap_at(&self, x: usize, y: usize) -> bool {
            self.px(x, y) == [255; 3] && self.coloured(x, y - 1) && self.coloured(x, y + 1)
        }
    }

    #[test]
    fn cells_tile_without_gaps() {
        // Row counts whose cell edges fall between pixels, where rounding once left a white
        // one-pixel line across the image (the truth's 64 levels over 1010 m among them).
        let dir = tempfile::tempdir().expect("tempdir");
        for (nx, ny) in [(32, 64), (32, 61), (13, 127), (64, 128), (32, 96)] {
            let values: Vec<f64> = (0..nx * ny).map(|i| (i / nx) as f64).collect();
            let img = Drawn::one_panel(dir.path(), &values, nx, ny, "v");
            let mut coloured_px = 0;
            for x in (100..420).step_by(3) {
                for y in 1..img.height - 1 {
                    coloured_px += usize::from(img.coloured(x, y));
                    assert!(
                        !img.white_gap_at(x, y),
                        "{nx} x {ny}: a white gap at pixel ({x}, {y}) between two coloured cells"
                    );
                }
            }
            assert!(
                coloured_px > 100 * 300,
                "{nx} x {ny}: {coloured_px} coloured pixels"
            );
        }
    }

    #[test]
    fn the_colour_bar_is_whole_and_labelled_on_its_right() {
        // The slice's range that once left a white line across the bar and labels under it.
        let dir = tempfile::tempdir().expect("tempdir");
        let (nx, ny) = (32, 64);
        let values: Vec<f64> = (0..nx * ny)
            .map(|i| 2.6173 + 7.2957 * i as f64 / (nx * ny - 1) as f64)
            .collect();
        let img = Drawn::one_panel(dir.path(), &values, nx, ny, "horizontal speed [m/s]");
        let (width, height) = (img.width, img.height);
        // The bar: the columns right of the panel coloured over most of the height.
        let bar: Vec<usize> = (PANEL.0 as usize..width)
            .filter(|&x| (0..height).filter(|&y| img.coloured(x, y)).count() > height / 2)
            .collect();
        let (first, last) = (bar[0], bar[bar.len() - 1]);
        assert!(last - first > 20, "bar columns {first}..{last}");
        for x in first + 2..last - 1 {
            for y in 1..height - 1 {
                assert!(
                    !img.white_gap_at(x, y),
                    "a white line across the colour bar at pixel ({x}, {y})"
                );
            }
        }
        // Tick labels: dark text right of the bar, and none in the strip left of it.
        let dark = |xs: std::ops::Range<usize>| {
            xs.flat_map(|x| (60..height - 60).map(move |y| (x, y)))
                .filter(|&(x, y)| img.px(x, y).iter().all(|&c| c < 100))
                .count()
        };
        assert!(
            dark(last + 3..last + 40) > 50,
            "no tick label right of the bar"
        );
        assert_eq!(
            dark(first - 12..first - 2),
            0,
            "tick labels left of the bar"
        );
    }

    #[test]
    fn draws_panels_and_refuses_a_wrong_size() {
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("slice.png");
        let (nx, ny) = (32, 24);
        let truth: Vec<f64> = (0..nx * ny)
            .map(|i| ((i % nx) as f64 * 0.3).sin() + (i / nx) as f64 * 0.05)
            .collect();
        let recon: Vec<f64> = truth.iter().map(|v| 0.8 * v).collect();
        let mut fig = FieldImage {
            title: "U_N at 100 m, t = 200 s",
            x_label: "east [m]",
            y_label: "north [m]",
            x_range: (-105.0, 105.0),
            y_range: (-105.0, 105.0),
            colour_label: "U_N [m/s]",
            panels: vec![
                FieldPanel {
                    title: "truth",
                    values: &truth,
                    nx,
                    ny,
                },
                FieldPanel {
                    title: "reconstruction",
                    values: &recon,
                    nx,
                    ny,
                },
            ],
        };
        write_field_panels(&p, &fig).expect("draw");
        super::super::assert_png(&p, (2 * PANEL.0 + BAR_WIDTH, PANEL.1 + 50));
        fig.panels[1].nx = 31;
        let err = write_field_panels(&p, &fig).expect_err("size");
        assert!(err.to_string().contains("reconstruction"), "{err}");
    }
}

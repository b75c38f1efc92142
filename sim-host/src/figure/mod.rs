//! The project's figures as PNG: histograms, line charts (loss curves, time series), scatter
//! panels (predicted against true) and 2-D field images (truth and reconstruction slices side
//! by side), all with nice 1-2-5 tick labels.
//!
//! Drawn with plotters into an RGB buffer and encoded with `png`; text uses the embedded
//! DejaVu Sans (Bitstream Vera licence, `sim-host/assets/fonts/`), so no system font library
//! is needed. Files are written under a temporary name and renamed when complete.

mod field;
mod histogram;
mod line;
mod scatter;
pub mod ticks;

pub use field::{FieldImage, FieldPanel, write_field_panels};
pub use histogram::{HistogramPanel, write_histograms};
pub use line::{Curve, LineChart, write_line_chart, write_line_panels};
pub use scatter::{ScatterPanel, write_scatter_panels};

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// A figure that could not be drawn or written: names the file and what failed.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw figure {}: {message}", path.display())]
pub struct FigureError {
    /// The figure's file.
    pub path: PathBuf,
    /// What failed.
    pub message: String,
}

impl FigureError {
    pub(crate) fn new(path: &Path, message: impl ToString) -> Self {
        Self {
            path: path.to_path_buf(),
            message: message.to_string(),
        }
    }
}

/// Ten distinguishable colours (matplotlib's "tab10"), for series and panels.
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

pub(crate) const FONT_FAMILY: &str = "sans-serif";

fn ensure_font() {
    static ONCE: Once = Once::new();
    // The embedded font is a valid TrueType file; if registration failed, text would be
    // missing and drawing reports the error.
    ONCE.call_once(|| {
        let _ = register_font(FONT_FAMILY, FontStyle::Normal, FONT);
    });
}

/// Ticks of one axis: positions and their labels.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct AxisTicks {
    pub values: Vec<f64>,
    pub labels: Vec<String>,
}

impl AxisTicks {
    /// Nice 1-2-5 ticks over [lo, hi].
    pub fn linear(lo: f64, hi: f64, max_ticks: usize) -> Self {
        let t = ticks::nice_ticks(lo, hi, max_ticks);
        Self {
            labels: t.labels(),
            values: t.values,
        }
    }

    /// The label of the tick at `v` (plotters asks by value).
    fn label_of(&self, v: f64) -> String {
        self.values
            .iter()
            .zip(&self.labels)
            .min_by(|a, b| (a.0 - v).abs().total_cmp(&(b.0 - v).abs()))
            .map_or_else(String::new, |(_, l)| l.clone())
    }
}

/// One set of axes: ranges, ticks and descriptions.
pub(crate) struct Axes<'a> {
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub x_ticks: AxisTicks,
    pub y_ticks: AxisTicks,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub caption: Option<&'a str>,
}

/// A linear f64 axis whose tick marks are exactly the given values (plotters would choose
/// its own).
#[derive(Clone, Debug)]
pub(crate) struct TickedRange {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl Ranged for TickedRange {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let f = (v - self.lo) / (self.hi - self.lo);
        let span = (limit.1 - limit.0) as f64;
        let f = if f.is_finite() {
            f.clamp(-10.0, 10.0)
        } else {
            0.5
        };
        limit.0 + (span * f).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

pub(crate) type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<TickedRange, TickedRange>>;

/// Builds a chart on `area` with the axes' exact ticks and labels, mesh drawn.
pub(crate) fn chart<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    axes: &Axes<'_>,
) -> Result<Chart<'a, 'b>, String> {
    chart_with_y_labels(area, axes, YLabels::Left)
}

/// Which side of the plot the y tick labels and description go.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum YLabels {
    /// Left, as in every chart but the colour bar.
    Left,
    /// Right: the colour bar's, so its labels run into the margin, never under the bar.
    Right,
}

/// [`chart`] with the y labels on the given side.
pub(crate) fn chart_with_y_labels<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    axes: &Axes<'_>,
    side: YLabels,
) -> Result<Chart<'a, 'b>, String> {
    let mut builder = ChartBuilder::on(area);
    builder.margin(14).x_label_area_size(52);
    match side {
        YLabels::Left => builder.y_label_area_size(76),
        YLabels::Right => builder.right_y_label_area_size(76),
    };
    if let Some(caption) = axes.caption {
        builder.caption(caption, (FONT_FAMILY, 20));
    }
    let mut chart = builder
        .build_cartesian_2d(
            TickedRange {
                lo: axes.x.0,
                hi: axes.x.1,
                ticks: axes.x_ticks.values.clone(),
            },
            TickedRange {
                lo: axes.y.0,
                hi: axes.y.1,
                ticks: axes.y_ticks.values.clone(),
            },
        )
        .map_err(|e| e.to_string())?;
    let x_fmt = |v: &f64| axes.x_ticks.label_of(*v);
    let y_fmt = |v: &f64| axes.y_ticks.label_of(*v);
    chart
        .configure_mesh()
        .x_desc(axes.x_label)
        .y_desc(axes.y_label)
        .bold_line_style(RGBColor(225, 225, 225))
        .label_style((FONT_FAMILY, 16))
        .axis_desc_style((FONT_FAMILY, 18))
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(chart)
}

/// Draws into a white `size` canvas with `draw` and writes it to `path` as PNG, atomically.
pub(crate) fn render(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), String>,
) -> Result<(), FigureError> {
    ensure_font();
    let (w, h) = size;
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| FigureError::new(path, e))?;
        draw(&root).map_err(|e| FigureError::new(path, e))?;
        root.present().map_err(|e| FigureError::new(path, e))?;
    }
    let mut png_bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png_bytes, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(|e| FigureError::new(path, e))?;
        writer
            .write_image_data(&buf)
            .map_err(|e| FigureError::new(path, e))?;
    }
    crate::output::write_atomic(path, &png_bytes).map_err(|e| FigureError::new(path, e))
}

#[cfg(test)]
pub(crate) fn assert_png(path: &Path, size: (u32, u32)) {
    let bytes = std::fs::read(path).expect("figure written");
    assert_eq!(&bytes[1..4], b"PNG");
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let reader = decoder.read_info().expect("valid PNG");
    let info = reader.info();
    assert_eq!((info.width, info.height), size);
}

//! The paper's Figures 11-13 for one reconstruction, the one module that draws them (`pinn
//! study --figures` and `windswarm run`): slices of the truth beside the reconstruction (x-y at
//! 700 m or the top of the tracks, y-z and x-z through the window's centre), as horizontal
//! speed and per component, and for the interpolation its error beside its posterior standard
//! deviation on the x-z slice; time series of the three components at the centre column;
//! vertical profiles of mean speed and direction for the truth, the mean wind, the
//! reconstruction and both baselines.

use std::path::Path;

use sim_host::atmosphere::{Atmosphere, WindNed};
use sim_host::figure::{
    Curve, FieldImage, FieldPanel, LineChart, write_field_panels, write_line_chart,
};
use sim_host::ned::{direction_from_deg, horizontal_speed, mean_wind};

use crate::data::Window;
use crate::reconstruct::Reconstruction;
use crate::scores::truth_at;

/// The components' names, and their tags in file names.
const COMPONENTS: [(&str, &str); 3] = [("U_N", "un"), ("U_E", "ue"), ("U_D", "ud")];
/// Cells along each axis of a slice image.
const SLICE_CELLS: usize = 48;
/// The paper's horizontal slice height, m, and time of the slices, s.
pub const SLICE_HEIGHT_M: f64 = 700.0;
pub const SLICE_TIME_S: f64 = 200.0;
/// Heights of the time series, m.
const SERIES_HEIGHTS: [f64; 2] = [300.0, 700.0];
/// Points of each time series.
const SERIES_POINTS: usize = 201;
/// Heights of the profile figures.
const PROFILE_LEVELS: usize = 50;
/// Points per horizontal axis averaged at each profile height.
const PROFILE_HORIZONTAL: usize = 8;
/// Time between the records averaged at each profile height, s.
const PROFILE_T_STEP_S: f64 = 20.0;

/// Where the slices cut the field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FigureCuts {
    /// Height of the x-y slice, m.
    pub height_m: f64,
    /// Time of every slice, s.
    pub time_s: f64,
}

impl FigureCuts {
    /// The paper's cuts (700 m, 200 s) within `window`, the x-y slice no higher than the top of
    /// the tracks when it is known (a short mission's field above it is the prior alone).
    pub fn paper(window: &Window, top_of_tracks: Option<f64>) -> Self {
        let top = top_of_tracks.unwrap_or(f64::INFINITY).min(window.height[1]);
        Self {
            height_m: SLICE_HEIGHT_M.min(top).max(window.height[0]),
            time_s: SLICE_TIME_S.clamp(window.t[0], window.t[1]),
        }
    }
}

/// Cell centres of `n` cells over `[lo, hi]`.
fn centres([lo, hi]: [f64; 2], n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * (i as f64 + 0.5) / n as f64)
        .collect()
}

fn centre([lo, hi]: [f64; 2]) -> f64 {
    0.5 * (lo + hi)
}

/// One slice plane: its file tag, title, axes and how an image cell maps to a point.
struct Plane {
    tag: &'static str,
    title: String,
    x_label: &'static str,
    y_label: &'static str,
    x: [f64; 2],
    y: [f64; 2],
    point: Box<dyn Fn(f64, f64) -> [f64; 4]>,
}

/// Draws every figure into `dir`; returns the file names.
pub fn write_figures(
    dir: &Path,
    atmo: &Atmosphere,
    r: &Reconstruction,
    cuts: FigureCuts,
) -> anyhow::Result<Vec<String>> {
    let mut files = slices(dir, atmo, r, cuts)?;
    files.extend(series(dir, atmo, r)?);
    files.extend(profiles(dir, atmo, r)?);
    Ok(files)
}

/// Two panels, truth and reconstruction (or any pair), on one colour scale.
fn write_pair(
    path: &Path,
    p: &Plane,
    title: &str,
    colour: &str,
    panels: [(&str, &[f64]); 2],
) -> anyhow::Result<()> {
    write_field_panels(
        path,
        &FieldImage {
            title,
            x_label: p.x_label,
            y_label: p.y_label,
            x_range: (p.x[0], p.x[1]),
            y_range: (p.y[0], p.y[1]),
            colour_label: colour,
            panels: panels
                .iter()
                .map(|(t, v)| FieldPanel {
                    title: t,
                    values: v,
                    nx: SLICE_CELLS,
                    ny: SLICE_CELLS,
                })
                .collect(),
        },
    )?;
    Ok(())
}

/// Figure 11: `slice_{xy,yz,xz}.png` (horizontal speed) and `slice_{plane}_{un,ue,ud}.png`,
/// truth beside reconstruction; `slice_xz_std.png` for the interpolation.
fn slices(
    dir: &Path,
    atmo: &Atmosphere,
    r: &Reconstruction,
    cuts: FigureCuts,
) -> anyhow::Result<Vec<String>> {
    let w = r.scaling.window;
    let FigureCuts {
        height_m: z,
        time_s: t,
    } = cuts;
    let (x0, y0) = (centre(w.north), centre(w.east));
    // x is north and y is east (DESIGN.md); the x-y slice is drawn as a map, east to the right.
    let planes = [
        Plane {
            tag: "xy",
            title: format!("z = {z:.0} m, t = {t:.0} s"),
            x_label: "y (east) [m]",
            y_label: "x (north) [m]",
            x: w.east,
            y: w.north,
            point: Box::new(move |e, n| [n, e, z, t]),
        },
        Plane {
            tag: "yz",
            title: format!("x = {x0:.0} m, t = {t:.0} s"),
            x_label: "y (east) [m]",
            y_label: "z (height) [m]",
            x: w.east,
            y: w.height,
            point: Box::new(move |e, h| [x0, e, h, t]),
        },
        Plane {
            tag: "xz",
            title: format!("y = {y0:.0} m, t = {t:.0} s"),
            x_label: "x (north) [m]",
            y_label: "z (height) [m]",
            x: w.north,
            y: w.height,
            point: Box::new(move |n, h| [n, y0, h, t]),
        },
    ];
    let mut files = Vec::new();
    for p in &planes {
        let (xs, ys) = (centres(p.x, SLICE_CELLS), centres(p.y, SLICE_CELLS));
        // Row by row from the bottom, as the panels expect.
        let points: Vec<[f64; 4]> = ys
            .iter()
            .flat_map(|&b| xs.iter().map(move |&a| (a, b)))
            .map(|(a, b)| (p.point)(a, b))
            .collect();
        let truth_wind = truth_at(atmo, &points).full;
        let rec_wind = r.field(&points);
        let truth: Vec<f64> = truth_wind.iter().copied().map(horizontal_speed).collect();
        let rec: Vec<f64> = rec_wind.iter().copied().map(horizontal_speed).collect();
        let file = format!("slice_{}.png", p.tag);
        write_pair(
            &dir.join(&file),
            p,
            &format!("horizontal wind speed at {}", p.title),
            "horizontal speed [m/s]",
            [("truth", &truth), (r.label(), &rec)],
        )?;
        files.push(file);
        for (c, (name, tag)) in COMPONENTS.iter().enumerate() {
            let tv: Vec<f64> = truth_wind.iter().map(|v| v.to_array()[c]).collect();
            let rv: Vec<f64> = rec_wind.iter().map(|v| v.to_array()[c]).collect();
            let file = format!("slice_{}_{tag}.png", p.tag);
            write_pair(
                &dir.join(&file),
                p,
                &format!("{name} at {}", p.title),
                &format!("{name} [m/s]"),
                [("truth", &tv), (r.label(), &rv)],
            )?;
            files.push(file);
        }
        // Where the interpolation says it is sure: its posterior standard deviation of the
        // speed beside the error it made, on one scale.
        if let (Some(oi), "xz") = (&r.oi, p.tag) {
            let sd = oi.posterior.std(&points, oi.local_observations);
            let speed_sd: Vec<f64> = rec_wind
                .iter()
                .zip(&sd)
                .map(|(w, s)| {
                    let v = w.to_array();
                    let h = v[0].hypot(v[1]).max(1e-9);
                    ((v[0] * s[0]).powi(2) + (v[1] * s[1]).powi(2)).sqrt() / h
                })
                .collect();
            let err: Vec<f64> = truth.iter().zip(&rec).map(|(t, r)| (t - r).abs()).collect();
            let file = "slice_xz_std.png".to_string();
            write_pair(
                &dir.join(&file),
                p,
                &format!(
                    "horizontal wind speed at {}: error and posterior standard deviation",
                    p.title
                ),
                "speed [m/s]",
                [
                    ("|truth - reconstruction|", &err),
                    ("posterior std", &speed_sd),
                ],
            )?;
            files.push(file);
        }
    }
    Ok(files)
}

/// One time series height: (height, truth, reconstruction).
type Column = (f64, Vec<WindNed<f64>>, Vec<WindNed<f64>>);

/// Figure 12: `series_{un,ue,ud}.png`, each component against time at the window's centre
/// column, at 300 m and 700 m, truth and reconstruction.
fn series(dir: &Path, atmo: &Atmosphere, r: &Reconstruction) -> anyhow::Result<Vec<String>> {
    let w = r.scaling.window;
    let (x0, y0) = (centre(w.north), centre(w.east));
    let ts: Vec<f64> = (0..SERIES_POINTS)
        .map(|k| w.t[0] + (w.t[1] - w.t[0]) * k as f64 / (SERIES_POINTS - 1) as f64)
        .collect();
    let columns: Vec<Column> = SERIES_HEIGHTS
        .iter()
        .map(|&h| {
            let pts: Vec<[f64; 4]> = ts.iter().map(|&t| [x0, y0, h, t]).collect();
            (h, truth_at(atmo, &pts).full, r.field(&pts))
        })
        .collect();
    let mut files = Vec::new();
    for (c, (name, tag)) in COMPONENTS.iter().enumerate() {
        let line = |v: &[WindNed<f64>]| -> Vec<(f64, f64)> {
            ts.iter()
                .zip(v)
                .map(|(&t, w)| (t, w.to_array()[c]))
                .collect()
        };
        let owned: Vec<(String, Vec<(f64, f64)>)> = columns
            .iter()
            .flat_map(|(h, truth, recon)| {
                [
                    (format!("truth, z = {h:.0} m"), line(truth)),
                    (format!("{}, z = {h:.0} m", r.label()), line(recon)),
                ]
            })
            .collect();
        let file = format!("series_{tag}.png");
        write_line_chart(
            &dir.join(&file),
            &LineChart {
                title: &format!("{name} at x = {x0:.0} m, y = {y0:.0} m"),
                x_label: "time [s]",
                y_label: &format!("{name} [m/s]"),
                log_y: false,
                series: owned
                    .iter()
                    .map(|(n, p)| Curve { name: n, points: p })
                    .collect(),
            },
        )?;
        files.push(file);
    }
    Ok(files)
}

/// Figure 13: `profile_speed.png`, `profile_direction.png`: the truth (plane and window mean
/// of the full field), the turbulence-free mean wind, the reconstruction and both baselines.
fn profiles(dir: &Path, atmo: &Atmosphere, r: &Reconstruction) -> anyhow::Result<Vec<String>> {
    let w = r.scaling.window;
    let heights = centres(w.height, PROFILE_LEVELS);
    let (xs, ys) = (
        centres(w.north, PROFILE_HORIZONTAL),
        centres(w.east, PROFILE_HORIZONTAL),
    );
    let nt = ((w.t[1] - w.t[0]) / PROFILE_T_STEP_S).floor() as usize;
    let times: Vec<f64> = (0..=nt)
        .map(|k| w.t[0] + k as f64 * PROFILE_T_STEP_S)
        .collect();
    let per_level = xs.len() * ys.len() * times.len();
    let mut points = Vec::with_capacity(heights.len() * per_level);
    for &h in &heights {
        for &t in &times {
            for &n in &xs {
                points.extend(ys.iter().map(|&e| [n, e, h, t]));
            }
        }
    }
    let level_means = |winds: &[WindNed<f64>]| -> Vec<WindNed<f64>> {
        winds.chunks(per_level).map(mean_wind).collect()
    };
    let truth = level_means(&truth_at(atmo, &points).full);
    let rec = level_means(&r.field(&points));
    let mean: Vec<WindNed<f64>> = heights
        .iter()
        .map(|&h| {
            let at_times: Vec<WindNed<f64>> =
                times.iter().map(|&t| atmo.mean_wind().at(h, t)).collect();
            mean_wind(&at_times)
        })
        .collect();
    let p_est: Vec<WindNed<f64>> = heights
        .iter()
        .map(|&h| r.profile_of_estimates.at(h))
        .collect();
    let p_true: Vec<WindNed<f64>> = heights
        .iter()
        .map(|&h| r.profile_of_true_wind.at(h))
        .collect();
    let fields = [
        ("truth (plane and time mean)", &truth),
        ("mean wind (turbulence-free)", &mean),
        (r.label(), &rec),
        ("profile of estimates", &p_est),
        ("profile of true wind at UAS", &p_true),
    ];
    let mut files = Vec::new();
    for (file, title, x_label, f) in [
        (
            "profile_speed.png",
            "mean horizontal wind speed",
            "speed [m/s]",
            horizontal_speed as fn(WindNed<f64>) -> f64,
        ),
        (
            "profile_direction.png",
            "mean wind direction (from, clockwise from north)",
            "direction [deg]",
            direction_from_deg,
        ),
    ] {
        let curves: Vec<(&str, Vec<(f64, f64)>)> = fields
            .iter()
            .map(|(name, winds)| {
                let pts = winds
                    .iter()
                    .zip(&heights)
                    .map(|(&v, &h)| (f(v), h))
                    .collect();
                (*name, pts)
            })
            .collect();
        write_line_chart(
            &dir.join(file),
            &LineChart {
                title,
                x_label,
                y_label: "height [m]",
                log_y: false,
                series: curves
                    .iter()
                    .map(|(name, points)| Curve { name, points })
                    .collect(),
            },
        )?;
        files.push(file.to_string());
    }
    Ok(files)
}

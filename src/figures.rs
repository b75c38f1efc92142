//! The pipeline's figures, through sim-host's one figure module: the reconstruction's slices
//! beside the truth and its vertical profiles beside the baselines (the paper's Figures 11-13),
//! and one vehicle's local estimates against time. The loss curve is pinn's (`recon.loss.png`).

use std::path::Path;

use pinn::reconstruct::Reconstruction;
use sim_host::atmosphere::{Atmosphere, WindNed};
use sim_host::eval::replay::ReplayedSample;
use sim_host::figure::{
    Curve, FieldImage, FieldPanel, LineChart, write_field_panels, write_line_chart,
};
use sim_host::ned::{direction_from_deg, height_of_down, horizontal_speed, mean_wind};

/// Height of the horizontal slice when the mission reaches it (the paper's), m.
pub const SLICE_HEIGHT_M: f64 = 700.0;
/// Cells along each axis of a slice image.
const SLICE_CELLS: usize = 48;
/// Heights of the profile figures.
const PROFILE_LEVELS: usize = 50;
/// Points per horizontal axis averaged at each profile height.
const PROFILE_HORIZONTAL: usize = 8;
/// Time between the records averaged at each profile height, s.
const PROFILE_T_STEP_S: f64 = 20.0;

/// Draws every figure into `out_dir`; returns the file names. `network` says whether the
/// estimates came from a network (its series is drawn) or from the drag inversion alone.
pub fn draw_all(
    out_dir: &Path,
    atmo: &Atmosphere,
    recon: &Reconstruction,
    samples: &[ReplayedSample],
    network: bool,
) -> anyhow::Result<Vec<String>> {
    let mut files = slices(out_dir, atmo, recon, samples)?;
    files.extend(profiles(out_dir, atmo, recon)?);
    files.extend(estimate_series(out_dir, samples, network)?);
    Ok(files)
}

/// The true wind at `points` (north, east, height, t): pinn's one sampler of the truth.
fn truth_at(atmo: &Atmosphere, points: &[[f64; 4]]) -> Vec<WindNed<f64>> {
    pinn::scores::truth_at(atmo, points).full
}

/// Cell centres of `n` cells over `[lo, hi]`.
fn centres([lo, hi]: [f64; 2], n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * (i as f64 + 0.5) / n as f64)
        .collect()
}

/// One slice plane: its axes and how an image cell maps to a point.
struct Plane {
    file: &'static str,
    title: String,
    x_label: &'static str,
    y_label: &'static str,
    x: [f64; 2],
    y: [f64; 2],
    point: Box<dyn Fn(f64, f64) -> [f64; 4]>,
}

/// Horizontal wind speed on x-y (at [`SLICE_HEIGHT_M`] or the mission top), y-z (x = 0) and
/// x-z (y = 0) slices at mid-mission, truth beside reconstruction.
fn slices(
    out_dir: &Path,
    atmo: &Atmosphere,
    recon: &Reconstruction,
    samples: &[ReplayedSample],
) -> anyhow::Result<Vec<String>> {
    let w = recon.scaling.window;
    let t = 0.5 * (w.t[0] + w.t[1]);
    let top = samples
        .iter()
        .map(|s| height_of_down(s.pos[2]))
        .fold(f64::NEG_INFINITY, f64::max);
    let z = SLICE_HEIGHT_M.min(top).max(w.height[0]);
    // x is north and y is east (DESIGN.md); the x-y slice is drawn as a map, east to the right.
    let planes = [
        Plane {
            file: "slice_xy.png",
            title: format!("horizontal wind speed at z = {z:.0} m, t = {t:.0} s"),
            x_label: "y (east) [m]",
            y_label: "x (north) [m]",
            x: w.east,
            y: w.north,
            point: Box::new(move |e, n| [n, e, z, t]),
        },
        Plane {
            file: "slice_yz.png",
            title: format!("horizontal wind speed at x = 0 m, t = {t:.0} s"),
            x_label: "y (east) [m]",
            y_label: "z (height) [m]",
            x: w.east,
            y: w.height,
            point: Box::new(move |e, h| [0.0, e, h, t]),
        },
        Plane {
            file: "slice_xz.png",
            title: format!("horizontal wind speed at y = 0 m, t = {t:.0} s"),
            x_label: "x (north) [m]",
            y_label: "z (height) [m]",
            x: w.north,
            y: w.height,
            point: Box::new(move |n, h| [n, 0.0, h, t]),
        },
    ];
    let mut files = Vec::new();
    for p in planes {
        let (xs, ys) = (centres(p.x, SLICE_CELLS), centres(p.y, SLICE_CELLS));
        // Row by row from the bottom, as the panels expect.
        let points: Vec<[f64; 4]> = ys
            .iter()
            .flat_map(|&b| xs.iter().map(move |&a| (a, b)))
            .map(|(a, b)| (p.point)(a, b))
            .collect();
        let truth: Vec<f64> = truth_at(atmo, &points)
            .into_iter()
            .map(horizontal_speed)
            .collect();
        let rec_wind = recon.field(&points);
        let rec: Vec<f64> = rec_wind.iter().copied().map(horizontal_speed).collect();
        write_field_panels(
            &out_dir.join(p.file),
            &FieldImage {
                title: &p.title,
                x_label: p.x_label,
                y_label: p.y_label,
                x_range: (p.x[0], p.x[1]),
                y_range: (p.y[0], p.y[1]),
                colour_label: "horizontal speed [m/s]",
                panels: vec![
                    FieldPanel {
                        title: "truth",
                        values: &truth,
                        nx: xs.len(),
                        ny: ys.len(),
                    },
                    FieldPanel {
                        title: recon.label(),
                        values: &rec,
                        nx: xs.len(),
                        ny: ys.len(),
                    },
                ],
            },
        )?;
        files.push(p.file.to_string());
        // Where the interpolation says it is sure: its posterior standard deviation of the
        // speed beside the error it made, on one scale.
        if let (Some(oi), "slice_xz.png") = (&recon.oi, p.file) {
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
            let file = "slice_xz_std.png";
            write_field_panels(
                &out_dir.join(file),
                &FieldImage {
                    title: &format!("{}: error and posterior standard deviation", p.title),
                    x_label: p.x_label,
                    y_label: p.y_label,
                    x_range: (p.x[0], p.x[1]),
                    y_range: (p.y[0], p.y[1]),
                    colour_label: "speed [m/s]",
                    panels: vec![
                        FieldPanel {
                            title: "|truth - reconstruction|",
                            values: &err,
                            nx: xs.len(),
                            ny: ys.len(),
                        },
                        FieldPanel {
                            title: "posterior std",
                            values: &speed_sd,
                            nx: xs.len(),
                            ny: ys.len(),
                        },
                    ],
                },
            )?;
            files.push(file.to_string());
        }
    }
    Ok(files)
}

/// Mean speed and direction against height: the truth (plane and window mean of the full
/// field), the turbulence-free mean wind, the reconstruction and both baselines.
fn profiles(
    out_dir: &Path,
    atmo: &Atmosphere,
    recon: &Reconstruction,
) -> anyhow::Result<Vec<String>> {
    let w = recon.scaling.window;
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
    let truth = level_means(&truth_at(atmo, &points));
    let rec = level_means(&recon.field(&points));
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
        .map(|&h| recon.profile_of_estimates.at(h))
        .collect();
    let p_true: Vec<WindNed<f64>> = heights
        .iter()
        .map(|&h| recon.profile_of_true_wind.at(h))
        .collect();
    let fields = [
        ("truth (plane and time mean)", &truth),
        ("mean wind (turbulence-free)", &mean),
        (recon.label(), &rec),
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
            &out_dir.join(file),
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

/// The first vehicle's local estimates against time, one figure per component: the network's
/// answers (where it answered), the drag inversion, the label (filtered truth) and the truth.
fn estimate_series(
    out_dir: &Path,
    samples: &[ReplayedSample],
    network: bool,
) -> anyhow::Result<Vec<String>> {
    let Some(uas) = samples.iter().map(|s| s.uas).min() else {
        return Ok(Vec::new());
    };
    let own: Vec<&ReplayedSample> = samples.iter().filter(|s| s.uas == uas).collect();
    let mut files = Vec::new();
    for (k, (file, name)) in [
        ("estimates_un.png", "U_N"),
        ("estimates_ue.png", "U_E"),
        ("estimates_ud.png", "U_D"),
    ]
    .into_iter()
    .enumerate()
    {
        let series_of = |f: &dyn Fn(&ReplayedSample) -> Option<f64>| -> Vec<(f64, f64)> {
            own.iter().filter_map(|s| f(s).map(|v| (s.t, v))).collect()
        };
        let net = series_of(&|s| {
            (s.is_scored() && s.estimate.source == estimator_core::Source::Network)
                .then(|| f64::from(s.estimate.wind.to_array()[k]))
        });
        let phys = series_of(&|s| Some(f64::from(s.estimate.physics.to_array()[k])));
        let label = series_of(&|s| Some(s.truth_filtered.to_array()[k]));
        let truth = series_of(&|s| Some(s.truth.to_array()[k]));
        // Drawn in this order, so the estimates lie on top of the truth they are scored on.
        let mut series = vec![
            Curve {
                name: "truth",
                points: &truth,
            },
            Curve {
                name: "label (21-sample median of truth)",
                points: &label,
            },
            Curve {
                name: "physics (drag inversion)",
                points: &phys,
            },
        ];
        if network {
            series.push(Curve {
                name: "network",
                points: &net,
            });
        }
        let title = format!("UAS {uas}: local estimate of {name}");
        let y_label = format!("{name} [m/s]");
        write_line_chart(
            &out_dir.join(file),
            &LineChart {
                title: &title,
                x_label: "time since mission start [s]",
                y_label: &y_label,
                log_y: false,
                series,
            },
        )?;
        files.push(file.to_string());
    }
    Ok(files)
}

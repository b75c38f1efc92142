//! The paper's Figures 11-13 for one reconstruction: truth and reconstruction slices
//! (x-y at 700 m, y-z at x = 0, x-z at y = 0, at t = 200 s), time series of the three
//! components at fixed points, and vertical profiles of mean speed and direction for the truth,
//! the reconstruction and both baselines.

use std::path::Path;

use sim_host::atmosphere::{Atmosphere, WindNed};
use sim_host::figure::{
    Curve, FieldImage, FieldPanel, LineChart, write_field_panels, write_line_chart,
};
use sim_host::ned::{direction_from_deg, horizontal_speed, mean_wind};

use crate::reconstruct::Reconstruction;
use crate::scores::{profile_at, truth_at};

const COMPONENTS: [&str; 3] = ["U_N", "U_E", "U_D"];
/// Cells per slice axis.
const CELLS: usize = 48;
/// Heights of the time series, m.
const SERIES_HEIGHTS: [f64; 2] = [300.0, 700.0];

/// One slice of Figure 11: file tag, title, axis labels, axis ranges, and its points row by
/// row from the bottom.
struct Slice {
    tag: &'static str,
    title: String,
    labels: [&'static str; 2],
    ranges: [[f64; 2]; 2],
    points: Vec<[f64; 4]>,
}

/// A wind field as a function of a batch of points.
type FieldFn<'a> = &'a dyn Fn(&[[f64; 4]]) -> Vec<WindNed<f64>>;
/// (height, horizontally and time-averaged wind) per level.
type Profile = Vec<(f64, WindNed<f64>)>;

/// Writes fig11_*.png, fig12_*.png and fig13_*.png into `dir`.
pub fn write_figures(dir: &Path, atmo: &Atmosphere, r: &Reconstruction) -> anyhow::Result<()> {
    let w = r.scaling.window;
    let t = 200f64.clamp(w.t[0], w.t[1]);
    let z = 700f64.clamp(w.height[0], w.height[1]);
    let lin = |[lo, hi]: [f64; 2], n: usize| -> Vec<f64> {
        (0..n)
            .map(|i| lo + (hi - lo) * (i as f64 + 0.5) / n as f64)
            .collect()
    };
    let centre = |[lo, hi]: [f64; 2]| 0.5 * (lo + hi);
    let (xs, ys, zs) = (
        lin(w.north, CELLS),
        lin(w.east, CELLS),
        lin(w.height, CELLS),
    );
    let (x0, y0) = (centre(w.north), centre(w.east));
    let slice = |tag, title, labels: [&'static str; 2], ranges: [[f64; 2]; 2], points| Slice {
        tag,
        title,
        labels,
        ranges,
        points,
    };
    let slices = [
        slice(
            "xy",
            format!("x-y slice at z = {z:.0} m, t = {t:.0} s"),
            ["east y [m]", "north x [m]"],
            [w.east, w.north],
            xs.iter()
                .flat_map(|&x| ys.iter().map(move |&y| [x, y, z, t]))
                .collect(),
        ),
        slice(
            "yz",
            format!("y-z slice at x = {x0:.0} m, t = {t:.0} s"),
            ["east y [m]", "height z [m]"],
            [w.east, w.height],
            zs.iter()
                .flat_map(|&h| ys.iter().map(move |&y| [x0, y, h, t]))
                .collect(),
        ),
        slice(
            "xz",
            format!("x-z slice at y = {y0:.0} m, t = {t:.0} s"),
            ["north x [m]", "height z [m]"],
            [w.north, w.height],
            zs.iter()
                .flat_map(|&h| xs.iter().map(move |&x| [x, y0, h, t]))
                .collect(),
        ),
    ];
    for Slice {
        tag,
        title,
        labels: [xl, yl],
        ranges: [xr, yr],
        points: pts,
    } in &slices
    {
        let truth = truth_at(atmo, pts).full;
        let recon = r.field(pts);
        for (c, name) in COMPONENTS.iter().enumerate() {
            let tv: Vec<f64> = truth.iter().map(|v| v.to_array()[c]).collect();
            let rv: Vec<f64> = recon.iter().map(|v| v.to_array()[c]).collect();
            let colour = format!("{name} [m/s]");
            write_field_panels(
                &dir.join(format!("fig11_{tag}_{name}.png")),
                &FieldImage {
                    title: title.as_str(),
                    x_label: xl,
                    y_label: yl,
                    x_range: (xr[0], xr[1]),
                    y_range: (yr[0], yr[1]),
                    colour_label: &colour,
                    panels: vec![
                        FieldPanel {
                            title: "truth",
                            values: &tv,
                            nx: CELLS,
                            ny: CELLS,
                        },
                        FieldPanel {
                            title: r.label(),
                            values: &rv,
                            nx: CELLS,
                            ny: CELLS,
                        },
                    ],
                },
            )?;
        }
    }

    // Figure 12: time series at the domain's centre column.
    let ts: Vec<f64> = (0..=200)
        .map(|k| w.t[0] + (w.t[1] - w.t[0]) * k as f64 / 200.0)
        .collect();
    let mut columns = Vec::new();
    for &h in &SERIES_HEIGHTS {
        let pts: Vec<[f64; 4]> = ts.iter().map(|&t| [x0, y0, h, t]).collect();
        columns.push((h, truth_at(atmo, &pts).full, r.field(&pts)));
    }
    for (c, name) in COMPONENTS.iter().enumerate() {
        let mut owned: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for (h, truth, recon) in &columns {
            let line = |v: &[WindNed<f64>]| {
                ts.iter()
                    .zip(v)
                    .map(|(&t, w)| (t, w.to_array()[c]))
                    .collect()
            };
            owned.push((format!("truth, z = {h:.0} m"), line(truth)));
            owned.push((format!("{}, z = {h:.0} m", r.label()), line(recon)));
        }
        let title = format!("{name} at x = {x0:.0} m, y = {y0:.0} m");
        let y_label = format!("{name} [m/s]");
        write_line_chart(
            &dir.join(format!("fig12_series_{name}.png")),
            &LineChart {
                title: &title,
                x_label: "time [s]",
                y_label: &y_label,
                log_y: false,
                series: owned
                    .iter()
                    .map(|(n, p)| Curve { name: n, points: p })
                    .collect(),
            },
        )?;
    }

    // Figure 13: vertical profiles of the horizontally and time-averaged wind.
    let mut xyt = Vec::new();
    for &t in &lin(w.t, 10) {
        for &x in &lin(w.north, 8) {
            for &y in &lin(w.east, 8) {
                xyt.push([x, y, t]);
            }
        }
    }
    let heights = lin(w.height, 40);
    let avg = |f: FieldFn<'_>| -> Profile {
        heights
            .iter()
            .map(|&h| {
                let pts: Vec<[f64; 4]> = xyt.iter().map(|&[x, y, t]| [x, y, h, t]).collect();
                (h, mean_wind(&f(&pts)))
            })
            .collect()
    };
    let profiles: Vec<(&str, Profile)> = vec![
        ("truth", avg(&|p| truth_at(atmo, p).full)),
        ("mean truth", avg(&|p| truth_at(atmo, p).mean)),
        (r.label(), avg(&|p| r.field(p))),
        (
            "profile of estimates",
            avg(&|p| profile_at(&r.profile_of_estimates, p)),
        ),
        (
            "profile of true wind",
            avg(&|p| profile_at(&r.profile_of_true_wind, p)),
        ),
    ];
    for (tag, title, x_label, f) in [
        (
            "speed",
            "mean horizontal speed",
            "speed [m/s]",
            horizontal_speed as fn(WindNed<f64>) -> f64,
        ),
        (
            "direction",
            "mean wind direction",
            "direction the wind blows from [deg]",
            direction_from_deg,
        ),
    ] {
        let lines: Vec<(&str, Vec<(f64, f64)>)> = profiles
            .iter()
            .map(|(n, p)| (*n, p.iter().map(|&(h, v)| (f(v), h)).collect()))
            .collect();
        write_line_chart(
            &dir.join(format!("fig13_profile_{tag}.png")),
            &LineChart {
                title,
                x_label,
                y_label: "height [m]",
                log_y: false,
                series: lines
                    .iter()
                    .map(|(n, p)| Curve { name: n, points: p })
                    .collect(),
            },
        )?;
    }
    Ok(())
}

//! The evaluation's figures: per regime, one vehicle's estimates against its labels over the
//! mission (the paper's Figures 8-10), and predicted against true per component.

use crate::report::{Aligned, SmootherWidths, moving_average};
use anyhow::Result;
use sim_host::atmosphere::WindNed;
use sim_host::figure::{Curve, LineChart, ScatterPanel, write_line_panels, write_scatter_panels};
use std::path::Path;

const COMPONENTS: [&str; 3] = ["U_N", "U_E", "U_D"];
/// Every this many samples goes into the scatter (a test set has ~10^5 per regime).
const SCATTER_STRIDE: usize = 10;

/// Writes `timeseries_<regime>.png` (the first vehicle of each regime's first flight in
/// `flights`: label, Bi-LSTM, smoothed physics, per component) and `scatter.png` (the Bi-LSTM
/// and the smoothed physics against the labels, every regime, per component).
pub fn write_eval_figures(
    out: &Path,
    flights: &[(&str, &[Aligned])],
    smoother: SmootherWidths,
) -> Result<()> {
    let smoothed = |v: &Aligned| -> Vec<WindNed<f64>> {
        v.physics_history
            .iter()
            .map(|h| moving_average(h, smoother))
            .collect()
    };
    let [n, e, d] = smoother;
    let physics_name = format!("physics, causal mean of {n}/{e}/{d} samples (N/E/D)");
    let mut seen: Vec<&str> = Vec::new();
    for (regime, vehicles) in flights {
        let Some(v) = vehicles.iter().find(|v| !v.t.is_empty()) else {
            continue;
        };
        if seen.contains(regime) {
            continue;
        }
        seen.push(regime);
        let phys = smoothed(v);
        let pts = |src: &[WindNed<f64>], k: usize| -> Vec<(f64, f64)> {
            v.t.iter()
                .zip(src)
                .map(|(t, w)| (*t, w.to_array()[k]))
                .collect()
        };
        let series: Vec<[Vec<(f64, f64)>; 3]> = (0..3)
            .map(|k| [pts(&v.label, k), pts(&v.bilstm, k), pts(&phys, k)])
            .collect();
        let titles: Vec<String> = COMPONENTS
            .iter()
            .map(|c| format!("{regime} wind: {c}, one vehicle"))
            .collect();
        let charts: Vec<LineChart> = (0..3)
            .map(|k| LineChart {
                title: &titles[k],
                x_label: "time since mission start [s]",
                y_label: "wind [m/s]",
                log_y: false,
                series: vec![
                    Curve {
                        name: "label (median-21 truth)",
                        points: &series[k][0],
                    },
                    Curve {
                        name: "Bi-LSTM",
                        points: &series[k][1],
                    },
                    Curve {
                        name: &physics_name,
                        points: &series[k][2],
                    },
                ],
            })
            .collect();
        write_line_panels(&out.join(format!("timeseries_{regime}.png")), &charts)?;
    }
    let mut net: [Vec<(f64, f64)>; 3] = Default::default();
    let mut phys: [Vec<(f64, f64)>; 3] = Default::default();
    for v in flights.iter().flat_map(|(_, vs)| vs.iter()) {
        if v.bilstm.len() != v.label.len() {
            continue;
        }
        let sm = smoothed(v);
        for i in (0..v.label.len()).step_by(SCATTER_STRIDE) {
            let (label, bilstm, smooth) = (
                v.label[i].to_array(),
                v.bilstm[i].to_array(),
                sm[i].to_array(),
            );
            for k in 0..3 {
                net[k].push((label[k], bilstm[k]));
                phys[k].push((label[k], smooth[k]));
            }
        }
    }
    if net[0].is_empty() {
        return Ok(());
    }
    let titles: Vec<String> = COMPONENTS
        .iter()
        .map(|c| format!("{c}: estimate vs label"))
        .collect();
    let panels: Vec<ScatterPanel> = (0..3)
        .map(|k| ScatterPanel {
            title: &titles[k],
            x_label: "label [m/s]",
            y_label: "estimate [m/s]",
            sets: vec![("Bi-LSTM", &net[k]), (&physics_name, &phys[k])],
            diagonal: true,
        })
        .collect();
    write_scatter_panels(&out.join("scatter.png"), &panels)?;
    Ok(())
}

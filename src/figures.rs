//! The pipeline's own figure: one vehicle's local estimates against time. Figures 11-13 are
//! drawn by pinn's case runner (`pinn::case_run`), the loss curve by its training.

use std::path::Path;

use sim_host::eval::replay::ReplayedSample;
use sim_host::figure::{Curve, LineChart, write_line_chart};

/// The first vehicle's local estimates against time, one figure per component: the network's
/// answers (where it answered), the drag inversion, the label (filtered truth) and the truth.
pub fn estimate_series(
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

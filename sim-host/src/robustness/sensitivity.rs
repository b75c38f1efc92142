//! What an identification error costs the replayed estimate: the exact-state drag inversion's
//! added error against the identified constants' errors, fitted over every flight of the
//! study, and the accuracy the 10 % target (identified within 1.1 times the true airframe's
//! RMSE) asks of each constant.

use std::fmt::Write;

use super::table::ResultRow;

/// One identification's errors beside its truth and its reported 1-sigmas, per cent of the
/// truth.
#[derive(Clone, Debug, PartialEq)]
pub struct IdentificationError {
    pub seed: u64,
    pub cell: String,
    pub drag_xy_pct: f64,
    pub thrust_scale_pct: f64,
    pub drag_z_pct: f64,
    /// The reported 1-sigmas: thrust scale, drag per unit mass horizontally, vertically.
    pub sigma_pct: [f64; 3],
}

/// The target's allowance: the identified airframe's RMSE at most this times the true one's.
const TARGET_RATIO: f64 = 1.1;

/// One component's fit: the added variance `identified^2 - true^2` of each flight's
/// exact-state drag inversion as `k^2 e^2`, e the constant's error in per cent, by least
/// squares through the origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensitivity {
    /// k, m/s per per cent of error.
    pub per_pct: f64,
    /// Correlation of the added variance with e^2 over the flights.
    pub correlation: f64,
    /// RMS of the constant's error over the flights, per cent.
    pub rms_error_pct: f64,
    /// Mean over the flights of the true airframe's RMSE, m/s.
    pub true_rmse: f64,
    /// The RMS error that would leave the mean added variance within the target:
    /// `true_rmse sqrt(1.1^2 - 1) / k`, per cent.
    pub allowed_pct: f64,
    /// Flights fitted.
    pub flights: usize,
}

/// The fit for the horizontal error on the drag (`horizontal`) or the vertical error on the
/// thrust scale; None without two flights with both replays and an error.
pub fn sensitivity(
    rows: &[ResultRow],
    errors: &[IdentificationError],
    horizontal: bool,
) -> Option<Sensitivity> {
    let rmse = |seed: u64, cell: &str, model: &str| {
        rows.iter()
            .find(|r| {
                r.seed == seed
                    && r.cell == cell
                    && r.noise == "none"
                    && r.estimator == "physics"
                    && r.model == model
            })
            .map(|r| r.error(horizontal))
    };
    let points: Vec<(f64, f64, f64)> = errors
        .iter()
        .filter_map(|e| {
            let t = rmse(e.seed, &e.cell, "true")?;
            let i = rmse(e.seed, &e.cell, "identified")?;
            let err = match horizontal {
                true => e.drag_xy_pct,
                false => e.thrust_scale_pct,
            };
            Some((err * err, i * i - t * t, t))
        })
        .collect();
    let n = points.len();
    let xx: f64 = points.iter().map(|p| p.0 * p.0).sum();
    if n < 2 || xx <= 0.0 {
        return None;
    }
    let k2 = points.iter().map(|p| p.0 * p.1).sum::<f64>() / xx;
    let mean = |f: fn(&(f64, f64, f64)) -> f64| points.iter().map(f).sum::<f64>() / n as f64;
    let (mx, my) = (mean(|p| p.0), mean(|p| p.1));
    let cov = mean(|p| p.0 * p.1) - mx * my;
    let (vx, vy) = (mean(|p| p.0 * p.0) - mx * mx, mean(|p| p.1 * p.1) - my * my);
    let per_pct = k2.max(0.0).sqrt();
    let true_rmse = mean(|p| p.2);
    Some(Sensitivity {
        per_pct,
        correlation: cov / (vx * vy).sqrt(),
        rms_error_pct: mx.sqrt(),
        true_rmse,
        allowed_pct: true_rmse * (TARGET_RATIO * TARGET_RATIO - 1.0).sqrt() / per_pct,
        flights: n,
    })
}

/// The section of summary.md: both fits and what the target asks.
pub fn sensitivity_markdown(rows: &[ResultRow], errors: &[IdentificationError]) -> String {
    let mut s = format!(
        "What an identification error costs: each flight's added error with exact states (drag inversion, `identified^2 - true^2`) fitted as `(k e)^2`, e the identified constant's error in %; the allowed error is the RMS e that keeps the mean within {TARGET_RATIO} times the true airframe's RMSE.\n\n| error | constant | k, m/s per % | correlation | flights | RMS error of the flights, % | true airframe's RMSE, m/s | allowed RMS error, % |\n|---|---|---|---|---|---|---|---|\n",
    );
    for (horizontal, what, constant) in [
        (true, "horizontal", "drag per unit mass"),
        (false, "vertical", "thrust scale"),
    ] {
        if let Some(f) = sensitivity(rows, errors, horizontal) {
            let _ = writeln!(
                s,
                "| {what} | {constant} | {:.4} | {:.2} | {} | {:.2} | {:.3} | {:.2} |",
                f.per_pct, f.correlation, f.flights, f.rms_error_pct, f.true_rmse, f.allowed_pct
            );
        }
    }
    s.push('\n');
    s
}

/// The section of summary.md on the reported 1-sigmas: per constant, the RMS of error over
/// 1-sigma and the share of flights within one and two sigma (0.68 and 0.95 if calibrated).
pub fn calibration_markdown(errors: &[IdentificationError]) -> String {
    let mut s = String::from(
        "The identification's 1-sigma against its error, over every identification of the study (a calibrated 1-sigma gives an RMS of error / 1-sigma of 1, 68 % of them within one sigma and 95 % within two).\n\n| constant | identifications | RMS error, % | mean 1-sigma, % | RMS of error / 1-sigma | within 1 sigma | within 2 sigma |\n|---|---|---|---|---|---|---|\n",
    );
    let n = errors.len() as f64;
    if errors.is_empty() {
        return s;
    }
    for (k, name) in [
        "thrust scale",
        "drag per unit mass, horizontal",
        "drag per unit mass, vertical",
    ]
    .into_iter()
    .enumerate()
    {
        let err = |e: &IdentificationError| [e.thrust_scale_pct, e.drag_xy_pct, e.drag_z_pct][k];
        let z: Vec<f64> = errors.iter().map(|e| err(e) / e.sigma_pct[k]).collect();
        let rms = |v: &mut dyn Iterator<Item = f64>| (v.map(|x| x * x).sum::<f64>() / n).sqrt();
        let within = |m: f64| 100.0 * z.iter().filter(|z| z.abs() <= m).count() as f64 / n;
        let _ = writeln!(
            s,
            "| {name} | {} | {:.2} | {:.2} | {:.2} | {:.0} % | {:.0} % |",
            errors.len(),
            rms(&mut errors.iter().map(err)),
            errors.iter().map(|e| e.sigma_pct[k]).sum::<f64>() / n,
            rms(&mut z.iter().copied()),
            within(1.0),
            within(2.0)
        );
    }
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(seed: u64, model: &str, rmse: [f64; 3]) -> ResultRow {
        ResultRow {
            seed,
            cell: "paper airframe".into(),
            noise: "none".into(),
            estimator: "physics".into(),
            model: model.into(),
            rmse,
        }
    }

    /// Flights whose added error is exactly 0.02 m/s per % of drag and 0.5 per % of thrust
    /// give those back, with the allowance the target's arithmetic asks.
    #[test]
    fn an_exact_quadrature_law_is_recovered() {
        let mut rows = Vec::new();
        let mut errors = Vec::new();
        for (seed, (d, ts)) in [(1.0, 0.1), (-2.0, 0.3), (0.5, -0.2)]
            .into_iter()
            .enumerate()
        {
            let seed = seed as u64;
            let (h, v) = (0.06, 0.08);
            let hi = (h * h + (0.02f64 * d).powi(2)).sqrt();
            let vi = (v * v + (0.5f64 * ts).powi(2)).sqrt();
            rows.push(row(seed, "true", [h, h, v]));
            rows.push(row(seed, "identified", [hi, hi, vi]));
            // Rows of other estimators are not read.
            rows.push(ResultRow {
                estimator: "default.bin".into(),
                ..row(seed, "identified", [9.0; 3])
            });
            errors.push(IdentificationError {
                seed,
                cell: "paper airframe".into(),
                drag_xy_pct: d,
                thrust_scale_pct: ts,
                drag_z_pct: 2.0 * d,
                sigma_pct: [0.1, 1.0, 1.0],
            });
        }
        let h = sensitivity(&rows, &errors, true).unwrap();
        assert!((h.per_pct - 0.02).abs() < 1e-9, "{h:?}");
        assert!((h.correlation - 1.0).abs() < 1e-9, "{h:?}");
        assert_eq!(h.flights, 3);
        assert!((h.allowed_pct - 0.06 * 0.21f64.sqrt() / 0.02).abs() < 1e-9);
        let v = sensitivity(&rows, &errors, false).unwrap();
        assert!((v.per_pct - 0.5).abs() < 1e-9, "{v:?}");
        assert!((v.rms_error_pct - (0.14f64 / 3.0).sqrt()).abs() < 1e-9);
        let md = sensitivity_markdown(&rows, &errors);
        assert!(
            md.contains("| horizontal | drag per unit mass | 0.0200 | 1.00 | 3 |"),
            "{md}"
        );
        assert!(md.contains("| vertical | thrust scale | 0.5000 |"), "{md}");
        assert!(sensitivity(&rows[..2], &errors[..1], true).is_none());
        // Errors 1, -2, 0.5 sigma on the drag (RMS sqrt(5.25 / 3)); 1, 3, -2 on the thrust.
        let md = calibration_markdown(&errors);
        assert!(
            md.contains(
                "| drag per unit mass, horizontal | 3 | 1.32 | 1.00 | 1.32 | 67 % | 100 % |"
            ),
            "{md}"
        );
        assert!(
            md.contains("| thrust scale | 3 | 0.22 | 0.10 | 2.16 | 33 % | 67 % |"),
            "{md}"
        );
    }
}

//! `trainer eval` on a fixed tiny set: the table's shape, and every number recomputed here
//! independently by pushing each vehicle's frames through the core.

mod common;

use estimator_core::{
    Arch, Blob, EstimatorParams, LeF32, ModelMeta, NormStats, WindEstimator, WindNed,
};
use sim_host::eval::labels::{LABEL_MEDIAN_WIDTH, centred_median};
use sim_host::eval::metrics::ErrorAccumulator;
use std::collections::BTreeMap;
use trainer::data::{read_flight_log, read_manifest};
use trainer::export::{encode_blob, flatten};
use trainer::model::WindLstmConfig;
use trainer::report::evaluate;
use trainer::training::device;

const L: usize = 12;
type Net<'a> = WindEstimator<L, 4096, LeF32<'a>>;

#[test]
fn eval_table_matches_an_independent_replay() {
    let dir = tempfile::tempdir().unwrap();
    let (test, val, out) = (
        dir.path().join("test"),
        dir.path().join("val"),
        dir.path().join("report"),
    );
    common::tiny_dataset(&test, 900, 3);
    common::tiny_dataset(&val, 500, 3);

    let arch = Arch {
        hidden: 4,
        head_hidden: 8,
        window: L as u16,
        ..Arch::DEFAULT
    };
    let dev = device();
    dev.seed(5);
    let model = WindLstmConfig::from_arch(&arch).init(&dev);
    let mut norm = NormStats::IDENTITY;
    norm.feature_mean[6] = 24.0;
    norm.target_std = [3.0, 3.0, 0.5];
    let bytes = encode_blob(
        &arch,
        &ModelMeta::paper(arch.window),
        &norm,
        &flatten(&model, &arch).unwrap(),
    )
    .unwrap();
    let weights = dir.path().join("weights.bin");
    std::fs::write(&weights, &bytes).unwrap();

    let report = evaluate(&weights, &test, &val, &out, None).unwrap();
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("regime,estimator,component,rmse,rel_err")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3 * 3 * 3);
    assert_eq!(rows[0][..3], ["low", "bilstm", "N"]);
    assert_eq!(rows[26][..3], ["high", "physics_smoothed", "D"]);
    let raw = std::fs::read_to_string(out.join("metrics_raw.csv")).unwrap();
    assert_eq!(raw.lines().count(), 28);
    // The figures: one time series per regime, the scatter.
    for f in [
        "timeseries_low.png",
        "timeseries_moderate.png",
        "timeseries_high.png",
        "scatter.png",
    ] {
        let png = std::fs::read(out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!(&png[1..4], b"PNG", "{f}");
    }
    // The summary names the blob by its identity and the seeds by their standing.
    let summary = std::fs::read_to_string(out.join("summary.txt")).unwrap();
    let id = estimator_core::blob::identity(&bytes);
    assert!(summary.contains(&format!("(blob {id:08x})")), "{summary}");
    assert!(
        summary.contains("seeds in no set of seeds.toml"),
        "{summary}"
    );

    // Independent replay: the network's answer after frame k is for sample k + 1, scored
    // there against the label; the drag inversion of frame k + 1 (raw, and its causal mean
    // per component over the widths chosen on the validation set) too.
    let blob = Blob::new_checked(&bytes).unwrap();
    let params = EstimatorParams::DEFAULT;
    // Per vehicle: (network answers, inversions, labels).
    let replay_set = |dir: &std::path::Path, with_net: bool| {
        let mut out = Vec::new();
        for f in read_manifest(dir).unwrap() {
            let log = read_flight_log(&f.file).unwrap();
            for uas in log.vehicles() {
                let rows: Vec<_> = log.vehicle(uas).collect();
                let lab: Vec<[f64; 3]> = {
                    let c: [Vec<f64>; 3] = std::array::from_fn(|k| {
                        let v: Vec<f64> = rows.iter().map(|r| r.wind.to_array()[k]).collect();
                        centred_median(&v, LABEL_MEDIAN_WIDTH)
                    });
                    (0..rows.len())
                        .map(|i| [c[0][i], c[1][i], c[2][i]])
                        .collect()
                };
                let mut net = Net::new(blob.model(), &params).unwrap();
                let mut phys = Net::physics_only(&params);
                let n: Vec<[f64; 3]> = rows
                    .iter()
                    .map(|r| {
                        let e = net.push(&r.features(), r.euler.yaw as f32);
                        e.wind.to_array().map(f64::from)
                    })
                    .collect();
                let p: Vec<[f64; 3]> = rows
                    .iter()
                    .map(|r| {
                        let e = phys.push(&r.features(), r.euler.yaw as f32);
                        e.physics.to_array().map(f64::from)
                    })
                    .collect();
                out.push((
                    f.regime.clone(),
                    if with_net { n } else { Vec::new() },
                    p,
                    lab,
                ));
            }
        }
        out
    };
    let mean = |p: &[[f64; 3]], k: usize, w: usize, c: usize| -> f64 {
        let lo = (k + 2).saturating_sub(w);
        let v: Vec<f64> = p[lo..=k + 1]
            .iter()
            .map(|x| x[c])
            .filter(|x| x.is_finite())
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    // The smoother: per component, the width with the least squared error on validation.
    let val_vehicles = replay_set(&val, false);
    let widths: [usize; 3] = std::array::from_fn(|c| {
        let sse = |w: usize| -> f64 {
            let mut s = 0.0;
            for (_, _, p, lab) in &val_vehicles {
                for k in L - 1..p.len() - 1 {
                    if p[k + 1].iter().all(|x| x.is_finite()) {
                        s += (mean(p, k, w, c) - lab[k + 1][c]).powi(2);
                    }
                }
            }
            s
        };
        (1..=40).min_by(|a, b| sse(*a).total_cmp(&sse(*b))).unwrap()
    });
    assert_eq!(report.smoother, widths);
    let mut acc: BTreeMap<String, [ErrorAccumulator; 3]> = BTreeMap::new();
    for (regime, n, p, lab) in replay_set(&test, true) {
        let a = acc.entry(regime).or_default();
        for k in L - 1..p.len() - 1 {
            if !p[k + 1].iter().all(|x| x.is_finite()) {
                continue;
            }
            let y = WindNed::from_array(lab[k + 1]);
            let m: [f64; 3] = std::array::from_fn(|c| mean(&p, k, widths[c], c));
            a[0].add(WindNed::from_array(n[k]), y);
            a[1].add(WindNed::from_array(p[k + 1]), y);
            a[2].add(WindNed::from_array(m), y);
        }
    }
    let mut i = 0;
    for regime in ["low", "moderate", "high"] {
        for a in &acc[regime] {
            let c = a.finish();
            let (c_rmse, c_rel) = (c.rmse.to_array(), c.relative_error_pct.to_array());
            for k in 0..3 {
                let rmse: f64 = rows[i][3].parse().unwrap();
                let rel: f64 = rows[i][4].parse().unwrap();
                assert!(
                    (rmse - c_rmse[k]).abs() <= 1e-9 * c_rmse[k].max(1.0),
                    "{:?}",
                    rows[i]
                );
                assert!(
                    (rel - c_rel[k]).abs() <= 1e-9 * rel.max(1.0),
                    "{:?}",
                    rows[i]
                );
                i += 1;
            }
        }
    }
}

/// `network_every = 3`: the same samples are scored, two in three of them answered by the
/// drag inversion (`physics_other`), and the summary says so; 0 is refused.
#[test]
fn eval_network_every_answers_with_the_drag_inversion_between() {
    let dir = tempfile::tempdir().unwrap();
    let (test, val) = (dir.path().join("test"), dir.path().join("val"));
    common::tiny_dataset(&test, 900, 3);
    common::tiny_dataset(&val, 500, 3);
    let arch = Arch {
        hidden: 4,
        head_hidden: 8,
        window: L as u16,
        ..Arch::DEFAULT
    };
    let dev = device();
    dev.seed(5);
    let model = WindLstmConfig::from_arch(&arch).init(&dev);
    let bytes = encode_blob(
        &arch,
        &ModelMeta::paper(arch.window),
        &NormStats::IDENTITY,
        &flatten(&model, &arch).unwrap(),
    )
    .unwrap();
    let weights = dir.path().join("weights.bin");
    std::fs::write(&weights, &bytes).unwrap();

    let every =
        trainer::report::evaluate_every(&weights, &test, &val, &dir.path().join("e1"), None, 1);
    let every = every.unwrap();
    let third =
        trainer::report::evaluate_every(&weights, &test, &val, &dir.path().join("e3"), None, 3);
    let third = third.unwrap();
    assert_eq!(every.samples, third.samples);
    let extra = third.physics_other - every.physics_other;
    let network = every.samples - every.physics_other - every.outside_envelope;
    // One frame in three still gets the network (per vehicle, from its first full window:
    // within one per vehicle series, 5 vehicles x 3 realizations).
    assert!(
        extra.abs_diff(2 * network / 3) <= 5 * 3 + 1,
        "{extra} more drag-inversion answers of {network} network answers"
    );
    let summary = std::fs::read_to_string(dir.path().join("e3/summary.txt")).unwrap();
    assert!(summary.contains("network_every = 3"), "{summary}");
    let zero =
        trainer::report::evaluate_every(&weights, &test, &val, &dir.path().join("e0"), None, 0);
    let err = zero.err().map(|e| e.to_string()).unwrap_or_default();
    assert!(err.contains("network_every = 0"), "{err}");
}

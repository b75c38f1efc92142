//! Splits are by realization: shared seeds are refused, flights whose vehicles left the
//! domain are set aside and counted, windows and labels follow the paper's alignment.

mod common;

use estimator_core::{DragInversion, EstimatorParams, N_FEATURES, PhysicsParams};
use sim_host::eval::labels::{LABEL_MEDIAN_WIDTH, centred_median};
use trainer::data::{Split, check_disjoint, read_flight_log};

#[test]
fn split_by_realization_and_left_domain_flights_excluded() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        dir.path().join("a"),
        dir.path().join("b"),
        dir.path().join("c"),
    );
    common::tiny_dataset(&a, 100, 3);
    common::tiny_dataset(&b, 102, 2); // seeds 102, 103: 102 is also in `a`
    common::tiny_dataset(&c, 200, 2);

    // Mark realization 1 of `a` as having left the domain, as the flight would record it.
    let manifest = a.join("manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&manifest).unwrap()).unwrap();
    m["flights"][1]["summary"]["report"]["domain_exits"] =
        serde_json::json!([{"uas": 0, "t": 12.0, "n": 110.0, "e": 0.0, "h": 30.0}]);
    std::fs::write(&manifest, serde_json::to_vec(&m).unwrap()).unwrap();

    let sa = Split::load(&a, true, &EstimatorParams::DEFAULT).unwrap();
    assert_eq!(sa.flights.len(), 2);
    assert_eq!(sa.excluded.len(), 1);
    assert_eq!(sa.excluded[0].seed, 101);
    assert_eq!(
        Split::load(&a, false, &EstimatorParams::DEFAULT)
            .unwrap()
            .flights
            .len(),
        3
    );

    let sb = Split::load(&b, true, &EstimatorParams::DEFAULT).unwrap();
    let sc = Split::load(&c, true, &EstimatorParams::DEFAULT).unwrap();
    assert!(check_disjoint(&[&sa, &sc]).is_ok());
    let err = check_disjoint(&[&sa, &sc, &sb]).unwrap_err().to_string();
    assert!(err.contains("seed 102"), "{err}");
    // A seed set aside is still a seed of that split.
    let mut sd = sc.clone();
    sd.flights[0].seed = 101;
    assert!(check_disjoint(&[&sa, &sd]).is_err());

    // Windows: one per stride over each series, each followed by its label.
    let l = 40;
    let s0 = &sa.series[0];
    let n = s0.features.len();
    assert_eq!(n, 301, "0 to 30 s at 10 Hz");
    let per_series = (n - l).div_ceil(7);
    assert_eq!(sa.windows(l, 7).len(), per_series * sa.series.len());
    let w = sa.windows(l, 7)[1];
    assert_eq!((w.series, w.start), (0, 7));

    // Labels are the centred median-21 of the vehicle's true wind.
    let log = read_flight_log(&sa.flights[0].file).unwrap();
    let rows: Vec<_> = log.vehicle(s0.uas).collect();
    let wn: Vec<f64> = rows.iter().map(|r| r.wind.n).collect();
    let med = centred_median(&wn, LABEL_MEDIAN_WIDTH);
    for (i, lab) in s0.labels.iter().enumerate() {
        assert_eq!(lab[0], med[i] as f32);
    }
    // Features are what the core feeds the network: the yaw-free tilt, then the core's own
    // drag inversion of the same frames (a physics-only estimator, frame by frame).
    assert_eq!(
        s0.features[5][..N_FEATURES],
        rows[5]
            .features()
            .yaw_free(rows[5].euler.yaw as f32)
            .to_array()
    );
    let mut physics = DragInversion::new(&PhysicsParams::DEFAULT);
    for (i, r) in rows.iter().enumerate().take(50) {
        let w = physics
            .update(&r.features(), r.euler.yaw as f32)
            .unwrap()
            .wind
            .to_array();
        assert_eq!(s0.features[i][N_FEATURES..], w, "frame {i}");
    }
}

//! The plane-mean reference (`plane_mean_of_truth`) against what the pinn README says of it:
//! in the paper's periodic box, advected uniformly, the turbulence's plane mean does not change
//! with time, so no mission there can tell it from the mean wind; in the wide box's central
//! 210 m it does change.

use pinn::data::Window;
use pinn::scores::{GridSpec, plane_mean_of_truth};
use pinn::study::case::BoxKind;
use sim_host::atmosphere::{Atmosphere, Regime};

/// Per component, the rms over heights of the plane mean's turbulence at t0 and the rms of its
/// change from t0 to t1, m/s.
fn plane_mean_drift(kind: BoxKind, t: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    let atmo = Atmosphere::new(&kind.wind(Regime::Moderate, 1)).unwrap();
    let w = Window::new(&kind.scored_area(&atmo), t);
    let spec = GridSpec::default();
    let heights: Vec<f64> = (1..20).map(|k| 50.0 * k as f64).collect();
    let at = |t: f64| -> Vec<[f64; 4]> { heights.iter().map(|&z| [0.0, 0.0, z, t]).collect() };
    let (p0, p1) = (
        plane_mean_of_truth(&atmo, &w, &spec, &at(t[0])),
        plane_mean_of_truth(&atmo, &w, &spec, &at(t[1])),
    );
    let (mut size, mut change) = ([0.0; 2], [0.0; 2]);
    for (k, &z) in heights.iter().enumerate() {
        let m = atmo.mean_wind().at(z, t[0]);
        let turb = [p0[k].n - m.n, p0[k].e - m.e];
        // The mean wind's own change over the interval is not the turbulence's.
        let dm = [
            atmo.mean_wind().at(z, t[1]).n - m.n,
            atmo.mean_wind().at(z, t[1]).e - m.e,
        ];
        let d = [p1[k].n - p0[k].n - dm[0], p1[k].e - p0[k].e - dm[1]];
        for c in 0..2 {
            size[c] += turb[c] * turb[c];
            change[c] += d[c] * d[c];
        }
    }
    let n = heights.len() as f64;
    (size.map(|v| (v / n).sqrt()), change.map(|v| (v / n).sqrt()))
}

#[test]
fn the_paper_box_keeps_its_plane_mean_and_the_wide_window_does_not() {
    let (size, change) = plane_mean_drift(BoxKind::Paper, [0.0, 200.0]);
    eprintln!("paper box: plane-mean turbulence {size:?} m/s, its change over 200 s {change:?}");
    for c in 0..2 {
        assert!(size[c] > 0.05, "component {c}: plane mean {} m/s", size[c]);
        assert!(
            change[c] < 0.1 * size[c],
            "component {c}: the paper box's plane mean moved {} m/s against {} m/s",
            change[c],
            size[c]
        );
    }
    let (size, change) = plane_mean_drift(BoxKind::Wide, [0.0, 200.0]);
    eprintln!("wide box, central 210 m: plane-mean turbulence {size:?} m/s, its change {change:?}");
    assert!(
        change.iter().zip(&size).any(|(d, s)| *d > 0.5 * s),
        "the wide box's central window should see its plane mean change: {change:?} against {size:?}"
    );
}

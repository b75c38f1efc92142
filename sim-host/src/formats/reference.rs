//! The paper's reference results, as typed constants in one place: local estimation by wind
//! regime (its Figures 6-8 captions) and reconstruction by swarm size (its Table 1).

use crate::atmosphere::Regime;
use crate::atmosphere::WindNed;
use serde::Serialize;

/// The paper's Bi-LSTM local-estimation scores for one regime, against its filtered labels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LocalEstimationReference {
    /// The wind regime.
    pub regime: Regime,
    /// RMSE per component (N, E, D), m/s.
    #[serde(with = "crate::ned::ned_array")]
    pub rmse: WindNed<f64>,
    /// Relative error per component (N, E, D), percent.
    #[serde(with = "crate::ned::ned_array")]
    pub relative_error_pct: WindNed<f64>,
}

/// The paper's local-estimation results, low, moderate, high.
pub const PAPER_LOCAL_ESTIMATION: [LocalEstimationReference; 3] = [
    LocalEstimationReference {
        regime: Regime::Low,
        rmse: WindNed::new(0.064, 0.062, 0.029),
        relative_error_pct: WindNed::new(1.6, 1.2, 6.1),
    },
    LocalEstimationReference {
        regime: Regime::Moderate,
        rmse: WindNed::new(0.122, 0.129, 0.061),
        relative_error_pct: WindNed::new(9.5, 1.4, 8.2),
    },
    LocalEstimationReference {
        regime: Regime::High,
        rmse: WindNed::new(0.273, 0.271, 0.091),
        relative_error_pct: WindNed::new(11.1, 2.0, 15.3),
    },
];

/// The paper's local-estimation result for `regime`.
pub fn paper_local_estimation(regime: Regime) -> LocalEstimationReference {
    match regime {
        Regime::Low => PAPER_LOCAL_ESTIMATION[0],
        Regime::Moderate => PAPER_LOCAL_ESTIMATION[1],
        Regime::High => PAPER_LOCAL_ESTIMATION[2],
    }
}

/// One row of the paper's Table 1: PINN reconstruction RMSE for a swarm size, moderate wind.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ReconstructionReference {
    /// Vehicles in the formation.
    pub vehicles: usize,
    /// RMSE per component (N, E, D), m/s.
    #[serde(with = "crate::ned::ned_array")]
    pub rmse: WindNed<f64>,
    /// Overall RMSE, m/s, as printed.
    pub rmse_overall: f64,
}

/// The paper's Table 1 (moderate wind), by swarm size.
pub const PAPER_RECONSTRUCTION: [ReconstructionReference; 6] = [
    reconstruction(4, WindNed::new(0.111, 0.117, 0.078), 0.125),
    reconstruction(5, WindNed::new(0.114, 0.092, 0.064), 0.118),
    reconstruction(6, WindNed::new(0.149, 0.095, 0.098), 0.144),
    reconstruction(7, WindNed::new(0.099, 0.109, 0.070), 0.128),
    reconstruction(9, WindNed::new(0.105, 0.100, 0.076), 0.151),
    reconstruction(12, WindNed::new(0.149, 0.151, 0.095), 0.154),
];

const fn reconstruction(
    vehicles: usize,
    rmse: WindNed<f64>,
    rmse_overall: f64,
) -> ReconstructionReference {
    ReconstructionReference {
        vehicles,
        rmse,
        rmse_overall,
    }
}

/// The paper's reconstruction result for a swarm of `vehicles`, if it has one.
pub fn paper_reconstruction(vehicles: usize) -> Option<ReconstructionReference> {
    PAPER_RECONSTRUCTION
        .into_iter()
        .find(|r| r.vehicles == vehicles)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_are_the_papers() {
        assert_eq!(
            paper_local_estimation(Regime::High).rmse,
            WindNed::new(0.273, 0.271, 0.091)
        );
        for r in PAPER_LOCAL_ESTIMATION {
            assert_eq!(paper_local_estimation(r.regime), r);
        }
        let best = PAPER_RECONSTRUCTION
            .iter()
            .min_by(|a, b| a.rmse_overall.total_cmp(&b.rmse_overall))
            .unwrap();
        assert_eq!(
            best.vehicles, 5,
            "the paper's five-UAS case has the lowest error"
        );
        assert_eq!(paper_reconstruction(9).unwrap().rmse_overall, 0.151);
        assert_eq!(paper_reconstruction(16), None);
    }
}

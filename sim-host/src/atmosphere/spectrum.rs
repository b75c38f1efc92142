//! The von Karman energy spectrum and the MIL-F-8785C low-altitude intensity profile.

use super::config::IntensityProfile;

/// Von Karman spectrum constant: (55 / (9 sqrt(pi))) Gamma(5/6) / Gamma(1/3), which makes the
/// integral of E(k) over k equal 1.5 sigma^2.
pub const VON_KARMAN_C: f64 = 1.4528;

/// Ratio of the longitudinal integral scale to the spectrum's L (the paper's 1.339 = 1 / 0.7468).
pub const LONGITUDINAL_SCALE_RATIO: f64 = 0.7468;

/// Isotropic von Karman energy spectrum
/// E(k) = 1.4528 sigma^2 L (kL)^4 / (1 + (kL)^2)^(17/6), with k in rad/m.
pub fn von_karman_energy(k: f64, sigma: f64, length_scale: f64) -> f64 {
    let kl2 = (k * length_scale).powi(2);
    VON_KARMAN_C * sigma * sigma * length_scale * kl2 * kl2 / (1.0 + kl2).powf(17.0 / 6.0)
}

const FT_PER_M: f64 = 1.0 / 0.3048;

/// MIL-F-8785C's validity range in feet; heights outside are clamped to it (constant above 1000 ft).
const MIL_HEIGHT_RANGE_FT: (f64, f64) = (10.0, 1000.0);

fn mil_height_ft(height_m: f64) -> f64 {
    (height_m * FT_PER_M).clamp(MIL_HEIGHT_RANGE_FT.0, MIL_HEIGHT_RANGE_FT.1)
}

/// MIL-F-8785C low altitude: sigma_u / sigma_w = 1 / (0.177 + 0.000823 h)^0.4, h in FEET,
/// held at 1 above 1000 ft and at its 10 ft value below 10 ft.
pub fn mil_sigma_ratio(height_m: f64) -> f64 {
    let h = mil_height_ft(height_m);
    1.0 / (0.177 + 0.000823 * h).powf(0.4)
}

/// MIL-F-8785C low-altitude length scales in metres, `(L_u = L_v, L_w)`: L_w = h,
/// L_u = h / (0.177 + 0.000823 h)^1.2 with h in feet. Reported for comparison with the
/// single isotropic length scale the synthesis uses.
pub fn mil_length_scales(height_m: f64) -> (f64, f64) {
    let h = mil_height_ft(height_m);
    let lu_ft = h / (0.177 + 0.000823 * h).powf(1.2);
    (lu_ft / FT_PER_M, h / FT_PER_M)
}

/// Wind speed 20 ft above ground that the MIL profile keys on (u20), in metres.
pub const U20_HEIGHT_M: f64 = 20.0 * 0.3048;

/// Target standard deviations (sigma_N, sigma_E, sigma_D) at `height_m`, m/s.
///
/// `u20` is the mean speed at 20 ft, `speed_at_height` the mean speed at `height_m` (used by the
/// constant-intensity profile), `factor` the realisation's intensity factor.
pub fn sigma_profile(
    profile: IntensityProfile,
    height_m: f64,
    u20: f64,
    speed_at_height: f64,
    constant_intensity: f64,
    factor: f64,
) -> [f64; 3] {
    match profile {
        IntensityProfile::MilF8785c => {
            let sigma_w = 0.1 * u20 * factor;
            let sigma_h = sigma_w * mil_sigma_ratio(height_m);
            [sigma_h, sigma_h, sigma_w]
        }
        IntensityProfile::Constant => {
            let s = constant_intensity * speed_at_height * factor;
            [s, s, s]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_matches_gamma_expression() {
        let c = 55.0 / (9.0 * std::f64::consts::PI.sqrt()) * libm::tgamma(5.0 / 6.0)
            / libm::tgamma(1.0 / 3.0);
        assert!((c - VON_KARMAN_C).abs() < 1e-4, "{c}");
    }

    #[test]
    fn spectrum_integrates_to_one_and_a_half_sigma_squared() {
        // Integrate in log k so both the k^4 rise and the k^-5/3 tail are resolved.
        let (sigma, l) = (1.3, 80.0);
        let (lo, hi, n) = ((1e-5f64).ln(), (1e3f64).ln(), 200_000);
        let h = (hi - lo) / n as f64;
        let total: f64 = (0..n)
            .map(|i| {
                let k = (lo + (i as f64 + 0.5) * h).exp();
                von_karman_energy(k, sigma, l) * k * h
            })
            .sum();
        let expect = 1.5 * sigma * sigma;
        assert!((total / expect - 1.0).abs() < 2e-3, "{total} vs {expect}");
    }

    #[test]
    fn mil_reference_values_from_design() {
        // DESIGN.md: h = 100 ft gives L_u = 505.2 ft and sigma_u / sigma_w = 1.7158.
        let h_m = 100.0 * 0.3048;
        assert!((mil_sigma_ratio(h_m) - 1.7158).abs() < 1e-4);
        assert!((mil_length_scales(h_m).0 * FT_PER_M - 505.2).abs() < 0.1);
        // The SI table.
        for (h, lu, ratio) in [
            (10.0, 67.4, 1.889),
            (50.0, 202.3, 1.593),
            (100.0, 262.8, 1.380),
            (200.0, 298.1, 1.142),
            (304.8, 304.8, 1.000),
        ] {
            let (got_lu, got_lw) = mil_length_scales(h);
            assert!((got_lu - lu).abs() < 0.1, "L_u({h}) = {got_lu}");
            assert!((got_lw - h).abs() < 1e-9, "L_w({h}) = {got_lw}");
            assert!((mil_sigma_ratio(h) - ratio).abs() < 1e-3, "ratio({h})");
        }
        // Constant above 1000 ft.
        assert_eq!(mil_sigma_ratio(500.0), mil_sigma_ratio(1000.0));
    }
}

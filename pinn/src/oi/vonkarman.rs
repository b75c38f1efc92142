//! The correlation functions of isotropic von Karman turbulence, f(r) longitudinal and g(r)
//! transverse, for the energy spectrum E(k) ~ (kL)^4 / (1 + (kL)^2)^(17/6) the truth is
//! synthesised with (`sim_host::atmosphere::spectrum`), tabulated once.
//!
//! With x = r / L and c = 2^(2/3) / Gamma(1/3): f = c x^(1/3) K_1/3(x) and, from
//! incompressibility (g = f + r f' / 2), g = f - (c / 2) x^(4/3) K_2/3(x). The longitudinal
//! integral scale is 0.747 L, as the synthesis documents.

use std::sync::OnceLock;

/// Gamma(1/3).
const GAMMA_THIRD: f64 = 2.678_938_534_707_747_6;
/// The table's abscissa is u = sqrt(r / L): f is ~ 1 - a x^(2/3) at the origin, smooth in u.
const U_STEP: f64 = 0.002;
/// Beyond x = 40 both functions are below 1e-16: zero.
const X_MAX: f64 = 40.0;

/// f and g tabulated on u = sqrt(r / L), linear between nodes.
#[derive(Debug)]
pub struct VonKarmanTable {
    f: Vec<f64>,
    g: Vec<f64>,
}

/// K_nu(x) = int_0^inf exp(-x cosh t) cosh(nu t) dt, by the trapezoid rule, which converges
/// geometrically for this analytic, double-exponentially decaying integrand.
fn bessel_k(nu: f64, x: f64) -> f64 {
    let h = 0.01;
    let mut sum = 0.5 * (-x).exp();
    let mut k = 1;
    loop {
        let t = k as f64 * h;
        let term = (-x * t.cosh()).exp() * (nu * t).cosh();
        sum += term;
        if term < 1e-18 * sum || k > 100_000 {
            break;
        }
        k += 1;
    }
    sum * h
}

impl VonKarmanTable {
    fn build() -> Self {
        let c = 2f64.powf(2.0 / 3.0) / GAMMA_THIRD;
        let n = (X_MAX.sqrt() / U_STEP).ceil() as usize + 2;
        let (mut f, mut g) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for i in 0..n {
            let x = (i as f64 * U_STEP).powi(2);
            if x < 1e-14 {
                f.push(1.0);
                g.push(1.0);
                continue;
            }
            let fx = c * x.cbrt() * bessel_k(1.0 / 3.0, x);
            let gx = fx - 0.5 * c * x.powf(4.0 / 3.0) * bessel_k(2.0 / 3.0, x);
            f.push(fx);
            g.push(gx);
        }
        Self { f, g }
    }

    /// The table (built on first use, about 1 ms).
    pub fn get() -> &'static Self {
        static TABLE: OnceLock<VonKarmanTable> = OnceLock::new();
        TABLE.get_or_init(Self::build)
    }

    /// (f, g) at x = r / L >= 0.
    #[inline]
    pub fn at(&self, x: f64) -> (f64, f64) {
        if x >= X_MAX {
            return (0.0, 0.0);
        }
        let u = x.max(0.0).sqrt() / U_STEP;
        let i = u as usize;
        let w = u - i as f64;
        match (self.f.get(i..i + 2), self.g.get(i..i + 2)) {
            (Some(f), Some(g)) => (f[0] + w * (f[1] - f[0]), g[0] + w * (g[1] - g[0])),
            _ => (0.0, 0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn longitudinal_integral_scale_is_0747_l() {
        let t = VonKarmanTable::get();
        let dx = 1e-3;
        let integral: f64 = (0..40_000)
            .map(|i| t.at((i as f64 + 0.5) * dx).0 * dx)
            .sum();
        assert!((integral - 0.7468).abs() < 2e-3, "{integral}");
    }

    #[test]
    fn transverse_is_f_plus_half_r_f_prime_with_half_the_integral_scale() {
        let t = VonKarmanTable::get();
        for x in [0.1, 0.5, 1.0, 2.0, 4.0] {
            let h = 1e-3;
            let fp = (t.at(x + h).0 - t.at(x - h).0) / (2.0 * h);
            let g = t.at(x).0 + 0.5 * x * fp;
            assert!((t.at(x).1 - g).abs() < 1e-4, "x {x}: {} vs {g}", t.at(x).1);
        }
        // Incompressibility: the transverse integral scale is half the longitudinal one.
        let dx = 1e-3;
        let gi: f64 = (0..40_000)
            .map(|i| t.at((i as f64 + 0.5) * dx).1 * dx)
            .sum();
        assert!((gi - 0.3734).abs() < 2e-3, "{gi}");
        assert_eq!(t.at(0.0), (1.0, 1.0));
        assert_eq!(t.at(50.0), (0.0, 0.0));
    }
}

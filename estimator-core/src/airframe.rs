//! Physical constants of the paper's quadrotor (Section 3): the single home of every airframe number.
//!
//! The simulator flies with these and the drag-inversion estimator inverts them, so they live in
//! the core, which both depend on. Controller gains are not airframe constants; they live with the
//! controller in `sim-host`.

/// Airframe and air constants. [`AirframeParams::PAPER`] holds the paper's values.
///
/// Stored in `f64` so the simulator uses the printed constants exactly; the embedded
/// estimators convert to `f32` once, when they are built.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AirframeParams {
    /// Vehicle mass m, kg. Paper: 2.59.
    pub mass: f64,
    /// Principal moments of inertia J = diag(Jxx, Jyy, Jzz), kg m^2. Paper: (0.078, 0.082, 0.14).
    pub inertia: [f64; 3],
    /// Rotor thrust coefficient k_T in f = k_T w^2, N s^2 / rad^2. Paper: 1.1e-5.
    pub k_thrust: f64,
    /// Ratio k_M / k_T of rotor drag torque to thrust, m. Paper: k_M = 0.055 k_T.
    pub k_moment_ratio: f64,
    /// Arm length L from the centre to each rotor, m. Paper: 0.25.
    pub arm_length: f64,
    /// Rotor spin directions s_yaw for rotors 1..4. Paper: [+1, -1, +1, -1].
    pub spin: [f64; 4],
    /// First-order motor time constant tau_motor, s. Paper: 0.10.
    pub motor_tau: f64,
    /// Lower rotor-speed limit, rad/s. Paper: 0.
    pub omega_min: f64,
    /// Upper rotor-speed limit, rad/s. Paper: 1200.
    pub omega_max: f64,
    /// Air density rho, kg/m^3. Paper: 1.225.
    pub air_density: f64,
    /// Horizontal drag coefficient C_d,xy (area folded in), m^2. Paper: 0.072.
    pub cd_xy: f64,
    /// Vertical drag coefficient C_d,z (area folded in), m^2. Paper: 0.10.
    pub cd_z: f64,
    /// Gravitational acceleration g, m/s^2.
    pub gravity: f64,
}

impl AirframeParams {
    /// The vehicle of the paper, every constant as printed there.
    pub const PAPER: Self = Self {
        mass: 2.59,
        inertia: [0.078, 0.082, 0.14],
        k_thrust: 1.1e-5,
        k_moment_ratio: 0.055,
        arm_length: 0.25,
        spin: [1.0, -1.0, 1.0, -1.0],
        motor_tau: 0.10,
        omega_min: 0.0,
        omega_max: 1200.0,
        air_density: 1.225,
        cd_xy: 0.072,
        cd_z: 0.10,
        gravity: 9.81,
    };

    /// Rotor speed that holds the vehicle in hover, sqrt(m g / (4 k_T)), rad/s.
    pub fn hover_omega(&self) -> f64 {
        libm::sqrt(self.mass * self.gravity / (4.0 * self.k_thrust))
    }
}

impl Default for AirframeParams {
    fn default() -> Self {
        Self::PAPER
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_speed_matches_design_reference() {
        // DESIGN.md: sqrt(2.59 * 9.81 / 4.4e-5) = 760 rad/s.
        let w = AirframeParams::PAPER.hover_omega();
        assert!((w - 759.9).abs() < 0.5, "hover omega {w}");
    }
}

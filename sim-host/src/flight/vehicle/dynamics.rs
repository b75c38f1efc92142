//! The equations of motion (paper Section 3) in NED: Newton for translation, Euler for
//! rotation, 3-2-1 Euler-angle kinematics and first-order motor lag.

use super::{VehicleModel, VehicleState};
use crate::ned::{AccelNed, VelocityNed, wind_vector};
use estimator_core::WindNed;
use nalgebra::Vector3;

/// Time derivative of a [`VehicleState`], component for component.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Derivative {
    /// d(pos)/dt = velocity, m/s.
    pub pos: VelocityNed,
    /// d(vel)/dt: the NED acceleration a flight controller reports, m/s^2.
    pub vel: AccelNed,
    /// d(roll, pitch, yaw)/dt, rad/s.
    pub euler: Vector3<f64>,
    /// d(body rates)/dt, rad/s^2.
    pub rate: Vector3<f64>,
    /// d(rotor speed)/dt, rad/s^2.
    pub rotor: [f64; 4],
}

impl Derivative {
    /// `k1 + 2 k2 + 2 k3 + k4`: the RK4 weighted sum (the caller multiplies by h/6).
    #[inline]
    pub(super) fn rk4_combination(k1: &Self, k2: &Self, k3: &Self, k4: &Self) -> Self {
        let c3 = |a: Vector3<f64>, b: Vector3<f64>, c: Vector3<f64>, d: Vector3<f64>| {
            a + (b + c) * 2.0 + d
        };
        Self {
            pos: c3(k1.pos, k2.pos, k3.pos, k4.pos),
            vel: c3(k1.vel, k2.vel, k3.vel, k4.vel),
            euler: c3(k1.euler, k2.euler, k3.euler, k4.euler),
            rate: c3(k1.rate, k2.rate, k3.rate, k4.rate),
            rotor: core::array::from_fn(|i| {
                k1.rotor[i] + 2.0 * (k2.rotor[i] + k3.rotor[i]) + k4.rotor[i]
            }),
        }
    }
}

impl VehicleModel {
    /// The state derivative at `state` with the rotors commanded to `rotor_cmd` and the
    /// wind `wind` (NED, m/s; U_D positive down).
    ///
    /// The acceleration `vel` does not depend on `rotor_cmd` (thrust follows the rotor speed
    /// states through the motor lag), so it is the exact dv/dt at this instant whatever the
    /// command.
    #[inline]
    pub fn derivative(
        &self,
        state: &VehicleState,
        rotor_cmd: &[f64; 4],
        wind: WindNed<f64>,
    ) -> Derivative {
        let a = &self.airframe;
        let forces = state.rotor.map(|w| self.thrust_scale * a.k_thrust * w * w);
        let [thrust, tau_x, tau_y, tau_z] = self.allocation.wrench(&forces);

        // Translation: m dv/dt = -T z_b + F_drag + m g e_down, z_b the body z axis in NED.
        // Only R_zyx's third column is needed; the sines serve the kinematics below too.
        let trig = state.euler.trig();
        let (sf, cf, st, ct) = (trig.sf, trig.cf, trig.st, trig.ct);
        let z_body = trig.body_z_ned();
        let v_air = state.vel - wind_vector(wind);
        let speed = v_air.norm();
        let drag = (self.drag_gain * speed).component_mul(&v_air);
        let mut vel_dot = (z_body * -thrust - drag) * self.inv_mass;
        // Gravity on the down axis only (adding a zero elsewhere would turn -0.0 into +0.0).
        vel_dot.z += a.gravity;

        // Euler-angle kinematics, the paper's E^-1(phi, theta) for the 3-2-1 sequence.
        let w = state.rate;
        let (p, q, r) = (w.x, w.y, w.z);
        let tt = st / ct;
        let euler_dot = Vector3::new(
            p + sf * tt * q + cf * tt * r,
            cf * q - sf * r,
            (sf * q + cf * r) / ct,
        );

        // Rotation: J dw/dt = tau - w x (J w), J diagonal.
        let gyro = w.cross(&Vector3::from(a.inertia).component_mul(&w));
        let torque = Vector3::new(tau_x, tau_y, tau_z);
        let rate_dot = (torque - gyro).component_mul(&self.inv_inertia);

        // First-order motor lag towards the (already saturated) command.
        let rotor_dot =
            core::array::from_fn(|i| (rotor_cmd[i] - state.rotor[i]) * self.inv_motor_tau);

        Derivative {
            pos: state.vel,
            vel: vel_dot,
            euler: euler_dot,
            rate: rate_dot,
            rotor: rotor_dot,
        }
    }
}

//! The paper's cascaded controller (Section 4) in NED: horizontal position PID, velocity-limited
//! altitude loop, thrust direction from the acceleration command, attitude PD and allocation.
//!
//! The paper writes the vertical channel with z up. Here it is computed on height `h = -d` and
//! climb rate `-v_d`, exactly as printed, and the resulting upward acceleration is turned into a
//! NED thrust direction once, in [`Controller::update`].

mod params;

pub use params::ControllerParams;

use crate::flight::vehicle::{VehicleModel, VehicleState};
use crate::ned::{AccelNed, Euler321, PositionNed, TorqueBody, height_of_down};
use crate::validate::FieldError;
use nalgebra::{Vector2, Vector3};

/// Integrator memory of one vehicle's controller.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControllerState {
    /// Integral of the north and east position errors, m s.
    pub int_xy: Vector2<f64>,
    /// Integral of the height error h_ref - h, m s.
    pub int_h: f64,
    /// Time since the start, s (the heading reference turns with it).
    pub elapsed: f64,
}

/// What the controller commands for the coming step (held constant over it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlOutput {
    /// Collective thrust command T_cmd, N (before allocation clipping): the logged feature.
    pub thrust_cmd: f64,
    /// Saturated body torque command (tau_x, tau_y, tau_z), N m.
    pub torque_cmd: TorqueBody,
    /// Commanded rotor speeds after clipping and saturation, rad/s.
    pub rotor_cmd: [f64; 4],
    /// Commanded NED acceleration (a_n, a_e, a_d) after the limits, m/s^2.
    pub accel_cmd: AccelNed,
    /// Desired attitude: roll and pitch extracted from the thrust direction, the held heading, rad.
    pub attitude_des: Euler321,
    /// The lateral acceleration limit cut the horizontal command this update.
    pub lateral_limited: bool,
    /// The vertical acceleration limit cut the vertical command this update.
    pub vertical_limited: bool,
}

/// The cascaded controller with its gains and the derived limits.
#[derive(Clone, Debug)]
pub struct Controller {
    /// The gains and limits in use.
    pub params: ControllerParams,
    a_xy_max: f64,
}

impl Controller {
    /// A controller with `params` (validated by [`ControllerParams::validate`]).
    pub fn new(params: ControllerParams, gravity: f64) -> Result<Self, FieldError> {
        params.validate()?;
        let a_xy_max =
            params.lateral_accel_g_fraction * gravity * params.lateral_tilt_deg.to_radians().tan();
        Ok(Self { params, a_xy_max })
    }

    /// The lateral acceleration limit a_xy,max = 0.95 g tan(35 deg) with the paper's values, m/s^2.
    pub fn lateral_accel_limit(&self) -> f64 {
        self.a_xy_max
    }

    /// One controller update at the integration rate: reads the state and the position
    /// `reference` it is asked to hold at this instant (NED, m), advances the integrators by
    /// `dt` and returns the rotor commands to hold over the next step.
    pub fn update(
        &self,
        model: &VehicleModel,
        mem: &mut ControllerState,
        state: &VehicleState,
        reference: &PositionNed,
        dt: f64,
    ) -> ControlOutput {
        let p = &self.params;
        let g = model.airframe.gravity;
        let m = model.airframe.mass;

        // Horizontal PID on position errors, lateral limit, back-calculation anti-windup.
        let e_xy = reference.xy() - state.pos.xy();
        mem.int_xy += e_xy * dt;
        let a_pid = p.kp_xy.component_mul(&e_xy) + p.ki_xy.component_mul(&mem.int_xy)
            - p.kd_xy.component_mul(&state.vel.xy());
        let a_norm = a_pid.norm();
        let mut a_xy = a_pid;
        if a_norm > self.a_xy_max {
            a_xy = a_pid * (self.a_xy_max / a_norm);
            for i in 0..2 {
                // As printed: a discrete correction per controller update (no dt factor).
                if p.ki_xy[i] != 0.0 {
                    mem.int_xy[i] -= p.ki_back_xy * (a_pid[i] - a_xy[i]) / p.ki_xy[i];
                }
            }
        }

        // Vertical: the paper's z-up channel on height h = -d and climb rate -v_d.
        let h = height_of_down(state.pos.z);
        let h_ref = height_of_down(reference.z);
        let climb = -state.vel.z;
        let e_h = h_ref - h;
        mem.int_h += e_h * dt;
        let v_ref = (p.k_v * e_h).clamp(-p.vz_max, p.vz_max);
        let a_up_raw = p.kp_v * (v_ref - climb) + p.ki_v * mem.int_h - p.kd_v * climb;
        let a_up = a_up_raw.clamp(-p.az_max, p.az_max);
        if a_up != a_up_raw && p.ki_v != 0.0 {
            mem.int_h -= p.ki_back_z * (a_up_raw - a_up) / p.ki_v;
        }

        // Thrust direction: the specific force m (a - g e_down) must point along -z_body, so the
        // desired body z axis is (-a_n, -a_e, g + a_up) / norm. In the frame turned by the
        // heading psi the body z axis of R_zyx is (s_theta c_phi, -s_phi, c_theta c_phi), so
        // the desired axis is turned by -psi first (psi = 0: the paper's case, unchanged).
        let yaw = wrap_pi((p.yaw_deg + p.yaw_rate_deg_s * mem.elapsed).to_radians());
        mem.elapsed += dt;
        let zb = if yaw == 0.0 {
            // Bit for bit the paper's case (no -0.0 from the rotation).
            Vector3::new(-a_xy.x, -a_xy.y, g + a_up)
        } else {
            let (sy, cy) = libm::sincos(yaw);
            Vector3::new(
                -(cy * a_xy.x + sy * a_xy.y),
                sy * a_xy.x - cy * a_xy.y,
                g + a_up,
            )
        };
        let zn = zb.norm();
        let des = Euler321::new(
            libm::asin((-zb.y / zn).clamp(-1.0, 1.0)),
            libm::atan2(zb.x, zb.z),
            yaw,
        );

        // Attitude PD with torque limits.
        let err = Vector3::new(
            des.roll - state.euler.roll,
            des.pitch - state.euler.pitch,
            wrap_pi(des.yaw - state.euler.yaw),
        );
        let torque_cmd = (p.kp_att.component_mul(&err) - p.kd_att.component_mul(&state.rate))
            .zip_map(&p.torque_max, |tau, max| tau.clamp(-max, max));

        // Collective thrust; z_b,z of the paper (the body thrust axis' vertical part) is
        // cos(phi) cos(theta) in NED.
        let tilt_cos = libm::cos(state.euler.roll) * libm::cos(state.euler.pitch);
        let thrust_cmd = m * (g + a_up) / tilt_cos.max(p.min_tilt_cos);

        let wrench = [thrust_cmd, torque_cmd.x, torque_cmd.y, torque_cmd.z];
        let rotor_cmd = model
            .allocation
            .rotor_thrusts(&wrench)
            .map(|f| model.rotor_speed_for_thrust(f));

        ControlOutput {
            thrust_cmd,
            torque_cmd,
            rotor_cmd,
            accel_cmd: AccelNed::new(a_xy.x, a_xy.y, -a_up),
            attitude_des: des,
            lateral_limited: a_norm > self.a_xy_max,
            vertical_limited: a_up != a_up_raw,
        }
    }
}

/// Wraps an angle to (-pi, pi].
#[inline]
pub fn wrap_pi(a: f64) -> f64 {
    use core::f64::consts::{PI, TAU};
    if a > -PI && a <= PI {
        a
    } else {
        let w = a - TAU * ((a + PI) / TAU).floor();
        if w <= -PI { w + TAU } else { w }
    }
}

#[cfg(test)]
mod tests;

//! Drag-inversion wind estimator: inverts the paper's drag model from one frame, no training.
//!
//! Per frame, in NED (DESIGN.md writes the paper's z-up equations this way):
//! 1. Collective rotor speed: `w_cmd = sqrt(T_cmd / (4 k_T))` (clamped to the motor limits)
//!    goes through the exact solution of the first-order lag `dw/dt = (w_cmd - w) / tau` over
//!    the sample interval, with `w_cmd` linear between the two samples (the linear
//!    interpolation of T_cmd carried through the square root at the ends; the difference is
//!    second order in the change of T_cmd over 0.1 s). Thrust `T = 4 k_T w^2`.
//! 2. Thrust acts along `-z_b`, the body z axis from roll and pitch with **yaw = 0**: the
//!    paper's controller holds yaw at zero and the features carry no yaw
//!    ([`DragInversion::update_with_yaw`] takes a yaw for real flights).
//! 3. Drag force `F = m a - T (-z_b) - m g e_D`.
//! 4. `F_i = -k_i |V| V_i` with `k = rho/2 (C_xy, C_xy, C_z)` inverts in closed form:
//!    `|V| = (sum (F_i / k_i)^2)^(1/4)`, `V_i = -(F_i / k_i) / |V|`.
//! 5. Wind `U = v - V_air`.

use crate::airframe::AirframeParams;
use crate::frame::{FeatureFrame, WindNed};

/// Parameters of [`DragInversion`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicsParams {
    /// The vehicle (the paper's by default).
    pub airframe: AirframeParams,
    /// Time between frames, s (the paper logs at 10 Hz: 0.1).
    pub sample_period: f32,
}

impl PhysicsParams {
    /// The paper's vehicle logged at 10 Hz.
    pub const DEFAULT: Self = Self {
        airframe: AirframeParams::PAPER,
        sample_period: 0.1,
    };
}

impl Default for PhysicsParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The drag-inversion estimator and its motor-lag state.
#[derive(Clone, Copy, Debug)]
pub struct DragInversion {
    mass: f32,
    gravity: f32,
    k_thrust: f32,
    tau: f32,
    omega_min: f32,
    omega_max: f32,
    /// rho C_xy / 2 and rho C_z / 2.
    k_xy: f32,
    k_z: f32,
    dt: f32,
    /// exp(-dt / tau), for the usual one-sample interval (computed at the first frame, so
    /// that construction is `const`).
    decay_one: f32,
    /// Collective rotor speed at the last used sample, rad/s.
    omega: f32,
    /// Commanded collective rotor speed at the last used sample, rad/s.
    omega_cmd: f32,
    /// Samples since the last used one (1 normally; more after skipped frames).
    samples_since: u32,
    initialised: bool,
    thrust: f32,
}

impl DragInversion {
    /// Converts the parameters to `f32` once (`const`, so an estimator can live in a
    /// `static` without a stack temporary).
    pub const fn new(params: &PhysicsParams) -> Self {
        let a = &params.airframe;
        let tau = a.motor_tau as f32;
        let dt = params.sample_period;
        Self {
            mass: a.mass as f32,
            gravity: a.gravity as f32,
            k_thrust: a.k_thrust as f32,
            tau,
            omega_min: a.omega_min as f32,
            omega_max: a.omega_max as f32,
            k_xy: (0.5 * a.air_density * a.cd_xy) as f32,
            k_z: (0.5 * a.air_density * a.cd_z) as f32,
            dt,
            decay_one: 0.0,
            omega: 0.0,
            omega_cmd: 0.0,
            samples_since: 1,
            initialised: false,
            thrust: 0.0,
        }
    }

    /// Forgets the motor state; the next frame is taken as steady (rotor speed = command).
    pub fn reset(&mut self) {
        self.initialised = false;
        self.samples_since = 1;
    }

    /// Records that a frame was missing or unusable; the next update integrates the lag over
    /// the longer interval.
    pub fn skip_sample(&mut self) {
        self.samples_since = self.samples_since.saturating_add(1);
    }

    /// Collective thrust estimated at the last update, N.
    pub fn thrust(&self) -> f32 {
        self.thrust
    }

    /// Commanded collective rotor speed for a thrust command, rad/s.
    fn omega_command(&self, thrust_cmd: f32) -> f32 {
        let w = libm::sqrtf(thrust_cmd.max(0.0) / (4.0 * self.k_thrust));
        w.clamp(self.omega_min, self.omega_max)
    }

    /// Advances the motor lag to this frame's time and returns the thrust, N.
    fn advance_motor(&mut self, thrust_cmd: f32) -> f32 {
        let u1 = self.omega_command(thrust_cmd);
        if self.initialised {
            let n = self.samples_since.max(1);
            let span = self.dt * n as f32;
            let decay = if n == 1 {
                self.decay_one
            } else {
                libm::expf(-span / self.tau)
            };
            let u0 = self.omega_cmd;
            let lag = self.tau * (u1 - u0) / span;
            self.omega = (u1 - lag) + ((self.omega - u0) + lag) * decay;
        } else {
            self.decay_one = libm::expf(-self.dt / self.tau);
            self.omega = u1;
            self.initialised = true;
        }
        self.omega_cmd = u1;
        self.samples_since = 1;
        self.thrust = 4.0 * self.k_thrust * self.omega * self.omega;
        self.thrust
    }

    /// Wind from one frame, yaw taken as zero. A non-finite frame is skipped (the motor state
    /// is kept) and gives NaN; a finite frame can still give a non-finite wind for absurd
    /// values, which callers must check.
    pub fn update(&mut self, frame: &FeatureFrame) -> WindNed {
        self.update_with_yaw(frame, 0.0)
    }

    /// Wind from one frame with a known yaw, rad.
    pub fn update_with_yaw(&mut self, frame: &FeatureFrame, yaw: f32) -> WindNed {
        if !frame.is_finite() || !yaw.is_finite() {
            self.skip_sample();
            return WindNed::new(f32::NAN, f32::NAN, f32::NAN);
        }
        let thrust = self.advance_motor(frame.thrust_cmd);
        let (sr, cr) = libm::sincosf(frame.roll);
        let (sp, cp) = libm::sincosf(frame.pitch);
        // Yaw 0 (the usual case) skips a sincos: sin 0 = 0 and cos 0 = 1 exactly.
        let (sy, cy) = if yaw == 0.0 {
            (0.0, 1.0)
        } else {
            libm::sincosf(yaw)
        };
        // Third column of R_zyx: the body z axis in NED.
        let zb = [cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr];
        let m = self.mass;
        // F = m a - (-T z_b) - m g e_D.
        let f = [
            m * frame.an + thrust * zb[0],
            m * frame.ae + thrust * zb[1],
            m * frame.ad + thrust * zb[2] - m * self.gravity,
        ];
        let q = [f[0] / self.k_xy, f[1] / self.k_xy, f[2] / self.k_z];
        let s = q[0] * q[0] + q[1] * q[1] + q[2] * q[2];
        let speed = libm::sqrtf(libm::sqrtf(s));
        let v_air = if speed > 0.0 {
            [-q[0] / speed, -q[1] / speed, -q[2] / speed]
        } else {
            [0.0; 3]
        };
        WindNed::new(
            frame.vn - v_air[0],
            frame.ve - v_air[1],
            frame.vd - v_air[2],
        )
    }
}

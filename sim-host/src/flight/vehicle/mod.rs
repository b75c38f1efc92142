//! The paper's quadrotor (Section 3) written in NED: rigid-body state, rotor allocation,
//! motor lag, quadratic drag and the fixed-step RK4 integrator.
//!
//! The paper prints its equations with z up; here gravity is `+m g` on the down axis, thrust
//! acts along `-z_body` (body frame forward-right-down) and the 3-2-1 Euler angles are the
//! aerospace ones in NED, so a vehicle accelerating north pitches nose down (`theta < 0`).
//! Every airframe constant comes from [`AirframeParams`]; nothing is redefined here.

mod allocation;
mod dynamics;

pub use allocation::Allocation;
pub use dynamics::Derivative;

use crate::ned::{BodyRates, Euler321, PositionNed, VelocityNed};
use crate::validate::{FieldError, each, non_negative, positive};
use estimator_core::{AirframeParams, WindNed};
use nalgebra::Vector3;

/// Why an airframe cannot be flown.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum VehicleError {
    /// A constant is out of range (field path `airframe.mass`, `airframe.inertia[0]`, ...).
    #[error("airframe parameter {0}")]
    Invalid(#[from] FieldError),
    /// The rotor speed limits are not an interval `0 <= omega_min < omega_max`.
    #[error(
        "airframe rotor-speed limits omega_min = {min}, omega_max = {max}: expected 0 <= omega_min < omega_max"
    )]
    RotorLimits {
        /// `omega_min`, rad/s.
        min: f64,
        /// `omega_max`, rad/s.
        max: f64,
    },
    /// The thrust/torque allocation matrix A has no inverse.
    #[error(
        "airframe allocation matrix is singular (check arm_length, k_moment_ratio, spin = {spin:?})"
    )]
    SingularAllocation {
        /// The rotor spin signs that were given.
        spin: [f64; 4],
    },
    /// Hover needs more rotor speed than `omega_max` allows.
    #[error("hover needs {hover} rad/s per rotor but omega_max is {max} rad/s")]
    CannotHover {
        /// sqrt(m g / (4 k_T)), rad/s.
        hover: f64,
        /// `omega_max`, rad/s.
        max: f64,
    },
}

/// A validated airframe with the quantities the integrator needs precomputed (plan once,
/// step many): inverse inertia and the allocation matrix and its inverse.
#[derive(Clone, Debug)]
pub struct VehicleModel {
    /// The constants this model was built from.
    pub airframe: AirframeParams,
    /// Thrust/torque allocation `A` and `A^-1` (paper Section 4, rotor allocation matrix).
    pub allocation: Allocation,
    inv_mass: f64,
    /// `1 / J` per body axis, 1/(kg m^2).
    inv_inertia: Vector3<f64>,
    inv_motor_tau: f64,
    /// `0.5 rho [Cd_xy, Cd_xy, Cd_z]`, so the drag force is `-drag_gain * |V_air| * V_air`.
    drag_gain: Vector3<f64>,
    /// The rotors' thrust over `k_T w^2` (1 for the paper's vehicle): a thrust model the
    /// controller, which allocates with `k_T`, does not know ([`VehicleModel::with_thrust_scale`]).
    thrust_scale: f64,
}

impl VehicleModel {
    /// Validates `airframe` and precomputes what every step needs.
    pub fn new(airframe: AirframeParams) -> Result<Self, VehicleError> {
        let a = &airframe;
        let field = |name: &str| format!("airframe.{name}");
        positive(&field("mass"), a.mass)?;
        each(&field("inertia"), &a.inertia, positive)?;
        for (name, value) in [
            ("k_thrust", a.k_thrust),
            ("k_moment_ratio", a.k_moment_ratio),
            ("arm_length", a.arm_length),
            ("motor_tau", a.motor_tau),
            ("gravity", a.gravity),
        ] {
            positive(&field(name), value)?;
        }
        for (name, value) in [
            ("air_density", a.air_density),
            ("cd_xy", a.cd_xy),
            ("cd_z", a.cd_z),
        ] {
            non_negative(&field(name), value)?;
        }
        let (min, max) = (airframe.omega_min, airframe.omega_max);
        if !(min.is_finite() && max.is_finite() && 0.0 <= min && min < max) {
            return Err(VehicleError::RotorLimits { min, max });
        }
        let hover = airframe.hover_omega();
        if hover > max {
            return Err(VehicleError::CannotHover { hover, max });
        }
        let allocation = Allocation::new(&airframe)?;
        let half_rho = 0.5 * airframe.air_density;
        Ok(Self {
            allocation,
            inv_mass: 1.0 / airframe.mass,
            inv_inertia: Vector3::from(airframe.inertia.map(|j| 1.0 / j)),
            inv_motor_tau: 1.0 / airframe.motor_tau,
            drag_gain: Vector3::new(
                half_rho * airframe.cd_xy,
                half_rho * airframe.cd_xy,
                half_rho * airframe.cd_z,
            ),
            airframe,
            thrust_scale: 1.0,
        })
    }

    /// The same vehicle whose rotors give `scale` times the thrust (and torque) `k_T w^2` the
    /// controller allocates with: the miscalibrated thrust model of a real vehicle. Checked:
    /// finite, > 0, and hover within `omega_max`.
    pub fn with_thrust_scale(mut self, scale: f64) -> Result<Self, VehicleError> {
        positive("thrust_scale", scale)?;
        let (hover, max) = (
            self.airframe.hover_omega() / scale.sqrt(),
            self.airframe.omega_max,
        );
        if hover > max {
            return Err(VehicleError::CannotHover { hover, max });
        }
        self.thrust_scale = scale;
        Ok(self)
    }

    /// The rotors' thrust over `k_T w^2`.
    pub fn thrust_scale(&self) -> f64 {
        self.thrust_scale
    }

    /// The paper's vehicle.
    pub fn paper() -> Self {
        // The paper's constants are valid by construction; a failure here is a bug in them.
        Self::new(AirframeParams::PAPER).expect("AirframeParams::PAPER is a valid airframe")
    }

    /// Rotor speed command for a desired rotor thrust: `sqrt(max(f, 0) / k_T)`, saturated to
    /// `[omega_min, omega_max]` (paper Section 3, motor dynamics).
    #[inline]
    pub fn rotor_speed_for_thrust(&self, thrust: f64) -> f64 {
        let a = &self.airframe;
        (thrust.max(0.0) / a.k_thrust)
            .sqrt()
            .clamp(a.omega_min, a.omega_max)
    }
}

/// The state of one vehicle: the paper's 12 rigid-body states plus the four rotor speeds
/// that the motor lag makes states too.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VehicleState {
    /// Position (north, east, down), m.
    pub pos: PositionNed,
    /// Velocity in NED, m/s.
    pub vel: VelocityNed,
    /// Attitude (roll phi, pitch theta, yaw psi), rad.
    pub euler: Euler321,
    /// Body angular rates (p, q, r), rad/s.
    pub rate: BodyRates,
    /// Rotor speeds omega_1..4, rad/s.
    pub rotor: [f64; 4],
}

impl VehicleState {
    /// At rest and level at `pos`, every rotor at hover speed: the trim a mission starts from.
    pub fn hover_at(model: &VehicleModel, pos: PositionNed) -> Self {
        Self {
            pos,
            rotor: [model.airframe.hover_omega() / model.thrust_scale.sqrt(); 4],
            ..Self::default()
        }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.euler.is_finite()
            && self
                .pos
                .iter()
                .chain(&self.vel)
                .chain(&self.rate)
                .chain(&self.rotor)
                .all(|x| x.is_finite())
    }

    /// `self + h * d`, the RK4 stage update.
    #[inline]
    fn advanced(&self, d: &Derivative, h: f64) -> Self {
        Self {
            pos: self.pos + d.pos * h,
            vel: self.vel + d.vel * h,
            euler: Euler321::from_vector(self.euler.to_vector() + d.euler * h),
            rate: self.rate + d.rate * h,
            rotor: core::array::from_fn(|i| self.rotor[i] + h * d.rotor[i]),
        }
    }
}

/// How often the wind is sampled inside one integration step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WindSampling {
    /// Once, at the start of the step, held over its four RK4 stages (zero-order hold, like
    /// the controller). Over 2 ms a vehicle moves a few centimetres against a turbulence grid
    /// of metres, so the held wind differs from the stage wind by far less than the
    /// atmosphere's own interpolation error; see `tests/flight_wind_sampling.rs`.
    #[default]
    PerStep,
    /// At every RK4 stage's position and time (four samples per step).
    PerStage,
}

/// The wind an RK4 step sees: the sample at the step's start, and how the stages get theirs.
pub struct StepWind<F: Fn(&PositionNed, f64) -> WindNed<f64>> {
    /// The wind at the state and time the step starts from (NED, m/s).
    pub at_start: WindNed<f64>,
    /// Hold `at_start` over the stages, or call `field` at each stage.
    pub sampling: WindSampling,
    /// The wind at a NED position and time, for [`WindSampling::PerStage`].
    pub field: F,
}

/// Advances `state` by one RK4 step of `h` seconds from time `t`, holding `rotor_cmd`
/// (zero-order hold of the controller output), in the wind `wind`.
#[inline]
pub fn rk4_step<F: Fn(&PositionNed, f64) -> WindNed<f64>>(
    model: &VehicleModel,
    state: &VehicleState,
    rotor_cmd: &[f64; 4],
    t: f64,
    h: f64,
    wind: &StepWind<F>,
) -> VehicleState {
    let stage_wind = |s: &VehicleState, ts: f64| match wind.sampling {
        WindSampling::PerStep => wind.at_start,
        WindSampling::PerStage => (wind.field)(&s.pos, ts),
    };
    let k1 = model.derivative(state, rotor_cmd, wind.at_start);
    let s2 = state.advanced(&k1, 0.5 * h);
    let k2 = model.derivative(&s2, rotor_cmd, stage_wind(&s2, t + 0.5 * h));
    let s3 = state.advanced(&k2, 0.5 * h);
    let k3 = model.derivative(&s3, rotor_cmd, stage_wind(&s3, t + 0.5 * h));
    let s4 = state.advanced(&k3, h);
    let k4 = model.derivative(&s4, rotor_cmd, stage_wind(&s4, t + h));
    let sum = Derivative::rk4_combination(&k1, &k2, &k3, &k4);
    state.advanced(&sum, h / 6.0)
}

#[cfg(test)]
mod tests;

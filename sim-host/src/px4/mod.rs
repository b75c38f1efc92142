//! PX4 flight logs (ULog) converted into the flight-log schema, so a real flight replays as a
//! simulated one does.
//!
//! What comes from where (instance 0 of each topic; parsing by the `yule_log` crate):
//! - `n e d`, `vn ve vd`, `an ae ad`: `vehicle_local_position` `x y z`, `vx vy vz`,
//!   `ax ay az` (PX4's local frame is already NED, accelerations are dv/dt). PX4 <= 1.7 logs
//!   no `ax ay az`: the logged velocity is then differentiated, centred between neighbouring
//!   samples ([`AccelSource`]), which is what the newer field holds.
//! - attitude: `vehicle_attitude.q` (w, x, y, z; body FRD to NED).
//! - `thrust_cmd`: the collective thrust **setpoint**, normalised 0..1, times the airframe's
//!   `max_thrust_n`: `-vehicle_thrust_setpoint.xyz[2]` (PX4 >= 1.14), else
//!   `-vehicle_attitude_setpoint.thrust_body[2]` (1.10 to 1.13), else the older scalar
//!   `vehicle_attitude_setpoint.thrust` ([`ThrustSource`]). PX4 makes this setpoint linear in
//!   thrust when `THR_MDL_FAC` is tuned, so the scaling is linear; `sim-host identify` finds
//!   the scale the log implies. Motor outputs are not used.
//! - `n_ref e_ref d_ref`: `trajectory_setpoint` (`position[3]`, or `x y z` in older logs);
//!   where an axis is NaN (that axis not position-controlled) or the topic is not logged,
//!   `vehicle_local_position_setpoint` `x y z`. Where neither has a finite value (manual or
//!   stabilised flight, or no setpoint logged) the logged position is written, a position
//!   error of 0, and [`ImportSummary::without_reference`] counts the sample: the drag
//!   inversion does not use the reference, a network does (replay such a log with
//!   `--weights physics`).
//! - `wind_n wind_e wind_d`: a real flight has no true wind; they are written as 0 and the
//!   CLI says so. Score nothing against them.
//!
//! Airborne samples only: an instant is kept when the vehicle is armed (`actuator_armed`, else
//! `vehicle_status.arming_state`) and not landed (`vehicle_land_detected`), each held from its
//! last message, and its velocity is valid (`vehicle_local_position.v_xy_valid`, `v_z_valid`);
//! a log with neither land detector nor arming state keeps every instant, and says so.
//!
//! Resampling to 10 Hz: sample k is at `t0 + k * 0.1 s`, `t0` the first instant every needed
//! topic has data, until the first topic ends; `t` is written as `k / 10` (s since `t0`), so
//! the ground between two flights is a gap in `t`.
//! Positions, velocities, accelerations and thrust are interpolated linearly in time between
//! the two logged samples around each instant; the attitude quaternion by normalised linear
//! interpolation (nlerp, after flipping the later one into the same hemisphere); references are
//! held from the last setpoint at or before the instant (setpoints are steps). An instant whose
//! bracketing samples of any interpolated topic are more than [`MAX_BRIDGE_S`] apart (a log
//! dropout) is left out, so the log shows a gap and replay resets the estimator there.
//!
//! Yaw: the log keeps the logged attitude as 3-2-1 Euler angles (`roll`, `pitch`, `yaw`), as
//! the simulator writes it. The network's features carry no yaw (the paper flies at yaw 0):
//! the core turns roll and pitch into the yaw-free tilt with the same thrust axis before the
//! network sees them ([`estimator_core::FeatureFrame::yaw_free`]), and its drag inversion uses
//! the logged yaw with the Euler angles (the same thrust axis; tested).
//! Missing topics or fields are errors that name them, never zeros. The parser never prints
//! (see `quiet`), and a log cut off inside its last message reads up to it.

mod quiet;
mod resample;
mod topics;

pub use resample::MAX_BRIDGE_S;
pub use topics::{AccelSource, ThrustSource};

use crate::formats::flight_log::FlightLogRow;
use crate::ned::{AccelNed, Euler321, PositionNed, VelocityNed};
use resample::TopicSeries;
use std::path::Path;
use topics::Topics;

/// The airframe constant the import needs (TOML, `--airframe`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImportAirframe {
    /// Collective thrust at a normalised thrust setpoint of 1, N. Default: the paper's vehicle,
    /// 4 k_T omega_max^2 = 63.36 N.
    pub max_thrust_n: f64,
}

impl ImportAirframe {
    /// The paper's vehicle.
    pub fn paper() -> Self {
        Self::of(&estimator_core::AirframeParams::PAPER)
    }

    /// The collective thrust of airframe `a` at full command, `4 k_T omega_max^2`.
    pub fn of(a: &estimator_core::AirframeParams) -> Self {
        Self {
            max_thrust_n: 4.0 * a.k_thrust * a.omega_max * a.omega_max,
        }
    }

    /// Reads and checks an airframe file.
    pub fn from_toml_file(path: &Path) -> Result<Self, ImportError> {
        let file = path.display().to_string();
        let bad = |error: String| ImportError::Airframe {
            file: file.clone(),
            error,
        };
        let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
        let a: Self = toml::from_str(&text).map_err(|e| bad(e.to_string()))?;
        if !(a.max_thrust_n.is_finite() && a.max_thrust_n > 0.0) {
            return Err(bad(format!(
                "max_thrust_n = {}: expected a positive number of newtons",
                a.max_thrust_n
            )));
        }
        Ok(a)
    }
}

impl Default for ImportAirframe {
    fn default() -> Self {
        Self::paper()
    }
}

/// Why a ULog could not be imported. `file` names the log.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The file could not be read.
    #[error("cannot read {file}: {error}")]
    Io {
        /// The file.
        file: String,
        /// The I/O error.
        error: std::io::Error,
    },
    /// The bytes are not a readable ULog.
    #[error("{file}: not a readable ULog: {error}")]
    Parse {
        /// The file.
        file: String,
        /// The parser's message.
        error: String,
    },
    /// A topic the conversion needs is not logged.
    #[error(
        "{file}: topic `{topic}` is not logged (needed for {needed_for}); log it (PX4's default logger profile does) and fly again"
    )]
    MissingTopic {
        /// The file.
        file: String,
        /// The topic (or alternatives).
        topic: String,
        /// The columns it gives.
        needed_for: &'static str,
    },
    /// A logged topic lacks a field.
    #[error("{file}: topic `{topic}` has no field `{field}`")]
    MissingField {
        /// The file.
        file: String,
        /// The topic.
        topic: &'static str,
        /// The field.
        field: String,
    },
    /// The needed topics share no time span.
    #[error("{file}: the topics {topics} do not overlap in time")]
    NoOverlap {
        /// The file.
        file: String,
        /// The topics.
        topics: String,
    },
    /// No sample is airborne with a valid velocity.
    #[error(
        "{file}: no airborne sample with a valid velocity in {} instants at 10 Hz: {} on the ground or disarmed (by {}), {} with vehicle_local_position.v_xy_valid / v_z_valid false (no position fix: fly with GPS or another velocity source), {} in dropouts; import a log of the vehicle flying (armed, off the ground, with a position fix)",
        summary.instants, summary.on_ground, summary.airborne_source, summary.invalid_velocity, summary.dropouts
    )]
    NothingAirborne {
        /// The file.
        file: String,
        /// What was left out, and why.
        summary: ImportSummary,
    },
    /// The airframe file is unreadable or wrong.
    #[error("airframe {file}: {error}")]
    Airframe {
        /// The file.
        file: String,
        /// What is wrong.
        error: String,
    },
}

/// Log sample period of the schema, s.
const PERIOD_S: f64 = 0.1;

/// What the import kept and left out, and where its values came from.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportSummary {
    /// 10 Hz instants in the span every needed topic covers.
    pub instants: usize,
    /// Left out: landed or disarmed.
    pub on_ground: usize,
    /// Left out: the log flags the velocity invalid (no position fix).
    pub invalid_velocity: usize,
    /// Left out: a topic's samples around the instant are more than [`MAX_BRIDGE_S`] apart.
    pub dropouts: usize,
    /// Kept with the logged position as reference (position error 0): no finite position
    /// setpoint at the instant (manual or stabilised flight, or no setpoint topic logged).
    pub without_reference: usize,
    /// The field the thrust setpoint came from.
    pub thrust_source: ThrustSource,
    /// Where the accelerations came from.
    pub accel_source: AccelSource,
    /// What decided which samples are airborne.
    pub airborne_source: &'static str,
    /// The file ended inside a message; everything before it was read.
    pub truncated: bool,
}

/// An imported log: its rows and what the import did.
#[derive(Clone, Debug)]
pub struct UlogImport {
    /// Airborne samples at 10 Hz, `t` in s since the first instant every topic covers.
    pub rows: Vec<FlightLogRow>,
    /// Counts and sources.
    pub summary: ImportSummary,
}

/// Converts the ULog at `path` into flight-log rows of vehicle `uas`, resampled to 10 Hz,
/// airborne samples only.
pub fn import_ulog(
    path: &Path,
    airframe: &ImportAirframe,
    uas: u32,
) -> Result<UlogImport, ImportError> {
    let file = path.display().to_string();
    let t = Topics::read(path)?;
    let mut rows = Vec::new();
    let continuous: [&TopicSeries; 3] = [&t.local_position, &t.attitude, &t.thrust];
    let start = continuous
        .iter()
        .map(|s| s.first_t())
        .fold(f64::NEG_INFINITY, f64::max);
    let end = continuous
        .iter()
        .map(|s| s.last_t())
        .fold(f64::INFINITY, f64::min);
    if start > end {
        return Err(ImportError::NoOverlap {
            file,
            topics: "vehicle_local_position, vehicle_attitude and the thrust setpoint".into(),
        });
    }
    let mut summary = ImportSummary {
        instants: 0,
        on_ground: 0,
        invalid_velocity: 0,
        dropouts: 0,
        without_reference: 0,
        thrust_source: t.thrust_source,
        accel_source: t.accel_source,
        airborne_source: t.airborne_source(),
        truncated: t.truncated,
    };
    for k in 0u64.. {
        let at = start + k as f64 * PERIOD_S;
        if at > end {
            break;
        }
        summary.instants += 1;
        if !t.airborne(at) {
            summary.on_ground += 1;
            continue;
        }
        if !t.velocity_valid(at) {
            summary.invalid_velocity += 1;
            continue;
        }
        let (Some(lp), Some(q), Some(th)) = (
            t.local_position
                .linear(at)
                .filter(|v| v.iter().all(|x| x.is_finite())),
            t.attitude.nlerp(at),
            t.thrust.linear(at),
        ) else {
            summary.dropouts += 1;
            continue; // a dropout: leave a gap
        };
        let pos = PositionNed::new(lp[0], lp[1], lp[2]);
        let pos_ref = t.reference(at).unwrap_or_else(|| {
            summary.without_reference += 1;
            pos
        });
        rows.push(FlightLogRow {
            t: k as f64 / 10.0,
            uas,
            pos,
            vel: VelocityNed::new(lp[3], lp[4], lp[5]),
            acc: AccelNed::new(lp[6], lp[7], lp[8]),
            thrust_cmd: -th[0] * airframe.max_thrust_n,
            euler: Euler321::from_quaternion(q),
            pos_ref,
            wind: Default::default(),
        });
    }
    if rows.is_empty() {
        return Err(ImportError::NothingAirborne { file, summary });
    }
    Ok(UlogImport { rows, summary })
}

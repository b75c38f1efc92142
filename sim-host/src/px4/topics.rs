//! The topics the import reads, from a ULog through `yule_log`, instance 0 of each.

use super::ImportError;
use super::quiet::QuietULog;
use super::resample::TopicSeries;
use crate::ned::PositionNed;
use std::collections::HashMap;
use std::path::Path;
use yule_log::builder::ULogParserBuilder;
use yule_log::model::inst::{Field, FieldValue};
use yule_log::model::msg::UlogMessage;

const LOCAL_POSITION: &str = "vehicle_local_position";
const ATTITUDE: &str = "vehicle_attitude";
const THRUST: &str = "vehicle_thrust_setpoint";
const ATTITUDE_SETPOINT: &str = "vehicle_attitude_setpoint";
const TRAJECTORY: &str = "trajectory_setpoint";
const POSITION_SETPOINT: &str = "vehicle_local_position_setpoint";
const LAND_DETECTED: &str = "vehicle_land_detected";
const ARMED: &str = "actuator_armed";
const STATUS: &str = "vehicle_status";
/// Every topic the import subscribes to.
const TOPICS: [&str; 9] = [
    LOCAL_POSITION,
    ATTITUDE,
    THRUST,
    ATTITUDE_SETPOINT,
    TRAJECTORY,
    POSITION_SETPOINT,
    LAND_DETECTED,
    ARMED,
    STATUS,
];

/// `vehicle_status.arming_state` of an armed vehicle (PX4's `ARMING_STATE_ARMED`).
const ARMING_STATE_ARMED: f64 = 2.0;

/// Where each value of a topic's sample comes from: a field, optionally one array element.
type Pick = (&'static str, Option<usize>);

const LOCAL_POSITION_FIELDS: [Pick; 9] = [
    ("x", None),
    ("y", None),
    ("z", None),
    ("vx", None),
    ("vy", None),
    ("vz", None),
    ("ax", None),
    ("ay", None),
    ("az", None),
];
/// The estimator's velocity-validity flags, logged by every PX4 release that has the topic.
const VELOCITY_VALID: [Pick; 2] = [("v_xy_valid", None), ("v_z_valid", None)];
const QUATERNION: [Pick; 4] = [
    ("q", Some(0)),
    ("q", Some(1)),
    ("q", Some(2)),
    ("q", Some(3)),
];
const XYZ: [Pick; 3] = [("x", None), ("y", None), ("z", None)];
const POSITION: [Pick; 3] = [
    ("position", Some(0)),
    ("position", Some(1)),
    ("position", Some(2)),
];

/// Where the accelerations came from (the CLI reports it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AccelSource {
    /// `vehicle_local_position.ax ay az` (PX4 >= 1.8: the estimator's dv/dt).
    Logged,
    /// The logged velocity differentiated, centred, between its neighbouring samples: older
    /// PX4 (<= 1.7) logs `vehicle_local_position` without `ax ay az`.
    VelocityDifference,
}

impl AccelSource {
    /// What the accelerations are, as a user finds them in the log.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Logged => "vehicle_local_position.ax ay az",
            Self::VelocityDifference => {
                "d/dt of vehicle_local_position.vx vy vz (centred differences; the log has no ax ay az)"
            }
        }
    }
}

/// Which field gave the thrust setpoint (the CLI reports it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ThrustSource {
    /// `vehicle_thrust_setpoint.xyz[2]` (PX4 >= 1.14).
    ThrustSetpoint,
    /// `vehicle_attitude_setpoint.thrust_body[2]` (PX4 1.10 to 1.13).
    ThrustBody,
    /// `vehicle_attitude_setpoint.thrust`, a positive scalar (PX4 <= 1.9).
    ScalarThrust,
}

impl ThrustSource {
    /// The topic and field, as a user finds them in the log.
    pub fn field(self) -> &'static str {
        match self {
            Self::ThrustSetpoint => "vehicle_thrust_setpoint.xyz[2]",
            Self::ThrustBody => "vehicle_attitude_setpoint.thrust_body[2]",
            Self::ScalarThrust => "vehicle_attitude_setpoint.thrust",
        }
    }
}

/// The series the conversion uses, seconds since boot.
pub struct Topics {
    pub local_position: TopicSeries,
    /// `[v_xy_valid, v_z_valid]` as 1 / 0, where the log has them.
    pub velocity_valid: TopicSeries,
    pub attitude: TopicSeries,
    /// Body z of the normalised thrust setpoint (negative up).
    pub thrust: TopicSeries,
    pub thrust_source: ThrustSource,
    pub accel_source: AccelSource,
    pub trajectory: TopicSeries,
    pub position_setpoint: TopicSeries,
    /// `[landed]` as 1 / 0.
    pub landed: TopicSeries,
    /// `[armed]` as 1 / 0, from `actuator_armed`, else `vehicle_status`.
    pub armed: TopicSeries,
    /// True when the file ended inside a message (the rest was read).
    pub truncated: bool,
}

fn number(v: &FieldValue, index: Option<usize>) -> Option<f64> {
    use FieldValue::*;
    Some(match (v, index) {
        (ScalarF32(x), None) => f64::from(*x),
        (ScalarF64(x), None) => *x,
        (ScalarBool(x), None) => f64::from(u8::from(*x)),
        (ScalarU8(x), None) => f64::from(*x),
        (ArrayF32(a), Some(i)) => f64::from(*a.get(i)?),
        (ArrayF64(a), Some(i)) => *a.get(i)?,
        _ => return None,
    })
}

/// Values of `picks` from one sample's fields, or the first field missing.
fn pick(fields: &[Field], picks: &[Pick]) -> Result<Vec<f64>, String> {
    picks
        .iter()
        .map(|&(name, index)| {
            fields
                .iter()
                .find(|f| f.name.as_ref() == name)
                .and_then(|f| number(&f.value, index))
                .ok_or_else(|| match index {
                    Some(i) => format!("{name}[{i}] (float)"),
                    None => format!("{name} (number)"),
                })
        })
        .collect()
}

fn has(fields: &[Field], name: &str) -> bool {
    fields.iter().any(|f| f.name.as_ref() == name)
}

impl Topics {
    /// Reads the topics from a ULog file.
    pub fn read(path: &Path) -> Result<Self, ImportError> {
        let file = path.display().to_string();
        let f = std::fs::File::open(path).map_err(|error| ImportError::Io {
            file: file.clone(),
            error,
        })?;
        let parse = |e: yule_log::errors::ULogError| ImportError::Parse {
            file: file.clone(),
            error: e.to_string(),
        };
        let mut reader = QuietULog::new(std::io::BufReader::new(f));
        let parser = ULogParserBuilder::new(&mut reader)
            .set_subscription_allow_list(TOPICS)
            .build()
            .map_err(parse)?;
        let mut subscriptions: HashMap<u16, (String, u8)> = HashMap::new();
        let mut series: HashMap<&'static str, TopicSeries> = HashMap::new();
        let mut thrust_source = None;
        let mut accel_source = None;
        for message in parser {
            let (d, topic) = match message.map_err(parse)? {
                UlogMessage::AddSubscription(s) => {
                    subscriptions.insert(s.msg_id, (s.message_name, s.multi_id));
                    continue;
                }
                UlogMessage::LoggedData(d) => match subscriptions.get(&d.msg_id) {
                    Some((name, 0)) => match topic_of(name) {
                        Some(topic) => (d, topic),
                        None => continue,
                    },
                    _ => continue,
                },
                _ => continue,
            };
            let fields = &d.data.fields;
            let t = d.timestamp as f64 * 1e-6;
            let bad_field = |field| ImportError::MissingField {
                file: file.clone(),
                topic,
                field,
            };
            let (key, values) = match topic {
                LOCAL_POSITION => {
                    if VELOCITY_VALID.iter().all(|(n, _)| has(fields, n)) {
                        let v = pick(fields, &VELOCITY_VALID).map_err(bad_field)?;
                        series.entry("velocity_valid").or_default().push(t, v);
                    }
                    let source = *accel_source.get_or_insert(if has(fields, "ax") {
                        AccelSource::Logged
                    } else {
                        AccelSource::VelocityDifference
                    });
                    let picks = match source {
                        AccelSource::Logged => &LOCAL_POSITION_FIELDS[..],
                        AccelSource::VelocityDifference => &LOCAL_POSITION_FIELDS[..6],
                    };
                    (topic, pick(fields, picks))
                }
                ATTITUDE => (topic, pick(fields, &QUATERNION)),
                THRUST => (topic, pick(fields, &[("xyz", Some(2))])),
                ATTITUDE_SETPOINT if has(fields, "thrust_body") => {
                    thrust_source.get_or_insert(ThrustSource::ThrustBody);
                    (topic, pick(fields, &[("thrust_body", Some(2))]))
                }
                ATTITUDE_SETPOINT if has(fields, "thrust") => {
                    thrust_source.get_or_insert(ThrustSource::ScalarThrust);
                    let v = pick(fields, &[("thrust", None)]);
                    (topic, v.map(|v| vec![-v[0]]))
                }
                ATTITUDE_SETPOINT => {
                    return Err(bad_field(
                        "thrust_body[2] (or the older scalar thrust)".into(),
                    ));
                }
                POSITION_SETPOINT => (topic, pick(fields, &XYZ)),
                TRAJECTORY if has(fields, "position") => (topic, pick(fields, &POSITION)),
                TRAJECTORY => (topic, pick(fields, &XYZ)),
                LAND_DETECTED => (topic, pick(fields, &[("landed", None)])),
                ARMED => (topic, pick(fields, &[("armed", None)])),
                _ => {
                    let v = pick(fields, &[("arming_state", None)]);
                    (
                        ARMED_FROM_STATUS,
                        v.map(|v| vec![f64::from(u8::from(v[0] == ARMING_STATE_ARMED))]),
                    )
                }
            };
            series
                .entry(key)
                .or_default()
                .push(t, values.map_err(bad_field)?);
        }
        let mut take = |topic: &'static str| series.remove(topic).unwrap_or_default();
        let missing = |topic: &str, needed_for| ImportError::MissingTopic {
            file: file.clone(),
            topic: topic.to_string(),
            needed_for,
        };
        let mut local_position = take(LOCAL_POSITION);
        if local_position.is_empty() {
            return Err(missing(LOCAL_POSITION, "n e d vn ve vd an ae ad"));
        }
        let accel_source = accel_source.unwrap_or(AccelSource::Logged);
        if accel_source == AccelSource::VelocityDifference {
            local_position.append_derivative(3..6);
        }
        let attitude = take(ATTITUDE);
        if attitude.is_empty() {
            return Err(missing(ATTITUDE, "roll pitch yaw"));
        }
        let (mut thrust, mut source) = (take(THRUST), ThrustSource::ThrustSetpoint);
        if thrust.is_empty() {
            thrust = take(ATTITUDE_SETPOINT);
            source = thrust_source.unwrap_or(ThrustSource::ThrustBody);
        }
        if thrust.is_empty() {
            return Err(missing(
                &format!("{THRUST} (or {ATTITUDE_SETPOINT}.thrust_body / .thrust)"),
                "thrust_cmd",
            ));
        }
        let mut armed = take(ARMED);
        if armed.is_empty() {
            armed = take(ARMED_FROM_STATUS);
        }
        Ok(Self {
            local_position,
            velocity_valid: take("velocity_valid"),
            attitude,
            thrust,
            thrust_source: source,
            accel_source,
            trajectory: take(TRAJECTORY),
            position_setpoint: take(POSITION_SETPOINT),
            landed: take(LAND_DETECTED),
            armed,
            truncated: reader.truncated,
        })
    }

    /// Where the airborne test comes from, in words.
    pub fn airborne_source(&self) -> &'static str {
        match (self.landed.is_empty(), self.armed.is_empty()) {
            (false, false) => "vehicle_land_detected.landed and the arming state",
            (false, true) => "vehicle_land_detected.landed",
            (true, false) => "the arming state (no land detector logged)",
            (true, true) => "nothing: no land detector or arming state logged, every sample kept",
        }
    }

    /// True when the vehicle is armed and not landed at `t`, as far as the log says (a topic
    /// not logged does not count against it; before its first message it does).
    pub fn airborne(&self, t: f64) -> bool {
        let flag = |s: &TopicSeries| s.is_empty() || s.hold(t).is_some_and(|v| v[0] > 0.5);
        let landed = !self.landed.is_empty() && self.landed.hold(t).is_none_or(|v| v[0] > 0.5);
        flag(&self.armed) && !landed
    }

    /// False when the log flags the velocity at `t` invalid (the last flags at or before it).
    pub fn velocity_valid(&self, t: f64) -> bool {
        self.velocity_valid
            .hold(t)
            .is_none_or(|v| v.iter().all(|&x| x > 0.5))
    }

    /// The reference position at `t`: per axis the held trajectory setpoint, else the held
    /// local position setpoint; `None` if an axis has neither finite.
    pub fn reference(&self, t: f64) -> Option<PositionNed> {
        let a = self.trajectory.hold(t);
        let b = self.position_setpoint.hold(t);
        let axis = |k: usize| {
            [a, b]
                .into_iter()
                .flatten()
                .filter_map(|v| v.get(k).copied())
                .find(|x| x.is_finite())
        };
        Some(PositionNed::new(axis(0)?, axis(1)?, axis(2)?))
    }
}

/// The series key of the arming state read from `vehicle_status`.
const ARMED_FROM_STATUS: &str = "vehicle_status.arming_state";

/// The topic constant for a subscribed name, if the import reads it.
fn topic_of(name: &str) -> Option<&'static str> {
    TOPICS.into_iter().find(|t| *t == name)
}

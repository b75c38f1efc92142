//! The topics the import reads, from a ULog through `yule_log`, instance 0 of each.

use super::ImportError;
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

/// The series the conversion uses, seconds since boot.
pub struct Topics {
    pub local_position: TopicSeries,
    pub attitude: TopicSeries,
    /// Body z of the normalised thrust setpoint (negative up).
    pub thrust: TopicSeries,
    pub trajectory: TopicSeries,
    pub position_setpoint: TopicSeries,
}

fn number(v: &FieldValue, index: Option<usize>) -> Option<f64> {
    use FieldValue::*;
    Some(match (v, index) {
        (ScalarF32(x), None) => f64::from(*x),
        (ScalarF64(x), None) => *x,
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
                    None => format!("{name} (float)"),
                })
        })
        .collect()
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
        let parser = ULogParserBuilder::new(std::io::BufReader::new(f))
            .set_subscription_allow_list([
                LOCAL_POSITION,
                ATTITUDE,
                THRUST,
                ATTITUDE_SETPOINT,
                TRAJECTORY,
                POSITION_SETPOINT,
            ])
            .build()
            .map_err(parse)?;
        let mut subscriptions: HashMap<u16, (String, u8)> = HashMap::new();
        let mut series: HashMap<&'static str, TopicSeries> = HashMap::new();
        for message in parser {
            match message.map_err(parse)? {
                UlogMessage::AddSubscription(s) => {
                    subscriptions.insert(s.msg_id, (s.message_name, s.multi_id));
                }
                UlogMessage::LoggedData(d) => {
                    let Some((name, 0)) = subscriptions.get(&d.msg_id) else {
                        continue;
                    };
                    let (topic, picks): (&'static str, &[Pick]) = match name.as_str() {
                        LOCAL_POSITION => (LOCAL_POSITION, &LOCAL_POSITION_FIELDS),
                        ATTITUDE => (ATTITUDE, &QUATERNION),
                        THRUST => (THRUST, &[("xyz", Some(2))]),
                        ATTITUDE_SETPOINT => (ATTITUDE_SETPOINT, &[("thrust_body", Some(2))]),
                        POSITION_SETPOINT => (POSITION_SETPOINT, &XYZ),
                        TRAJECTORY => {
                            let has_position =
                                d.data.fields.iter().any(|f| f.name.as_ref() == "position");
                            (TRAJECTORY, if has_position { &POSITION } else { &XYZ })
                        }
                        _ => continue,
                    };
                    let v =
                        pick(&d.data.fields, picks).map_err(|field| ImportError::MissingField {
                            file: file.clone(),
                            topic,
                            field,
                        })?;
                    series
                        .entry(topic)
                        .or_default()
                        .push(d.timestamp as f64 * 1e-6, v);
                }
                _ => {}
            }
        }
        let mut take = |topic: &'static str| series.remove(topic).unwrap_or_default();
        let missing = |topic: &str, needed_for| ImportError::MissingTopic {
            file: file.clone(),
            topic: topic.to_string(),
            needed_for,
        };
        let local_position = take(LOCAL_POSITION);
        if local_position.is_empty() {
            return Err(missing(LOCAL_POSITION, "n e d vn ve vd an ae ad"));
        }
        let attitude = take(ATTITUDE);
        if attitude.is_empty() {
            return Err(missing(ATTITUDE, "roll pitch yaw"));
        }
        let mut thrust = take(THRUST);
        if thrust.is_empty() {
            thrust = take(ATTITUDE_SETPOINT);
        }
        if thrust.is_empty() {
            return Err(missing(
                &format!("{THRUST} (or {ATTITUDE_SETPOINT}.thrust_body)"),
                "thrust_cmd",
            ));
        }
        let (trajectory, position_setpoint) = (take(TRAJECTORY), take(POSITION_SETPOINT));
        if trajectory.is_empty() && position_setpoint.is_empty() {
            return Err(missing(
                &format!("{TRAJECTORY} (or {POSITION_SETPOINT})"),
                "n_ref e_ref d_ref",
            ));
        }
        Ok(Self {
            local_position,
            attitude,
            thrust,
            trajectory,
            position_setpoint,
        })
    }

    /// First instant with a reference position logged, s.
    pub fn reference_start(&self) -> f64 {
        self.trajectory
            .first_t()
            .min(self.position_setpoint.first_t())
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

//! The swarm pipeline: a set of vehicles stepped together through one wind field with an
//! explicit [`Swarm::step`], logging every vehicle at the log rate.
//!
//! One step: for every vehicle, the reference at t, the wind at the vehicle, the controller
//! update (zero-order hold over the step), a log row if t is a sample instant, then the RK4 step.

use crate::atmosphere::Domain;
use crate::atmosphere::WindField;
use crate::flight::config::{ConfigError, FlightConfig};
use crate::flight::control::{ControlOutput, Controller, ControllerState, wrap_pi};
use crate::flight::mission::{Formation, Track};
use crate::flight::sensors::{NavErrorSource, NoiseMode};
use crate::flight::vehicle::{StepWind, VehicleModel, VehicleState, WindSampling, rk4_step};
use crate::formats::flight_log::FlightLogRow;
use crate::ned::{Euler321, PositionNed, down_of_height, height_of_down};
use crate::seed;
use estimator_core::WindNed;

/// Why a flight stopped.
#[derive(Debug, thiserror::Error)]
pub enum FlightError {
    /// The configuration is not flyable.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Formation and tracks do not match.
    #[error("{slots} formation slots but {tracks} reference tracks")]
    TrackCount {
        /// Slots in the formation.
        slots: usize,
        /// Tracks given.
        tracks: usize,
    },
    /// The mission length is not a whole number of log intervals.
    #[error(
        "mission duration {duration_s} s is not a whole number of {interval_s} s log intervals"
    )]
    Duration {
        /// Requested length, s.
        duration_s: f64,
        /// Log interval, s.
        interval_s: f64,
    },
    /// A state became NaN or infinite (the wind field returned non-finite values or the
    /// configuration diverged).
    #[error("uas {uas}: non-finite state at t = {t} s (wind {:?})", wind.to_array())]
    NonFinite {
        /// Vehicle.
        uas: usize,
        /// Time, s.
        t: f64,
        /// The wind it saw, m/s.
        wind: WindNed<f64>,
    },
    /// A vehicle went more than [`GROUND_TOLERANCE_M`] below the ground: it would have crashed.
    #[error("uas {uas} hit the ground at t = {t} s: height {h:.3} m")]
    BelowGround {
        /// Vehicle.
        uas: usize,
        /// Time, s.
        t: f64,
        /// Height, m.
        h: f64,
    },
    /// The log sink failed (e.g. a write error).
    #[error("writing the flight log: {0}")]
    Sink(#[from] std::io::Error),
}

/// How far below the ground (height 0) a vehicle may sink before the flight counts as a crash, m.
///
/// The paper has no ground model: a vehicle holding its reference at h = 0 (the first 10 s of the
/// profile) floats there, and vertical gusts move it by millimetres either way. The atmosphere
/// holds its ground values below height 0, so such dips are flown as they are; only a real
/// descent through the ground is an error.
pub const GROUND_TOLERANCE_M: f64 = 0.5;

/// The first time a vehicle was found outside the wind field's domain (blown off station by
/// a wind stronger than it can hold against, or above the top).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DomainExit {
    /// Vehicle.
    pub uas: usize,
    /// Time, s.
    pub t: f64,
    /// North, m.
    pub n: f64,
    /// East, m.
    pub e: f64,
    /// Height, m.
    pub h: f64,
}

/// What a finished flight reports besides its log.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FlightReport {
    /// Per vehicle, the first log instant it was outside the domain (beyond the horizontal
    /// bounds the atmosphere is periodic, so the flight goes on; the log stays valid but the
    /// vehicle is off station). Empty when every vehicle stayed inside.
    pub domain_exits: Vec<DomainExit>,
    /// Per vehicle, the fraction of controller updates with the lateral acceleration limit
    /// active (the wind was near or beyond what the vehicle can hold against).
    pub lateral_limited_fraction: Vec<f64>,
}

/// Vehicles, their controllers and references: data-oriented, one plain record per vehicle.
pub struct Swarm {
    model: VehicleModel,
    controller: Controller,
    sampling: WindSampling,
    steps_per_second: u32,
    steps_per_log: u32,
    step_s: f64,
    slots: Vec<[f64; 2]>,
    tracks: Vec<Track>,
    cursors: Vec<usize>,
    states: Vec<VehicleState>,
    memory: Vec<ControllerState>,
    commands: Vec<ControlOutput>,
    winds: Vec<WindNed<f64>>,
    noise: Vec<NavErrorSource>,
    rows: Vec<FlightLogRow>,
    exits: Vec<Option<DomainExit>>,
    lateral_limited: Vec<u64>,
    step_index: u64,
}

impl Swarm {
    /// A swarm on `tracks` around `formation`'s slots, each vehicle starting in hover trim on
    /// its reference at t = 0. `seed` seeds the sensor noise (vehicle i uses stream
    /// `SENSOR_NOISE + i`).
    pub fn new(
        config: &FlightConfig,
        formation: &Formation,
        tracks: Vec<Track>,
        seed: u64,
    ) -> Result<Self, FlightError> {
        config.validate()?;
        if tracks.len() != formation.len() {
            return Err(FlightError::TrackCount {
                slots: formation.len(),
                tracks: tracks.len(),
            });
        }
        let model = VehicleModel::new(config.airframe)
            .and_then(|m| m.with_thrust_scale(config.thrust_scale))
            .map_err(ConfigError::from)?;
        let controller = Controller::new(config.controller, model.airframe.gravity)
            .map_err(ConfigError::from)?;
        let (steps_per_second, steps_per_log) = config.integration.rates()?;
        let n = formation.len();
        let log_interval = steps_per_log as f64 / steps_per_second as f64;
        let noise = match config.noise_mode {
            NoiseMode::None => Vec::new(),
            NoiseMode::Typical => (0..n)
                .map(|i| {
                    let s = seed::derive(seed, seed::stream::SENSOR_NOISE + i as u64);
                    NavErrorSource::new(config.noise, s, log_interval)
                })
                .collect(),
        };
        let mut swarm = Self {
            sampling: config.integration.wind_sampling,
            steps_per_second,
            steps_per_log,
            step_s: 1.0 / steps_per_second as f64,
            slots: formation.slots.clone(),
            cursors: vec![0; n],
            states: Vec::with_capacity(n),
            memory: vec![ControllerState::default(); n],
            commands: vec![ControlOutput::default(); n],
            winds: vec![WindNed::default(); n],
            noise,
            rows: Vec::with_capacity(n),
            exits: vec![None; n],
            lateral_limited: vec![0; n],
            step_index: 0,
            tracks,
            model,
            controller,
        };
        for i in 0..n {
            let r = swarm.reference(i, 0.0);
            let mut s = VehicleState::hover_at(&swarm.model, r);
            // Start on the held heading (0 unless the controller is given one).
            s.euler.yaw = config.controller.yaw_deg.to_radians();
            swarm.states.push(s);
        }
        Ok(swarm)
    }

    /// Current time, s (exactly `step / steps_per_second`, no accumulated rounding).
    pub fn time(&self) -> f64 {
        self.step_index as f64 / self.steps_per_second as f64
    }

    /// Integration step, s.
    pub fn step_s(&self) -> f64 {
        self.step_s
    }

    /// Steps between log rows.
    pub fn steps_per_log(&self) -> u32 {
        self.steps_per_log
    }

    /// Vehicle states.
    pub fn states(&self) -> &[VehicleState] {
        &self.states
    }

    /// Mutable vehicle states (to start a test from a perturbed state).
    pub fn states_mut(&mut self) -> &mut [VehicleState] {
        &mut self.states
    }

    /// The controller outputs of the latest step, per vehicle.
    pub fn commands(&self) -> &[ControlOutput] {
        &self.commands
    }

    /// The vehicle model in use.
    pub fn model(&self) -> &VehicleModel {
        &self.model
    }

    /// Vehicle `i`'s position reference at `t` (NED, m).
    pub fn reference(&mut self, i: usize, t: f64) -> PositionNed {
        let p = self.tracks[i].at(t, &mut self.cursors[i]);
        let [n0, e0] = self.slots[i];
        PositionNed::new(n0 + p.dn, e0 + p.de, down_of_height(p.h))
    }

    /// Advances every vehicle by one step. When the step starts on a log instant, returns the
    /// rows logged at that instant (one per vehicle, in index order).
    pub fn step<W: WindField + ?Sized>(&mut self, wind: &W) -> Option<&[FlightLogRow]> {
        let logged = self.prepare(wind);
        self.integrate(wind);
        if logged { Some(&self.rows) } else { None }
    }

    /// Runs until `duration_s` and hands every log instant's rows (t = 0 to `duration_s`
    /// inclusive) to `sink`. Stops with an error on a non-finite state or a vehicle sinking
    /// through the ground; records (in the report) vehicles found outside `bounds`.
    pub fn fly<W: WindField + ?Sized>(
        &mut self,
        wind: &W,
        duration_s: f64,
        bounds: Option<&Domain>,
        mut sink: impl FnMut(&[FlightLogRow]) -> std::io::Result<()>,
    ) -> Result<FlightReport, FlightError> {
        let interval = self.steps_per_log as f64 / self.steps_per_second as f64;
        let samples = duration_s / interval;
        if !(samples.is_finite() && samples >= 0.0 && (samples - samples.round()).abs() < 1e-6) {
            return Err(FlightError::Duration {
                duration_s,
                interval_s: interval,
            });
        }
        let total = samples.round() as u64 * self.steps_per_log as u64;
        while self.step_index <= total {
            let logged = self.prepare(wind);
            if logged {
                self.check(bounds)?;
                sink(&self.rows)?;
            }
            if self.step_index == total {
                break;
            }
            self.integrate(wind);
        }
        Ok(self.report())
    }

    /// Domain exits and lateral-limit statistics so far.
    pub fn report(&self) -> FlightReport {
        let steps = self.step_index.max(1) as f64;
        FlightReport {
            domain_exits: self.exits.iter().flatten().copied().collect(),
            lateral_limited_fraction: self
                .lateral_limited
                .iter()
                .map(|&k| k as f64 / steps)
                .collect(),
        }
    }

    fn check(&mut self, bounds: Option<&Domain>) -> Result<(), FlightError> {
        let t = self.time();
        for uas in 0..self.states.len() {
            let (s, w) = (&self.states[uas], &self.winds[uas]);
            if !s.is_finite() || !w.to_array().iter().all(|x| x.is_finite()) {
                return Err(FlightError::NonFinite { uas, t, wind: *w });
            }
            let (n, e, h) = (s.pos.x, s.pos.y, height_of_down(s.pos.z));
            if h < -GROUND_TOLERANCE_M {
                return Err(FlightError::BelowGround { uas, t, h });
            }
            if let Some(b) = bounds {
                // Heights between the ground tolerance and the floor count as the floor.
                if self.exits[uas].is_none() && !b.contains(n, e, h.max(b.height[0])) {
                    self.exits[uas] = Some(DomainExit { uas, t, n, e, h });
                }
            }
        }
        Ok(())
    }

    /// Reference, wind and control for every vehicle at the current time; fills the log rows
    /// when this is a log instant and says so.
    fn prepare<W: WindField + ?Sized>(&mut self, wind: &W) -> bool {
        let t = self.time();
        let logged = self
            .step_index
            .is_multiple_of(u64::from(self.steps_per_log));
        if logged {
            self.rows.clear();
        }
        for i in 0..self.states.len() {
            let r = self.reference(i, t);
            let state = self.states[i];
            self.winds[i] = wind.wind_at_ned(&state.pos, t);
            self.commands[i] =
                self.controller
                    .update(&self.model, &mut self.memory[i], &state, &r, self.step_s);
            self.lateral_limited[i] += u64::from(self.commands[i].lateral_limited);
            if logged {
                let row = self.row(i, t, &r);
                self.rows.push(row);
            }
        }
        logged
    }

    fn integrate<W: WindField + ?Sized>(&mut self, wind: &W) {
        let t = self.time();
        let h = self.step_s;
        for i in 0..self.states.len() {
            let step_wind = StepWind {
                at_start: self.winds[i],
                sampling: self.sampling,
                field: |p: &PositionNed, ts: f64| wind.wind_at_ned(p, ts),
            };
            let s = &self.states[i];
            self.states[i] = rk4_step(
                &self.model,
                s,
                &self.commands[i].rotor_cmd,
                t,
                h,
                &step_wind,
            );
        }
        self.step_index += 1;
    }

    /// The log row of vehicle `i` at this instant: its state (plus navigation error), dv/dt
    /// from the dynamics, the thrust command, reference and true wind.
    fn row(&mut self, i: usize, t: f64, r: &PositionNed) -> FlightLogRow {
        let s = &self.states[i];
        let wind = self.winds[i];
        let acc = self
            .model
            .derivative(s, &self.commands[i].rotor_cmd, wind)
            .vel;
        let mut row = FlightLogRow {
            // step / steps_per_second, correctly rounded: k / 10 exactly at 10 Hz.
            t,
            uas: i as u32,
            pos: s.pos,
            vel: s.vel,
            acc,
            thrust_cmd: self.commands[i].thrust_cmd,
            euler: Euler321 {
                yaw: wrap_pi(s.euler.yaw),
                ..s.euler
            },
            pos_ref: *r,
            wind,
        };
        if let Some(src) = self.noise.get_mut(i) {
            let err = src.sample();
            row.pos += err.pos;
            row.vel += err.vel;
            row.acc += err.acc;
            row.euler = err.add_euler(row.euler);
        }
        row
    }
}

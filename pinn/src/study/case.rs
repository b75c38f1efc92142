//! One case of the swarm-size study: which box the truth is synthesised on, which mission the
//! swarm flies, and the flight that makes its observations.

use std::str::FromStr;

use serde::{Deserialize, Serialize};
use sim_host::atmosphere::{Atmosphere, Domain, Regime, WindConfig};
use sim_host::flight::FlightPlan;
use sim_host::flight::config::FlightConfig;
use sim_host::flight::mission::{
    Formation, FormationPreset, Mission, Pattern, Profile, UpDown, VehicleOverride, Waypoint,
    Waypoints,
};
use sim_host::flight::sensors::NoiseMode;
use sim_host::formats::mast::MastParams;

/// The horizontal extent of the paper's box, m: the swarm and the scored grid stay in it.
pub const PAPER_BOX_M: f64 = 210.0;
/// The wider box's extent, m (four times the paper's), and its points per horizontal axis
/// (the paper box's 64 points per 210 m, the same spacing).
pub const WIDE_BOX_M: f64 = 840.0;
const WIDE_BOX_POINTS: usize = 256;

/// The periodic box the truth is synthesised on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoxKind {
    /// The paper's 210 m box (64 x 64 points).
    Paper,
    /// An 840 m box (256 x 256 points); swarm and scored grid in its central 210 m.
    Wide,
}

/// What every vehicle's reference does (all at the paper's climb rate).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MissionKind {
    /// The paper's profile: the swarm climbs together, 0 to 1000 m from 10 s to 350 s; 400 s.
    Profile,
    /// The same climb, vehicle `i` starting `i * 160 / (n - 1)` s later (the swarm's starts
    /// spread over 160 s, so each height is seen at n times); 560 s.
    Staggered,
    /// From 20 m up to 1000 m and back down at the paper's rate (each height seen twice, up to
    /// 667 s apart); odd vehicles start half a leg (167 s) later, so half the swarm climbs
    /// while the other half descends; 853 s.
    Updown,
    /// The paper's climb after a calibration hover: the swarm takes off gathered around a
    /// 10 m mast (its formation shrunk to [`CALIBRATION_SCALE`]), hovers beside it at the
    /// mast's height from 5 s to 65 s, spreads to its slots by 80 s and climbs from 10 m to
    /// 1000 m at the paper's rate; 470 s. Each vehicle's constant error is measured against
    /// the mast ([`crate::calibration`]).
    Calibrated,
}

/// The calibration mission's mast: north and east of the formation's centre, m, and its
/// instrument's height, m (a standard 10 m mast at the launch site).
pub const CALIBRATION_MAST: ([f64; 2], f64) = ([0.0, -5.0], 10.0);
/// During the calibration hover the formation is shrunk to this fraction of its spread
/// (cross5's corners 10.6 m from its centre).
pub const CALIBRATION_SCALE: f64 = 0.15;

/// The paper's climb rate, m/s (1000 m from 10 s to 350 s).
const CLIMB_RATE_M_S: f64 = 1000.0 / 340.0;
/// The up-down mission turns at this height, m: a descent to 0 m undershoots into the ground
/// (measured: uas 0 hit the ground at 690.3 s, -0.73 m, on cross5 seed 1).
const UPDOWN_BOTTOM_M: f64 = 20.0;
/// The staggered mission spreads the swarm's starts over this long, s.
const STAGGER_SPAN_S: f64 = 160.0;

macro_rules! names {
    ($t:ty, $what:literal, $($v:ident => $s:literal),+) => {
        impl $t {
            /// The name used on the command line and in case names.
            pub const fn name(self) -> &'static str {
                match self { $(Self::$v => $s),+ }
            }
        }
        impl FromStr for $t {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                match s {
                    $($s => Ok(Self::$v),)+
                    other => Err(format!(
                        "{}: unknown {other:?}, expected one of {}",
                        $what,
                        [$($s),+].join(", ")
                    )),
                }
            }
        }
    };
}

names!(BoxKind, "--box", Paper => "paper", Wide => "wide");
names!(MissionKind, "--mission", Profile => "profile", Staggered => "staggered", Updown => "updown", Calibrated => "calibrated");

impl BoxKind {
    /// The truth's configuration: the regime's draw for `seed`, on this box.
    pub fn wind(self, regime: Regime, seed: u64) -> WindConfig {
        let mut c = WindConfig::draw(regime, seed);
        if self == Self::Wide {
            c.grid.nx = WIDE_BOX_POINTS;
            c.grid.ny = WIDE_BOX_POINTS;
            c.grid.length_north = WIDE_BOX_M;
            c.grid.length_east = WIDE_BOX_M;
        }
        c
    }

    /// The part of `atmo`'s domain the swarm flies in and the scores cover: the central
    /// 210 m (the whole domain for the paper's box).
    pub fn scored_area(self, atmo: &Atmosphere) -> Domain {
        let d = *atmo.domain();
        let centre = |[lo, hi]: [f64; 2]| {
            let (c, h) = (0.5 * (lo + hi), 0.5 * PAPER_BOX_M.min(hi - lo));
            [c - h, c + h]
        };
        Domain {
            north: centre(d.north),
            east: centre(d.east),
            height: d.height,
        }
    }
}

impl MissionKind {
    /// The mission for a swarm in `formation`.
    pub fn mission(self, formation: &Formation) -> Mission {
        let n = formation.len();
        let climb = Pattern::Profile(Profile {
            from_m: 0.0,
            to_m: 1000.0,
            start_s: 10.0,
            end_s: 350.0,
        });
        match self {
            Self::Profile => Mission::paper(),
            Self::Staggered => Mission {
                duration_s: 350.0 + STAGGER_SPAN_S + 50.0,
                delay_step_s: STAGGER_SPAN_S / n.saturating_sub(1).max(1) as f64,
                pattern: climb,
                vehicles: Vec::new(),
            },
            Self::Updown => {
                let leg = (1000.0 - UPDOWN_BOTTOM_M) / CLIMB_RATE_M_S;
                Mission {
                    duration_s: 10.0 + 2.5 * leg + 10.0,
                    delay_step_s: 0.0,
                    pattern: Pattern::UpDown(UpDown {
                        bottom_m: UPDOWN_BOTTOM_M,
                        top_m: 1000.0,
                        start_s: 10.0,
                        rate_m_s: CLIMB_RATE_M_S,
                        hold_s: 0.0,
                        cycles: 1,
                    }),
                    vehicles: vec![VehicleOverride {
                        uas: (1..n).step_by(2).collect(),
                        delay_s: 0.5 * leg,
                        pattern: None,
                    }],
                }
            }
            Self::Calibrated => calibrated(formation),
        }
    }

    /// The mast the mission calibrates against, if any.
    pub fn mast(self) -> Option<MastParams> {
        (self == Self::Calibrated).then(|| {
            let (ne, h) = CALIBRATION_MAST;
            MastParams::at(ne, h)
        })
    }
}

/// [`MissionKind::Calibrated`] for `formation`: one waypoint list per vehicle (its gathering
/// point depends on its slot).
fn calibrated(formation: &Formation) -> Mission {
    let (_, h) = CALIBRATION_MAST;
    let climb_end = 80.0 + (1000.0 - h) / CLIMB_RATE_M_S;
    let vehicles = formation
        .slots
        .iter()
        .enumerate()
        .map(|(uas, &[n, e])| {
            let (dn, de) = ((CALIBRATION_SCALE - 1.0) * n, (CALIBRATION_SCALE - 1.0) * e);
            let at = |t, h, near: bool| Waypoint {
                t,
                h,
                dn: if near { dn } else { 0.0 },
                de: if near { de } else { 0.0 },
            };
            VehicleOverride {
                uas: vec![uas],
                delay_s: 0.0,
                pattern: Some(Pattern::Waypoints(Waypoints {
                    points: vec![
                        at(0.0, 0.0, true),
                        at(5.0, h, true),
                        at(65.0, h, true),
                        at(80.0, h, false),
                        at(climb_end, 1000.0, false),
                    ],
                })),
            }
        })
        .collect();
    Mission {
        duration_s: (climb_end + 50.0).ceil(),
        delay_step_s: 0.0,
        pattern: Pattern::default(),
        vehicles,
    }
}

/// The formation preset with `n` vehicles.
pub fn preset_of_size(n: usize) -> Result<FormationPreset, String> {
    FormationPreset::ALL
        .into_iter()
        .find(|p| p.slots().len() == n)
        .ok_or_else(|| {
            let sizes: Vec<String> = FormationPreset::ALL
                .iter()
                .map(|p| p.slots().len().to_string())
                .collect();
            format!(
                "--formations: no preset has {n} vehicles, expected one of {}",
                sizes.join(", ")
            )
        })
}

/// The time the mean flow takes to cross the box (its length over the advection speed at the
/// advection height, averaged over `t_end`): the turbulence at a fixed point repeats after
/// about this long when the wind blows along an axis, s.
pub fn repeat_period_s(atmo: &Atmosphere, t_end: f64) -> f64 {
    let g = &atmo.config().grid;
    let h = atmo.config().turbulence.advection_height;
    let d = atmo.advection_displacement(h, t_end);
    let speed = d[0].hypot(d[1]) / t_end.max(1e-9);
    g.length_north.min(g.length_east) / speed.max(1e-9)
}

/// What a case flies: the formation, its mission and the vehicles' sensors.
#[derive(Clone, Copy, Debug)]
pub struct CaseFlight {
    /// The formation preset.
    pub preset: FormationPreset,
    /// The mission kind.
    pub mission: MissionKind,
    /// Sensor noise on the logged states.
    pub noise: NoiseMode,
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Mission length override, s.
    pub duration_s: Option<f64>,
    /// The vehicle (airframe, controller, log rate): the paper's without one.
    pub config: Option<FlightConfig>,
}

impl CaseFlight {
    /// The flight plan: the preset's formation flying the mission with the vehicle and its
    /// sensors.
    pub fn plan(&self) -> FlightPlan {
        let formation = Formation::preset(self.preset);
        let mut m = self.mission.mission(&formation);
        if let Some(d) = self.duration_s {
            m.duration_s = d;
        }
        let mut plan = FlightPlan::paper(formation);
        if let Some(c) = self.config {
            plan.config = c;
        }
        plan.config.noise_mode = self.noise;
        plan.mission = m;
        plan.mission_source = format!("study mission {}", self.mission.name());
        plan
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_bad_names_are_named() {
        for b in [BoxKind::Paper, BoxKind::Wide] {
            assert_eq!(b.name().parse::<BoxKind>().unwrap(), b);
        }
        for m in [
            MissionKind::Profile,
            MissionKind::Staggered,
            MissionKind::Updown,
            MissionKind::Calibrated,
        ] {
            assert_eq!(m.name().parse::<MissionKind>().unwrap(), m);
        }
        let e = "huge".parse::<BoxKind>().unwrap_err();
        assert!(
            e.contains("--box") && e.contains("huge") && e.contains("wide"),
            "{e}"
        );
        assert!(preset_of_size(8).unwrap_err().contains("8"));
        assert_eq!(preset_of_size(5).unwrap(), FormationPreset::Cross5);
        assert_eq!(preset_of_size(12).unwrap(), FormationPreset::Grid3x4);
    }

    #[test]
    fn missions_revisit_heights_and_stay_valid() {
        for n in [4, 5, 9] {
            let f = Formation::preset(preset_of_size(n).unwrap());
            for k in [
                MissionKind::Profile,
                MissionKind::Staggered,
                MissionKind::Updown,
                MissionKind::Calibrated,
            ] {
                let m = k.mission(&f);
                let tracks = m.tracks(&f, None, "test").unwrap();
                // Every vehicle reaches the top before the mission ends.
                for (i, t) in tracks.iter().enumerate() {
                    let top = t
                        .knots()
                        .iter()
                        .find(|k| k.h >= 1000.0)
                        .map(|k| k.t)
                        .unwrap();
                    assert!(top <= m.duration_s, "{k:?} n {n} uas {i}: top at {top} s");
                }
            }
            // Staggered: the last vehicle starts 160 s after the first.
            let s = MissionKind::Staggered.mission(&f);
            assert!((s.delay_step_s * (n - 1) as f64 - STAGGER_SPAN_S).abs() < 1e-9);
            // Up-down: vehicle 1 is half a leg behind vehicle 0, and nobody descends below
            // the turning height.
            let t = MissionKind::Updown
                .mission(&f)
                .tracks(&f, None, "t")
                .unwrap();
            let top = |i: usize| t[i].knots().iter().find(|k| k.h >= 1000.0).unwrap().t;
            let half_leg = 0.5 * (1000.0 - UPDOWN_BOTTOM_M) / CLIMB_RATE_M_S;
            assert!((top(1) - top(0) - half_leg).abs() < 1e-6);
            assert!(
                t.iter()
                    .all(|t| t.knots().iter().all(|k| k.h >= UPDOWN_BOTTOM_M))
            );
        }
    }

    #[test]
    fn the_calibration_hover_is_beside_the_mast() {
        let ([mn, me], mh) = CALIBRATION_MAST;
        let radius = crate::calibration::CalibrationParams::default().radius_m;
        for n in [4, 5, 9, 16] {
            let f = Formation::preset(preset_of_size(n).unwrap());
            let m = MissionKind::Calibrated.mission(&f);
            let tracks = m.tracks(&f, None, "t").unwrap();
            for (i, t) in tracks.iter().enumerate() {
                let [sn, se] = f.slots[i];
                let mut c = 0;
                for time in [5.0, 35.0, 65.0] {
                    let p = t.at(time, &mut c);
                    let d = (sn + p.dn - mn).hypot(se + p.de - me);
                    assert!(
                        d <= radius && p.h == mh,
                        "n {n} uas {i} t {time}: {d} m, {p:?}"
                    );
                }
                let p = t.at(80.0, &mut c);
                assert_eq!((p.dn, p.de, p.h), (0.0, 0.0, mh), "n {n} uas {i}");
            }
        }
        assert!(MissionKind::Calibrated.mast().is_some() && MissionKind::Profile.mast().is_none());
    }

    #[test]
    fn the_shipped_calibrated_mission_is_the_studys_on_cross5() {
        let f = Formation::preset(FormationPreset::Cross5);
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../examples/missions/calibrated_profile.toml"
        );
        let file = Mission::from_toml_file(std::path::Path::new(path)).unwrap();
        let ours = MissionKind::Calibrated.mission(&f);
        assert_eq!(file.duration_s, ours.duration_s);
        let (a, b) = (
            file.tracks(&f, None, "file").unwrap(),
            ours.tracks(&f, None, "study").unwrap(),
        );
        for (ta, tb) in a.iter().zip(&b) {
            assert_eq!(ta.knots().len(), tb.knots().len());
            for (ka, kb) in ta.knots().iter().zip(tb.knots()) {
                let d = [ka.t - kb.t, ka.dn - kb.dn, ka.de - kb.de, ka.h - kb.h];
                assert!(d.iter().all(|x| x.abs() < 1e-9), "{ka:?} against {kb:?}");
            }
        }
    }

    #[test]
    fn wide_box_keeps_the_spacing_and_scores_the_centre() {
        let w = BoxKind::Wide.wind(Regime::Moderate, 3);
        let p = BoxKind::Paper.wind(Regime::Moderate, 3);
        assert_eq!(w.mean, p.mean);
        assert!(
            (w.grid.length_north / w.grid.nx as f64 - p.grid.length_north / p.grid.nx as f64).abs()
                < 1e-12
        );
        assert!(w.validate().is_ok());
    }
}

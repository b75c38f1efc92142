//! Closed-loop behaviour of the paper's vehicle and controller: hover, step response, climb,
//! tilt into a steady wind, long turbulent-free flights without NaN.
//!
//! The figures these tests measure are the ones quoted in `sim-host/FLIGHT.md`; run with
//! `cargo test --release -p sim-host --test flight_closed_loop -- --nocapture` to see them.

use sim_host::atmosphere::{UniformWind, WindField, WindNed};
use sim_host::flight::config::FlightConfig;
use sim_host::flight::mission::{Formation, Hold, Mission, Pattern, Track};
use sim_host::flight::swarm::Swarm;

fn single(pattern: Pattern) -> (Formation, Vec<Track>) {
    let f = Formation {
        name: "one".into(),
        slots: vec![[0.0, 0.0]],
    };
    let m = Mission {
        pattern,
        ..Mission::paper()
    };
    let tracks = m.tracks(&f, None, "test").unwrap();
    (f, tracks)
}

fn hold(h: f64) -> (Formation, Vec<Track>) {
    single(Pattern::Hold(Hold { h_m: h }))
}

fn calm() -> UniformWind {
    UniformWind(WindNed::new(0.0, 0.0, 0.0))
}

/// Overshoot (fraction), ringing period (s) and 2 % settling time (s) of a step of `size`
/// m in north from `series` of (t, error) where error = n - n_ref starts at -size.
fn step_metrics(series: &[(f64, f64)], size: f64) -> (f64, f64, f64) {
    let overshoot = series.iter().map(|&(_, e)| e).fold(f64::MIN, f64::max) / size;
    // Upward zero crossings (error from - to +), interpolated: one per period.
    let mut ups = Vec::new();
    for w in series.windows(2) {
        let ((t0, e0), (t1, e1)) = (w[0], w[1]);
        if e0 < 0.0 && e1 >= 0.0 {
            ups.push(t0 + (t1 - t0) * (-e0) / (e1 - e0));
        }
    }
    let period = if ups.len() >= 2 {
        (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64
    } else {
        f64::NAN
    };
    let settle = series
        .iter()
        .rev()
        .find(|&&(_, e)| e.abs() > 0.02 * size)
        .map_or(0.0, |&(t, _)| t);
    (overshoot, period, settle)
}

fn north_step(config: &FlightConfig, seconds: f64) -> Vec<(f64, f64)> {
    let (f, tracks) = hold(100.0);
    let mut swarm = Swarm::new(config, &f, tracks, 0).unwrap();
    swarm.states_mut()[0].pos[0] = -5.0;
    let wind = calm();
    let steps = (seconds / swarm.step_s()).round() as usize;
    let mut series = Vec::with_capacity(steps);
    for _ in 0..steps {
        series.push((swarm.time(), swarm.states()[0].pos[0]));
        swarm.step(&wind);
    }
    series
}

#[test]
fn hover_holds_position_and_rotor_speeds_settle_at_trim() {
    let (f, tracks) = hold(50.0);
    let config = FlightConfig::default();
    let mut swarm = Swarm::new(&config, &f, tracks, 0).unwrap();
    // Start off trim: 1 m low, rotors 5 % slow, tilted 2 degrees: it must recover.
    {
        let s = &mut swarm.states_mut()[0];
        s.pos[2] += 1.0;
        s.rotor = s.rotor.map(|w| 0.95 * w);
        s.euler.roll = 2f64.to_radians();
    }
    let wind = calm();
    // The height integrator (K_iv = 0.04 against k_v K_pv = 5.5) leaves a slow mode with a
    // time constant of about 140 s, so the last centimetres take minutes.
    let mut at_120 = 0.0;
    for k in 0..(900.0 / swarm.step_s()) as usize {
        if k == (120.0 / swarm.step_s()) as usize {
            at_120 = swarm.states()[0].pos[2] + 50.0;
        }
        swarm.step(&wind);
    }
    let s = swarm.states()[0];
    let hover = (2.59f64 * 9.81 / (4.0 * 1.1e-5)).sqrt();
    println!(
        "hover: height error at 120 s {at_120:.4} m; after 900 s pos {:?}, rotor {:?}, trim {hover:.3}",
        s.pos, s.rotor
    );
    for w in s.rotor {
        assert!((w - hover).abs() < 1e-3, "rotor {w} vs trim {hover}");
    }
    assert!(
        s.pos[0].abs() < 1e-3 && s.pos[1].abs() < 1e-3 && (s.pos[2] + 50.0).abs() < 1e-3,
        "{:?}",
        s.pos
    );
    assert!(s.euler.to_vector().iter().all(|a| a.abs() < 1e-4));
}

#[test]
fn north_step_with_paper_gains_is_stable_but_barely_damped() {
    let series = north_step(&FlightConfig::default(), 80.0);
    let (overshoot, period, settle) = step_metrics(&series, 5.0);
    println!(
        "5 m north step, paper gains: overshoot {:.1} %, period {period:.2} s, 2 % settling {settle:.1} s",
        overshoot * 100.0
    );
    // Independent model (DESIGN.md): 58 % overshoot, 4.8 s period, ~28 s settling.
    assert!((overshoot - 0.58).abs() < 0.03, "overshoot {overshoot}");
    assert!((period - 4.8).abs() < 0.2, "period {period}");
    assert!((settle - 28.0).abs() < 3.0, "settling {settle}");
    // Stable: the last 20 s stay within 1 cm.
    assert!(
        series
            .iter()
            .filter(|(t, _)| *t > 60.0)
            .all(|(_, e)| e.abs() < 0.01)
    );
}

#[test]
fn doubling_attitude_kp_damps_the_step() {
    let mut config = FlightConfig::default();
    config.controller.kp_att = nalgebra::Vector3::new(2.6, 2.6, 1.2);
    let series = north_step(&config, 60.0);
    let (overshoot, period, settle) = step_metrics(&series, 5.0);
    println!(
        "5 m north step, kp_att roll/pitch 2.6: overshoot {:.1} %, period {period:.2} s, settling {settle:.1} s",
        overshoot * 100.0
    );
    // DESIGN.md: about 30 % overshoot.
    assert!((overshoot - 0.30).abs() < 0.04, "overshoot {overshoot}");
    assert!(settle < 20.0, "settling {settle}");
}

#[test]
fn climb_tracks_the_paper_profile() {
    let (f, tracks) = single(Pattern::default());
    let mut swarm = Swarm::new(&FlightConfig::default(), &f, tracks, 0).unwrap();
    let mut rows = Vec::new();
    swarm
        .fly(&calm(), 400.0, None, |r| {
            rows.extend_from_slice(r);
            Ok(())
        })
        .unwrap();
    assert_eq!(rows.len(), 4001);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.t, k as f64 / 10.0);
        assert!(r.is_finite());
    }
    // Height error h_ref - h = d - d_ref.
    let lag = |t: f64| {
        let r = &rows[(t * 10.0) as usize];
        r.pos[2] - r.pos_ref[2]
    };
    let (max_lag, t_lag) = rows
        .iter()
        .map(|r| (r.pos[2] - r.pos_ref[2], r.t))
        .fold((f64::MIN, 0.0), |a, b| if b.0 > a.0 { b } else { a });
    let overshoot = rows
        .iter()
        .filter(|r| r.t >= 350.0)
        .map(|r| r.pos_ref[2] - r.pos[2])
        .fold(f64::MIN, f64::max);
    let t_over = rows
        .iter()
        .filter(|r| r.t >= 350.0)
        .max_by(|a, b| (a.pos_ref[2] - a.pos[2]).total_cmp(&(b.pos_ref[2] - b.pos[2])))
        .unwrap()
        .t;
    let final_err = rows.last().map(|r| r.pos[2] - r.pos_ref[2]).unwrap();
    println!(
        "climb: lag at 30 s {:.3} m, 60 s {:.3} m, 200 s {:.3} m, 340 s {:.3} m, max lag {max_lag:.3} m at {t_lag:.1} s; \
         overshoot after 350 s {overshoot:.3} m at {t_over:.1} s; error at 400 s {final_err:.3} m",
        lag(30.0),
        lag(60.0),
        lag(200.0),
        lag(340.0)
    );
    // DESIGN.md: about 2.8 m behind early in the climb, about 2.5 m overshoot after 350 s.
    assert!(
        (max_lag - 2.8).abs() < 0.15 && t_lag < 40.0,
        "early lag {max_lag} at {t_lag}"
    );
    assert!((overshoot - 2.5).abs() < 0.15, "overshoot {overshoot}");
    // Stated bound: the height stays within 3 m of the profile over the whole flight.
    assert!(rows.iter().all(|r| (r.pos[2] - r.pos_ref[2]).abs() < 3.0));
    // No horizontal drift in calm air.
    assert!(
        rows.iter()
            .all(|r| r.pos[0].abs() < 1e-9 && r.pos[1].abs() < 1e-9)
    );
}

/// Steady tilt holding position in a uniform wind, and the drag-balance prediction.
fn steady_tilt(wind: WindNed<f64>, pattern: Pattern, at: f64) -> ([f64; 3], [f64; 3], f64) {
    let (f, tracks) = single(pattern);
    let mut swarm = Swarm::new(&FlightConfig::default(), &f, tracks, 0).unwrap();
    let field = UniformWind(wind);
    while swarm.time() < at {
        swarm.step(&field);
    }
    let s = swarm.states()[0];
    // Force balance: thrust = m (dv/dt - g e_down) - F_drag, with dv/dt ~ 0.
    let a = estimator_core::AirframeParams::PAPER;
    let v_air: Vec<f64> = (0..3).map(|i| s.vel[i] - wind.to_array()[i]).collect();
    let speed = v_air.iter().map(|x| x * x).sum::<f64>().sqrt();
    let cd = [a.cd_xy, a.cd_xy, a.cd_z];
    let drag: Vec<f64> = (0..3)
        .map(|i| -0.5 * a.air_density * cd[i] * speed * v_air[i])
        .collect();
    // Required thrust vector T_vec = m g e_down... solved: -T z_b = -drag - m g e_down.
    let need = [-drag[0], -drag[1], -drag[2] - a.mass * a.gravity];
    // z_b = -need / |need|; with yaw 0: phi = asin(-z_b,y), theta = atan2(z_b,x, z_b,z).
    let n = need.iter().map(|x| x * x).sum::<f64>().sqrt();
    let zb = need.map(|x| -x / n);
    let predicted = [(-zb[1]).asin(), zb[0].atan2(zb[2]), 0.0];
    let e = s.euler;
    ([e.roll, e.pitch, e.yaw], predicted, speed)
}

#[test]
fn vehicle_tilts_into_a_steady_wind_by_the_drag_balance() {
    // 5 m/s wind blowing toward north (from the south): lean south, nose up (theta > 0).
    let (euler, predicted, _) = steady_tilt(
        WindNed::new(5.0, 0.0, 0.0),
        Pattern::Hold(Hold { h_m: 100.0 }),
        150.0,
    );
    let design = (0.5f64 * 1.225 * 0.072 * 25.0 / (2.59 * 9.81)).atan();
    println!(
        "5 m/s north wind: pitch {:.4} deg, drag balance {:.4} deg, DESIGN.md tan(theta) = {:.4} deg",
        euler[1].to_degrees(),
        predicted[1].to_degrees(),
        design.to_degrees()
    );
    assert!(euler[1] > 0.0, "tilts into the wind");
    assert!((design.to_degrees() - 2.48).abs() < 0.01);
    assert!(
        (euler[1] - design).abs() < 0.05 * design,
        "{} vs {design}",
        euler[1]
    );
    assert!((euler[1] - predicted[1]).abs() < 1e-3 * design);
    assert!(euler[0].abs() < 1e-9);

    // Wind toward east-south-east: lean into it with roll < 0 and pitch < 0.
    let w = WindNed::new(-3.0, 6.0, 0.0);
    let (euler, predicted, _) = steady_tilt(w, Pattern::Hold(Hold { h_m: 100.0 }), 150.0);
    println!(
        "(-3, 6, 0) m/s wind: roll/pitch {:?} deg, balance {:?} deg",
        euler.map(f64::to_degrees),
        predicted.map(f64::to_degrees)
    );
    assert!(euler[0] < 0.0 && euler[1] < 0.0);
    for i in 0..2 {
        assert!(
            (euler[i] - predicted[i]).abs() < 0.01 * predicted[i].abs(),
            "axis {i}"
        );
    }
}

#[test]
fn climbing_tilt_includes_the_climb_rate_in_the_airspeed() {
    let (euler, predicted, speed) =
        steady_tilt(WindNed::new(5.0, 0.0, 0.0), Pattern::default(), 200.0);
    let level = (0.5f64 * 1.225 * 0.072 * 25.0 / (2.59 * 9.81)).atan();
    println!(
        "climbing at 2.94 m/s in 5 m/s wind: pitch {:.4} deg, balance {:.4} deg (airspeed {speed:.3} m/s), level-flight formula {:.4} deg",
        euler[1].to_degrees(),
        predicted[1].to_degrees(),
        level.to_degrees()
    );
    assert!((euler[1] - predicted[1]).abs() < 0.01 * predicted[1]);
    assert!(euler[1] > 1.05 * level, "the climb adds to the airspeed");
}

#[test]
fn sixteen_vehicles_400_s_in_the_high_regime_log_10_hz_without_nan() {
    use sim_host::atmosphere::{Atmosphere, Regime, WindConfig};
    let atmo = Atmosphere::new(&WindConfig::draw(Regime::High, 4)).unwrap();
    let f = Formation::preset(sim_host::flight::mission::FormationPreset::Grid4x4);
    let tracks = Mission::paper()
        .tracks(&f, Some(atmo.domain()), "test")
        .unwrap();
    let mut swarm = Swarm::new(&FlightConfig::default(), &f, tracks, 4).unwrap();
    let mut rows = Vec::new();
    let report = swarm
        .fly(&atmo, 400.0, Some(atmo.domain()), |r| {
            rows.extend_from_slice(r);
            Ok(())
        })
        .unwrap();
    assert_eq!(rows.len(), 16 * 4001);
    for (k, chunk) in rows.chunks(16).enumerate() {
        for (i, r) in chunk.iter().enumerate() {
            assert_eq!((r.t, r.uas), (k as f64 / 10.0, i as u32));
            assert!(r.is_finite(), "{r:?}");
        }
    }
    let worst = rows
        .iter()
        .map(|x| (x.pos[0] - x.pos_ref[0]).hypot(x.pos[1] - x.pos_ref[1]))
        .fold(0.0, f64::max);
    let wind = rows
        .iter()
        .map(|x| x.wind.n.hypot(x.wind.e))
        .fold(0.0, f64::max);
    println!(
        "16 vehicles, 400 s, high regime (seed 4): max horizontal wind {wind:.1} m/s, worst horizontal error {worst:.2} m, exits {}",
        report.domain_exits.len()
    );
}

#[test]
fn logged_acceleration_is_dv_dt_at_the_sample_instant() {
    struct Gusty;
    impl WindField for Gusty {
        fn wind_at(&self, north: f64, _east: f64, height: f64, t: f64) -> WindNed<f64> {
            let u = 4.0 + 0.01 * height + 1.5 * (0.7 * t + 0.2 * north).sin();
            WindNed::new(u, -2.0 + (1.3 * t).cos(), 0.4 * (0.9 * t).sin())
        }
    }
    // Sampling the wind at every RK4 stage makes v(t) smooth, so the central difference of
    // the states one step either side of a sample instant must match the logged dv/dt (to the
    // O(h) jerk jumps of the zero-order-held rotor commands).
    let (f, tracks) = single(Pattern::default());
    let mut config = FlightConfig::default();
    config.integration.wind_sampling = sim_host::flight::vehicle::WindSampling::PerStage;
    let mut swarm = Swarm::new(&config, &f, tracks, 0).unwrap();
    let h = swarm.step_s();
    let mut checked = 0;
    let mut previous_vel: Option<sim_host::ned::VelocityNed> = None;
    while swarm.time() < 60.0 {
        let vel_before = swarm.states()[0].vel;
        let logged = swarm.step(&Gusty).map(|rows| rows[0].acc);
        let vel_after = swarm.states()[0].vel;
        // Central difference around the sample instant, from the states one step either side.
        if let (Some(acc), Some(v_prev)) = (logged, previous_vel) {
            let central: Vec<f64> = (0..3)
                .map(|i| (vel_after[i] - v_prev[i]) / (2.0 * h))
                .collect();
            for i in 0..3 {
                assert!(
                    (central[i] - acc[i]).abs() < 2e-4,
                    "t {}: {central:?} vs {acc:?}",
                    swarm.time()
                );
            }
            checked += 1;
        }
        previous_vel = Some(vel_before);
    }
    assert!(checked > 500);
}

#[test]
fn a_wind_beyond_the_vehicle_is_recorded_not_hidden() {
    // Drag equals the lateral limit m 0.95 g tan(35 deg) at about 19.6 m/s: at 25 m/s the
    // vehicle is blown off station.
    let (f, tracks) = hold(100.0);
    let mut swarm = Swarm::new(&FlightConfig::default(), &f, tracks, 0).unwrap();
    let domain = sim_host::atmosphere::Domain {
        north: [-105.0, 105.0],
        east: [-105.0, 105.0],
        height: [0.0, 1010.0],
    };
    let report = swarm
        .fly(
            &UniformWind(WindNed::new(25.0, 0.0, 0.0)),
            120.0,
            Some(&domain),
            |_| Ok(()),
        )
        .unwrap();
    println!("25 m/s: {report:?}");
    assert_eq!(report.domain_exits.len(), 1);
    assert!(report.domain_exits[0].n > 105.0);
    assert!(report.lateral_limited_fraction[0] > 0.9);
    let mut swarm = Swarm::new(&FlightConfig::default(), &f, hold(100.0).1, 0).unwrap();
    let report = swarm
        .fly(
            &UniformWind(WindNed::new(18.0, 0.0, 0.0)),
            120.0,
            Some(&domain),
            |_| Ok(()),
        )
        .unwrap();
    assert!(
        report.domain_exits.is_empty(),
        "18 m/s is within the vehicle's reach: {report:?}"
    );
}

#[test]
fn slow_log_rates_and_other_steps_keep_exact_times() {
    let (f, tracks) = hold(20.0);
    let mut config = FlightConfig::default();
    config.integration.step_s = 0.001;
    config.integration.log_rate_hz = 0.5;
    let mut swarm = Swarm::new(&config, &f, tracks, 0).unwrap();
    let mut times = Vec::new();
    swarm
        .fly(&calm(), 10.0, None, |r| {
            times.push(r[0].t);
            Ok(())
        })
        .unwrap();
    assert_eq!(times, [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
    let err = Swarm::new(&config, &f, hold(20.0).1, 0)
        .unwrap()
        .fly(&calm(), 9.0, None, |_| Ok(()));
    assert!(err.unwrap_err().to_string().contains("9 s"));
}

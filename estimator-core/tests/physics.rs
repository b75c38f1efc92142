//! Drag inversion: recovers a known wind from frames synthesised from the paper's drag balance
//! (in NED), with the signs a pilot expects, and tracks the motor lag.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

mod common;

use estimator_core::{AirframeParams, DragInversion, FeatureFrame, PhysicsParams, WindNed};

const P: AirframeParams = AirframeParams::PAPER;

/// f64 forward model: the frame a vehicle shows with velocity `v`, acceleration `a` and
/// actual thrust `thrust` direction chosen to balance drag in wind `u` (yaw 0), NED.
/// Returns the frame (with `thrust_cmd = thrust`, i.e. steady motors).
fn steady_frame(v: [f64; 3], a: [f64; 3], u: [f64; 3]) -> FeatureFrame {
    let air = [v[0] - u[0], v[1] - u[1], v[2] - u[2]];
    let speed = (air[0] * air[0] + air[1] * air[1] + air[2] * air[2]).sqrt();
    let k = [
        0.5 * P.air_density * P.cd_xy,
        0.5 * P.air_density * P.cd_xy,
        0.5 * P.air_density * P.cd_z,
    ];
    let drag = [
        -k[0] * speed * air[0],
        -k[1] * speed * air[1],
        -k[2] * speed * air[2],
    ];
    // m a = T (-z_b) + drag + m g e_D  =>  T (-z_b) = m a - drag - m g e_D.
    let f = [
        P.mass * a[0] - drag[0],
        P.mass * a[1] - drag[1],
        P.mass * a[2] - drag[2] - P.mass * P.gravity,
    ];
    let t = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
    // z_b = -f / T = (sin(theta) cos(phi), -sin(phi), cos(theta) cos(phi)) at yaw 0.
    let zb = [-f[0] / t, -f[1] / t, -f[2] / t];
    let roll = (-zb[1]).asin();
    let pitch = zb[0].atan2(zb[2]);
    FeatureFrame {
        vn: v[0] as f32,
        ve: v[1] as f32,
        vd: v[2] as f32,
        an: a[0] as f32,
        ae: a[1] as f32,
        ad: a[2] as f32,
        thrust_cmd: t as f32,
        roll: roll as f32,
        pitch: pitch as f32,
        dn: 0.0,
        de: 0.0,
    }
}

fn settle(frame: &FeatureFrame) -> WindNed {
    let mut est = DragInversion::new(&PhysicsParams::default());
    let mut w = WindNed::default();
    for _ in 0..20 {
        w = est.update(frame);
    }
    w
}

#[test]
fn hover_in_5_m_s_wind_from_the_north_tilts_2_48_deg_nose_down() {
    // Wind FROM the north blows toward the south: U_N = -5.
    let frame = steady_frame([0.0; 3], [0.0; 3], [-5.0, 0.0, 0.0]);
    let deg = f64::from(frame.pitch).to_degrees();
    // DESIGN.md: tan(theta) = rho Cd_xy V^2 / (2 m g) -> 2.48 deg, nose down into the wind.
    assert!((deg + 2.4847).abs() < 1e-3, "pitch {deg} deg");
    assert!(frame.roll.abs() < 1e-9);
    let w = settle(&frame);
    println!("hover 5 m/s from N: {w:?}");
    // Tolerances: 1e-3 m/s horizontally; vertically the airspeed is zero, where the inversion
    // V = sqrt(F / k) amplifies the f32 rounding of T - m g (~2e-6 N) to ~6e-3 m/s.
    assert!((w.n + 5.0).abs() < 1e-3 && w.e.abs() < 1e-3, "{w:?}");
    assert!(w.d.abs() < 1e-2, "{w:?}");
}

#[test]
fn tilt_and_thrust_signs_map_to_wind_signs() {
    // Hovering nose down (pitch < 0): the wind comes from the north (U_N < 0).
    let mut f = steady_frame([0.0; 3], [0.0; 3], [0.0; 3]);
    f.pitch = -0.05;
    f.thrust_cmd = (P.mass * P.gravity / 0.05f64.cos()) as f32;
    let w = settle(&f);
    assert!(w.n < -3.0 && w.e.abs() < 1e-2, "{w:?}");
    // Rolled right (roll > 0: thrust tilts east): wind from the east (U_E < 0).
    let mut f = steady_frame([0.0; 3], [0.0; 3], [0.0; 3]);
    f.roll = 0.05;
    f.thrust_cmd = (P.mass * P.gravity / 0.05f64.cos()) as f32;
    let w = settle(&f);
    assert!(w.e < -3.0 && w.n.abs() < 1e-2, "{w:?}");
    // Less thrust than weight while hovering: an updraft (U_D < 0, down positive).
    let mut f = steady_frame([0.0; 3], [0.0; 3], [0.0; 3]);
    f.thrust_cmd -= 0.1;
    let w = settle(&f);
    assert!(w.d < -0.5, "{w:?}");
    // Climbing at 3 m/s (vd < 0) in still air needs extra thrust, and no wind is reported.
    let climb = steady_frame([0.0, 0.0, -3.0], [0.0; 3], [0.0; 3]);
    assert!(f64::from(climb.thrust_cmd) > P.mass * P.gravity + 0.5);
    let w = settle(&climb);
    assert!(
        w.n.abs() < 1e-3 && w.e.abs() < 1e-3 && w.d.abs() < 2e-3,
        "{w:?}"
    );
}

#[test]
fn recovers_random_steady_winds() {
    let mut rng = common::Rng(11);
    let mut worst = 0.0f32;
    for _ in 0..500 {
        let u = [7.0 * rng.sym(), 7.0 * rng.sym(), 1.0 * rng.sym()];
        let v = [2.0 * rng.sym(), 2.0 * rng.sym(), -1.5 + 1.5 * rng.sym()];
        let a = [0.5 * rng.sym(), 0.5 * rng.sym(), 0.3 * rng.sym()];
        let air_d = (v[2] - u[2]).abs();
        let frame = steady_frame(v.map(f64::from), a.map(f64::from), u.map(f64::from));
        let w = settle(&frame);
        let err = [(w.n - u[0]).abs(), (w.e - u[1]).abs(), (w.d - u[2]).abs()];
        // Away from zero vertical airspeed (see the hover test) every component within 2e-3.
        if air_d > 0.3 {
            assert!(
                err.iter().all(|e| *e < 2e-3),
                "u {u:?} v {v:?} a {a:?}: {w:?}"
            );
        } else {
            assert!(
                err[0] < 2e-3 && err[1] < 2e-3 && err[2] < 2e-2,
                "u {u:?}: {w:?}"
            );
        }
        worst = worst.max(err[0]).max(err[1]);
    }
    println!("worst horizontal error over 500 steady states: {worst:e} m/s");
}

/// Rotor speed of the first-order motor lag, integrated with RK4 at 1 ms from a command
/// `T_cmd(t)` that varies smoothly (what the simulator's 500 Hz controller produces).
fn lag_truth(t_cmd: impl Fn(f64) -> f64, t_end: f64) -> impl Fn(f64) -> f64 {
    let dt = 1e-3;
    let wc = move |t: f64| (t_cmd(t) / (4.0 * P.k_thrust)).sqrt();
    let mut w = wc(0.0);
    let n = (t_end / dt).round() as usize;
    let mut samples = vec![w];
    for i in 0..n {
        let t = i as f64 * dt;
        let f = |t: f64, w: f64| (wc(t) - w) / P.motor_tau;
        let k1 = f(t, w);
        let k2 = f(t + dt / 2.0, w + dt / 2.0 * k1);
        let k3 = f(t + dt / 2.0, w + dt / 2.0 * k2);
        let k4 = f(t + dt, w + dt * k3);
        w += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        samples.push(w);
    }
    move |t: f64| samples[(t / dt).round() as usize]
}

/// Vertical wind error of the drag inversion when its thrust estimate is off by `dt_n` N at
/// vertical airspeed `air_d` (first order: dF = 2 k_z |V| dV).
fn vertical_error_for_thrust_error(dt_n: f64, air_d: f64) -> f64 {
    dt_n / (2.0 * 0.5 * P.air_density * P.cd_z * air_d.abs())
}

#[test]
fn motor_lag_with_interpolated_command_tracks_a_varying_thrust() {
    // Climb at 3 m/s through a 5 m/s wind while T_cmd swings +-0.5 N at 0.5 Hz.
    let u = [-4.0, 3.0, 0.3];
    let v = [0.0, 0.0, -3.0];
    let base = steady_frame(v, [0.0; 3], u);
    let t0 = f64::from(base.thrust_cmd);
    let t_cmd = move |t: f64| t0 + 0.5 * (std::f64::consts::PI * t).sin();
    let omega = lag_truth(t_cmd, 21.0);
    let mut est = DragInversion::new(&PhysicsParams::default());
    // Zero-order hold of T_cmd between samples, for comparison (f64, same lag otherwise).
    let wc = |t: f64| (t_cmd(t) / (4.0 * P.k_thrust)).sqrt();
    let mut w_zoh = wc(0.0);
    let decay = (-0.1 / P.motor_tau).exp();
    let (mut worst_h, mut worst_d, mut worst_zoh) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..=200 {
        let t = k as f64 * 0.1;
        let thrust = 4.0 * P.k_thrust * omega(t).powi(2);
        if k > 0 {
            let u0 = wc(t - 0.1);
            w_zoh = u0 + (w_zoh - u0) * decay;
        }
        // Same attitude as the steady frame; the thrust surplus shows up as acceleration.
        let (sr, cr) = f64::from(base.roll).sin_cos();
        let (sp, cp) = f64::from(base.pitch).sin_cos();
        let zb = [sp * cr, -sr, cp * cr];
        let extra = thrust - t0;
        let a = [
            -extra * zb[0] / P.mass,
            -extra * zb[1] / P.mass,
            -extra * zb[2] / P.mass,
        ];
        let frame = FeatureFrame {
            an: a[0] as f32,
            ae: a[1] as f32,
            ad: a[2] as f32,
            thrust_cmd: t_cmd(t) as f32,
            ..base
        };
        let w = est.update(&frame);
        if k >= 10 {
            worst_h = worst_h
                .max((f64::from(w.n) - u[0]).abs())
                .max((f64::from(w.e) - u[1]).abs());
            worst_d = worst_d.max((f64::from(w.d) - u[2]).abs());
            let zoh_thrust = 4.0 * P.k_thrust * w_zoh * w_zoh;
            worst_zoh = worst_zoh.max(vertical_error_for_thrust_error(
                thrust - zoh_thrust,
                v[2] - u[2],
            ));
        }
    }
    println!(
        "varying thrust: worst error horizontal {worst_h:.2e}, vertical {worst_d:.2e} m/s; \
         zero-order hold would give about {worst_zoh:.2e} m/s vertically"
    );
    // Linear interpolation of a 0.5 N, 0.5 Hz swing misses by up to A w^2 dt^2 / 8 = 6e-3 N.
    assert!(worst_h < 3e-3 && worst_d < 1.5e-2, "{worst_h} {worst_d}");
    assert!(
        worst_zoh > 5.0 * worst_d,
        "interpolation must beat a zero-order hold clearly"
    );
}

#[test]
fn skipped_samples_and_nonfinite_frames_keep_the_state() {
    let frame = steady_frame([1.0, 0.0, -2.0], [0.0; 3], [-3.0, 2.0, 0.0]);
    let mut est = DragInversion::new(&PhysicsParams::default());
    let w0 = est.update(&frame);
    let t0 = est.thrust();
    let mut bad = frame;
    bad.an = f32::NAN;
    assert!(est.update(&bad).n.is_nan());
    assert_eq!(est.thrust(), t0);
    // Two sample intervals later, the same steady command gives the same wind.
    let w1 = est.update(&frame);
    assert!((w1.n - w0.n).abs() < 1e-5 && (w1.d - w0.d).abs() < 1e-5);
    // With a yaw of 90 deg, the same tilt means a wind from the east instead of the north.
    let mut tilt = steady_frame([0.0; 3], [0.0; 3], [-5.0, 0.0, 0.0]);
    tilt.dn = 0.0;
    let mut est = DragInversion::new(&PhysicsParams::default());
    let w = est.update_with_yaw(&tilt, std::f32::consts::FRAC_PI_2);
    assert!((w.e + 5.0).abs() < 1e-3 && w.n.abs() < 1e-3, "{w:?}");
}

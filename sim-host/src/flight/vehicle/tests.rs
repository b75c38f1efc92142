use super::*;
use crate::ned::{Euler321, PositionNed};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn rotation_is_orthonormal_and_matches_paper_layout() {
    let r = Euler321::new(0.3, -0.2, 1.1).rotation_ned_from_body();
    let r = r.matrix();
    for i in 0..3 {
        for j in 0..3 {
            let dot: f64 = (0..3).map(|k| r[(k, i)] * r[(k, j)]).sum();
            assert!(close(dot, if i == j { 1.0 } else { 0.0 }, 1e-12));
        }
    }
    // Pure yaw of 90 deg turns body forward (x) to east.
    let r = Euler321::new(0.0, 0.0, core::f64::consts::FRAC_PI_2).rotation_ned_from_body();
    assert!(close(r[(1, 0)], 1.0, 1e-12));
}

#[test]
fn hover_trim_is_an_equilibrium() {
    let m = VehicleModel::paper();
    let s = VehicleState::hover_at(&m, PositionNed::new(0.0, 0.0, -10.0));
    let d = m.derivative(&s, &s.rotor, WindNed::default());
    for x in d.vel.iter().chain(&d.rate).chain(&d.euler).chain(&d.rotor) {
        assert!(x.abs() < 1e-12, "{d:?}");
    }
    // DESIGN.md reference: sqrt(2.59 * 9.81 / 4.4e-5) = 760 rad/s.
    assert!(close(s.rotor[0], 759.9, 0.5));
}

#[test]
fn gravity_is_down_and_thrust_is_up_in_ned() {
    let m = VehicleModel::paper();
    let mut s = VehicleState::hover_at(&m, PositionNed::zeros());
    s.rotor = [0.0; 4];
    let d = m.derivative(&s, &s.rotor, WindNed::default());
    assert!(
        close(d.vel[2], 9.81, 1e-12),
        "free fall accelerates down: {:?}",
        d.vel
    );
    s.rotor = [1.1 * m.airframe.hover_omega(); 4];
    let d = m.derivative(&s, &s.rotor, WindNed::default());
    assert!(
        d.vel[2] < 0.0,
        "extra thrust accelerates up (negative down): {:?}",
        d.vel
    );
}

#[test]
fn nose_down_accelerates_north_right_roll_accelerates_east() {
    let m = VehicleModel::paper();
    let mut s = VehicleState::hover_at(&m, PositionNed::zeros());
    s.euler = Euler321::new(0.0, -0.1, 0.0);
    let d = m.derivative(&s, &s.rotor, WindNed::default());
    assert!(d.vel[0] > 0.5 && d.vel[1].abs() < 1e-12, "{:?}", d.vel);
    s.euler = Euler321::new(0.1, 0.0, 0.0);
    let d = m.derivative(&s, &s.rotor, WindNed::default());
    assert!(d.vel[1] > 0.5 && d.vel[0].abs() < 1e-12, "{:?}", d.vel);
}

#[test]
fn drag_pushes_along_the_wind() {
    let m = VehicleModel::paper();
    let s = VehicleState::hover_at(&m, PositionNed::zeros());
    // A 5 m/s wind toward north on a vehicle at rest: force 0.5 rho Cd_xy 25 north.
    let d = m.derivative(&s, &s.rotor, WindNed::new(5.0, 0.0, 0.0));
    let expected = 0.5 * 1.225 * 0.072 * 25.0 / 2.59;
    assert!(close(d.vel[0], expected, 1e-12), "{:?}", d.vel);
    // An updraft (U_D < 0) pushes the vehicle up with Cd_z.
    let d = m.derivative(&s, &s.rotor, WindNed::new(0.0, 0.0, -2.0));
    let expected = -0.5 * 1.225 * 0.10 * 4.0 / 2.59;
    assert!(close(d.vel[2], expected, 1e-12), "{:?}", d.vel);
}

#[test]
fn allocation_matches_printed_torques_and_inverts() {
    let m = VehicleModel::paper();
    let f = [1.0, 2.0, 3.0, 4.5];
    let [t, tx, ty, tz] = m.allocation.wrench(&f);
    let l = 0.25;
    assert!(close(t, 10.5, 1e-12));
    assert!(close(tx, l * (f[3] - f[1]), 1e-12));
    assert!(close(ty, l * (f[0] - f[2]), 1e-12));
    assert!(close(tz, 0.055 * (f[0] - f[1] + f[2] - f[3]), 1e-12));
    let back = m.allocation.rotor_thrusts(&[t, tx, ty, tz]);
    for i in 0..4 {
        assert!(close(back[i], f[i], 1e-12));
    }
    // Negative rotor forces are clipped.
    let clipped = m.allocation.rotor_thrusts(&[0.0, 1.0, 0.0, 0.0]);
    assert!(clipped.iter().all(|&x| x >= 0.0) && clipped[3] > 0.0 && clipped[1] == 0.0);
}

#[test]
fn positive_roll_torque_rolls_right() {
    let m = VehicleModel::paper();
    let mut s = VehicleState::hover_at(&m, PositionNed::zeros());
    // More thrust on rotor 4 (left) than rotor 2 (right): right wing down, positive p.
    s.rotor[3] *= 1.05;
    s.rotor[1] /= 1.05;
    let d = m.derivative(&s, &s.rotor, WindNed::default());
    assert!(d.rate[0] > 0.0 && d.euler[0] == 0.0);
}

#[test]
fn motor_lag_first_order() {
    let m = VehicleModel::paper();
    let s = VehicleState {
        rotor: [0.0; 4],
        ..VehicleState::default()
    };
    let cmd = [1000.0; 4];
    let mut x = s;
    let calm = StepWind {
        at_start: WindNed::default(),
        sampling: WindSampling::PerStep,
        field: |_: &PositionNed, _| WindNed::default(),
    };
    for _ in 0..50 {
        x = rk4_step(&m, &x, &cmd, 0.0, 0.002, &calm);
    }
    // After one time constant (0.1 s) the rotor reaches 1 - 1/e of the command.
    let expected = 1000.0 * (1.0 - (-1.0f64).exp());
    assert!(close(x.rotor[0], expected, 1e-6), "{}", x.rotor[0]);
}

#[test]
fn bad_airframes_are_refused_by_name() {
    let mut a = AirframeParams::PAPER;
    a.inertia[1] = -1.0;
    let e = VehicleModel::new(a).unwrap_err().to_string();
    assert!(e.contains("inertia[1]"), "{e}");
    let mut a = AirframeParams::PAPER;
    a.omega_max = 500.0;
    assert!(matches!(
        VehicleModel::new(a),
        Err(VehicleError::CannotHover { .. })
    ));
    let mut a = AirframeParams::PAPER;
    a.spin = [1.0, 1.0, 1.0, 1.0];
    assert!(matches!(
        VehicleModel::new(a),
        Err(VehicleError::SingularAllocation { .. })
    ));
}

use super::*;
use crate::flight::vehicle::VehicleModel;
use crate::ned::PositionNed;

fn setup() -> (VehicleModel, Controller) {
    let m = VehicleModel::paper();
    let c = Controller::new(ControllerParams::PAPER, m.airframe.gravity).unwrap();
    (m, c)
}

#[test]
fn lateral_limit_is_095_g_tan35() {
    let (_, c) = setup();
    let expected = 0.95 * 9.81 * 35f64.to_radians().tan();
    assert!((c.lateral_accel_limit() - expected).abs() < 1e-12);
    assert!((expected - 6.5256).abs() < 1e-3);
}

#[test]
fn on_reference_in_hover_commands_hover() {
    let (m, c) = setup();
    let s = VehicleState::hover_at(&m, PositionNed::new(3.0, -2.0, -50.0));
    let r = PositionNed::new(3.0, -2.0, -50.0);
    let out = c.update(&m, &mut ControllerState::default(), &s, &r, 0.002);
    assert!((out.thrust_cmd - 2.59 * 9.81).abs() < 1e-12);
    for w in out.rotor_cmd {
        assert!((w - m.airframe.hover_omega()).abs() < 1e-9);
    }
}

#[test]
fn reference_north_pitches_nose_down_east_rolls_right_up_adds_thrust() {
    let (m, c) = setup();
    let s = VehicleState::hover_at(&m, PositionNed::zeros());
    let north = c.update(
        &m,
        &mut ControllerState::default(),
        &s,
        &PositionNed::new(1.0, 0.0, 0.0),
        0.002,
    );
    assert!(
        north.attitude_des.pitch < 0.0 && north.attitude_des.roll.abs() < 1e-12,
        "{north:?}"
    );
    assert!(north.torque_cmd[1] < 0.0, "nose-down torque: {north:?}");
    let east = c.update(
        &m,
        &mut ControllerState::default(),
        &s,
        &PositionNed::new(0.0, 1.0, 0.0),
        0.002,
    );
    assert!(
        east.attitude_des.roll > 0.0 && east.torque_cmd[0] > 0.0,
        "{east:?}"
    );
    // A reference 1 m higher (d_ref = -1) asks for more thrust and an upward acceleration.
    let up = c.update(
        &m,
        &mut ControllerState::default(),
        &s,
        &PositionNed::new(0.0, 0.0, -1.0),
        0.002,
    );
    assert!(
        up.thrust_cmd > 2.59 * 9.81 && up.accel_cmd[2] < 0.0,
        "{up:?}"
    );
}

#[test]
fn limits_saturate_and_back_calculate() {
    let (m, c) = setup();
    let s = VehicleState::hover_at(&m, PositionNed::zeros());
    let mut mem = ControllerState::default();
    let out = c.update(
        &m,
        &mut mem,
        &s,
        &PositionNed::new(100.0, 0.0, -100.0),
        0.002,
    );
    let a = out.accel_cmd;
    assert!((a[0].hypot(a[1]) - c.lateral_accel_limit()).abs() < 1e-12);
    assert!((a[2] + 5.0).abs() < 1e-12, "vertical limit 5 m/s^2: {a:?}");
    // Back-calculation pulled the integrators below the plain integral e dt.
    assert!(mem.int_xy[0] < 100.0 * 0.002 && mem.int_h < 100.0 * 0.002);
    for (t, max) in out
        .torque_cmd
        .iter()
        .zip(ControllerParams::PAPER.torque_max.iter())
    {
        assert!(t.abs() <= *max);
    }
}

#[test]
fn wrap_pi_range() {
    use core::f64::consts::PI;
    assert_eq!(wrap_pi(0.5), 0.5);
    assert!((wrap_pi(3.0 * PI) - PI).abs() < 1e-12);
    assert!((wrap_pi(-3.5 * PI) - 0.5 * PI).abs() < 1e-12);
    assert!(wrap_pi(-PI) > 0.0);
}

#[test]
fn invalid_gains_named() {
    let mut p = ControllerParams::PAPER;
    p.kd_att[2] = f64::NAN;
    let e = Controller::new(p, 9.81).unwrap_err().to_string();
    assert!(e.contains("kd_att[2]"), "{e}");
}

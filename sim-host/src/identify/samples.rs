//! The log samples the identification fits: accelerations, velocities, the body thrust axis
//! and the thrust command per row, split into contiguous segments, and the motor lag that
//! turns the command into thrust (the drag inversion's model, in f64).

use crate::eval::replay::is_gap;
use crate::formats::flight_log::FlightLogRow;
use estimator_core::AirframeParams;

/// Samples after a segment's start that the motor lag needs to forget its initial state.
pub const SETTLE_SAMPLES: usize = 5;

/// One log row as the fit uses it (NED, SI units).
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub t: f64,
    pub acc: [f64; 3],
    pub vel: [f64; 3],
    /// Height above the log's origin (`-d`), m.
    pub height: f64,
    /// Body z axis in NED (thrust acts along `-zb`).
    pub zb: [f64; 3],
    /// Logged collective thrust command, N.
    pub thrust_cmd: f64,
    /// Rows since the start of its contiguous segment.
    pub since_start: usize,
}

impl Sample {
    /// Horizontal ground speed, m/s.
    pub fn ground_speed(&self) -> f64 {
        self.vel[0].hypot(self.vel[1])
    }
}

/// The samples of `rows` (one vehicle, time order); a step other than `period` starts a new
/// segment.
pub fn samples(rows: &[FlightLogRow], period: f64) -> Vec<Sample> {
    let mut out: Vec<Sample> = Vec::with_capacity(rows.len());
    for r in rows {
        let since_start = match out.last() {
            Some(p) if !is_gap(p.t, r.t, period) => p.since_start + 1,
            _ => 0,
        };
        let (sr, cr) = r.euler.roll.sin_cos();
        let (sp, cp) = r.euler.pitch.sin_cos();
        let (sy, cy) = r.euler.yaw.sin_cos();
        out.push(Sample {
            t: r.t,
            acc: [r.acc[0], r.acc[1], r.acc[2]],
            vel: [r.vel[0], r.vel[1], r.vel[2]],
            height: -r.pos[2],
            zb: [cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr],
            thrust_cmd: r.thrust_cmd,
            since_start,
        });
    }
    out
}

/// Collective thrust after the motor lag `tau` for every sample, N: the rotor-speed command
/// `sqrt(T_cmd / (4 k_T))` (clamped to the motor limits), linear between samples, through
/// the exact first-order lag over one period, `T = 4 k_T w^2`; each segment starts settled.
pub fn lagged_thrust(
    samples: &[Sample],
    airframe: &AirframeParams,
    tau: f64,
    period: f64,
) -> Vec<f64> {
    let kt = airframe.k_thrust;
    let command = |t: f64| {
        (t.max(0.0) / (4.0 * kt))
            .sqrt()
            .max(airframe.omega_min)
            .min(airframe.omega_max)
    };
    let decay = (-period / tau).exp();
    let (mut omega, mut u0) = (0.0, 0.0);
    samples
        .iter()
        .map(|s| {
            let u1 = command(s.thrust_cmd);
            if s.since_start == 0 {
                omega = u1;
            } else {
                let lag = tau * (u1 - u0) / period;
                omega = (u1 - lag) + ((omega - u0) + lag) * decay;
            }
            u0 = u1;
            4.0 * kt * omega * omega
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A step in the command reaches 1 - exp(-t / tau) of the rotor-speed step.
    #[test]
    fn the_lag_follows_a_step_as_a_first_order_system() {
        let a = AirframeParams::PAPER;
        let s = |k: usize, t_cmd: f64| Sample {
            t: k as f64 * 0.1,
            acc: [0.0; 3],
            vel: [0.0; 3],
            height: 0.0,
            zb: [0.0, 0.0, 1.0],
            thrust_cmd: t_cmd,
            since_start: k,
        };
        let (lo, hi) = (20.0, 30.0);
        let mut v = vec![s(0, lo), s(1, lo)];
        v.extend((2..12).map(|k| s(k, hi)));
        let t = lagged_thrust(&v, &a, 0.2, 0.1);
        let w = |f: f64| (f / (4.0 * a.k_thrust)).sqrt();
        assert!((t[1] - lo).abs() < 1e-9);
        // The command ramps from lo to hi over the first period, then holds: after it, the
        // ramp response; later, the step response shifted by half a period.
        for (k, &tk) in t.iter().enumerate().skip(3) {
            let elapsed = (k - 1) as f64 * 0.1;
            let ramp = 0.2 * (1.0 - (-0.1f64 / 0.2).exp()) / 0.1;
            let expected = w(hi) - (w(hi) - w(lo)) * ramp * (-(elapsed - 0.1) / 0.2).exp();
            let omega = (tk / (4.0 * a.k_thrust)).sqrt();
            assert!(
                (omega - expected).abs() < 1e-6,
                "{k}: {omega} vs {expected}"
            );
        }
    }
}

//! The flight-log CSV of DESIGN.md: one row per vehicle per 10 Hz sample, NED throughout.
//!
//! Header: `t,uas,n,e,d,vn,ve,vd,an,ae,ad,thrust_cmd,roll,pitch,yaw,n_ref,e_ref,d_ref,wind_n,wind_e,wind_d`
//! (s, index, m, m/s, m/s^2 as dv/dt, N, rad, m, m/s; `d` is negative in flight). Numbers are
//! written with Rust's shortest round-trip formatting (`{}` for f64): reading a log back gives
//! the simulator's exact `f64` values, and the bytes depend only on the values. Real flights
//! converted to this schema (PX4's local position and attitude are already NED) read the same
//! way; their extra columns are ignored, and columns are found by name in any order.

mod read;

pub use read::{FlightLog, FlightLogError};

use crate::formats::csv::{CsvRow, RowWriter};
use crate::ned::{AccelNed, Euler321, PositionNed, VelocityNed, components_mut};
use estimator_core::{FeatureFrame, WindNed};

/// Features of [`FeatureFrame::NAMES`] that are logged as they are, in model order: all but
/// the last two (`dn`, `de`), which the log carries as position and reference instead.
const LOGGED_FEATURES: usize = FeatureFrame::NAMES.len() - 2;

/// Columns before the logged features.
const HEAD: [&str; 5] = ["t", "uas", "n", "e", "d"];

/// Columns after the logged features.
const TAIL: [&str; 7] = [
    "yaw", "n_ref", "e_ref", "d_ref", "wind_n", "wind_e", "wind_d",
];

/// Number of columns.
pub const N_COLUMNS: usize = HEAD.len() + LOGGED_FEATURES + TAIL.len();

/// Column names, in file order: the features' own names from [`FeatureFrame::NAMES`], between
/// time, vehicle and position and yaw, reference and true wind.
pub const COLUMNS: [&str; N_COLUMNS] = columns();

const fn columns() -> [&'static str; N_COLUMNS] {
    let mut out = [""; N_COLUMNS];
    let mut i = 0;
    while i < N_COLUMNS {
        out[i] = if i < HEAD.len() {
            HEAD[i]
        } else if i < HEAD.len() + LOGGED_FEATURES {
            FeatureFrame::NAMES[i - HEAD.len()]
        } else {
            TAIL[i - HEAD.len() - LOGGED_FEATURES]
        };
        i += 1;
    }
    out
}

/// One row: what one vehicle's flight controller reports at one sample instant, plus its
/// reference and the true wind at it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlightLogRow {
    /// Time since mission start, s.
    pub t: f64,
    /// Vehicle index in the formation.
    pub uas: u32,
    /// Position (n, e, d), m.
    pub pos: PositionNed,
    /// Velocity (vn, ve, vd), m/s.
    pub vel: VelocityNed,
    /// Acceleration dv/dt (an, ae, ad), m/s^2.
    pub acc: AccelNed,
    /// Commanded collective thrust T_cmd, N.
    pub thrust_cmd: f64,
    /// Roll, pitch, yaw, rad.
    pub euler: Euler321,
    /// Position reference (n_ref, e_ref, d_ref), m.
    pub pos_ref: PositionNed,
    /// True wind at the vehicle (U_N, U_E, U_D), m/s.
    pub wind: WindNed<f64>,
}

impl FlightLogRow {
    /// The numeric columns after `uas`, in file order.
    pub fn values(&self) -> [f64; N_COLUMNS - 2] {
        let mut row = *self;
        row.values_mut().map(|v| *v)
    }

    /// The numeric columns after `uas`, in file order, for the reader to fill: the one place
    /// that pairs a column with a field.
    pub(crate) fn values_mut(&mut self) -> [&mut f64; N_COLUMNS - 2] {
        let [n, e, d] = components_mut(&mut self.pos);
        let [vn, ve, vd] = components_mut(&mut self.vel);
        let [an, ae, ad] = components_mut(&mut self.acc);
        let Euler321 { roll, pitch, yaw } = &mut self.euler;
        let [nr, er, dr] = components_mut(&mut self.pos_ref);
        let w = &mut self.wind;
        [
            n,
            e,
            d,
            vn,
            ve,
            vd,
            an,
            ae,
            ad,
            &mut self.thrust_cmd,
            roll,
            pitch,
            yaw,
            nr,
            er,
            dr,
            &mut w.n,
            &mut w.e,
            &mut w.d,
        ]
    }

    /// The paper's 11 features of this sample (dX = n - n_ref, dY = e - e_ref), in the one
    /// frame type of the workspace.
    pub fn features(&self) -> FeatureFrame {
        FeatureFrame {
            vn: self.vel.x as f32,
            ve: self.vel.y as f32,
            vd: self.vel.z as f32,
            an: self.acc.x as f32,
            ae: self.acc.y as f32,
            ad: self.acc.z as f32,
            thrust_cmd: self.thrust_cmd as f32,
            roll: self.euler.roll as f32,
            pitch: self.euler.pitch as f32,
            dn: (self.pos.x - self.pos_ref.x) as f32,
            de: (self.pos.y - self.pos_ref.y) as f32,
        }
    }

    /// True when every value is finite.
    pub fn is_finite(&self) -> bool {
        self.t.is_finite() && self.values().iter().all(|x| x.is_finite())
    }
}

/// Streams rows as CSV text into `W`, header first.
pub type FlightLogWriter<W> = RowWriter<W, FlightLogRow>;

impl CsvRow for FlightLogRow {
    const COLUMNS: &'static [&'static str] = &COLUMNS;

    fn write_fields(&self, line: &mut String) {
        use std::fmt::Write as _;
        // Formatting into a String cannot fail.
        let _ = write!(line, "{},{}", self.t, self.uas);
        for v in self.values() {
            let _ = write!(line, ",{v}");
        }
    }
}

#[cfg(test)]
mod tests;

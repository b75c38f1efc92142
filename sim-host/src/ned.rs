//! Where the vehicle's NED frame meets the atmosphere's height axis, and the host's vector
//! vocabulary: the one place that writes `height = -down` (and back), the 3-2-1 Euler
//! convention and the aliases that say which frame a vector lives in.
//!
//! Vectors in the host: a wind is a [`WindNed<f64>`] wherever it is stored or passed (the
//! type the core uses); every other three-axis quantity is an nalgebra [`Vector3<f64>`] under
//! an alias naming its frame ([`PositionNed`], [`VelocityNed`], [`AccelNed`] in NED,
//! [`BodyRates`], [`TorqueBody`] in the body frame); an attitude is an [`Euler321`], and the
//! rotation it stands for a [`Rotation3`]. Algebra on a wind goes through [`wind_vector`] and
//! [`wind_of`].

use estimator_core::WindNed;
use nalgebra::{Matrix3, Rotation3, SVector, Vector3};

/// Position (north, east, down), m. Height above ground is [`height_of_down`]`(pos.z)`.
pub type PositionNed = Vector3<f64>;
/// Velocity (north, east, down), m/s.
pub type VelocityNed = Vector3<f64>;
/// Acceleration (north, east, down), m/s^2.
pub type AccelNed = Vector3<f64>;
/// Body angular rates (p, q, r) in the forward-right-down body frame, rad/s.
pub type BodyRates = Vector3<f64>;
/// Body torque (tau_x, tau_y, tau_z) in the forward-right-down body frame, N m.
pub type TorqueBody = Vector3<f64>;

/// An attitude as the aerospace 3-2-1 Euler angles in NED, rad: yaw psi about down, then
/// pitch theta about the new east, then roll phi about the body forward axis. Every log and
/// the paper's R_zyx use this sequence; [`Euler321::rotation_ned_from_body`] writes it once.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Euler321 {
    /// Roll phi, rad.
    pub roll: f64,
    /// Pitch theta, rad (nose up positive).
    pub pitch: f64,
    /// Yaw psi, rad (from north towards east).
    pub yaw: f64,
}

impl Euler321 {
    /// Builds an attitude from roll, pitch and yaw, rad.
    #[inline]
    pub const fn new(roll: f64, pitch: f64, yaw: f64) -> Self {
        Self { roll, pitch, yaw }
    }

    /// The angles as a vector (roll, pitch, yaw), for the integrator's algebra.
    #[inline]
    pub fn to_vector(self) -> Vector3<f64> {
        Vector3::new(self.roll, self.pitch, self.yaw)
    }

    /// The attitude whose (roll, pitch, yaw) are `v`'s components.
    #[inline]
    pub fn from_vector(v: Vector3<f64>) -> Self {
        Self::new(v.x, v.y, v.z)
    }

    /// True when every angle is finite.
    pub fn is_finite(&self) -> bool {
        self.roll.is_finite() && self.pitch.is_finite() && self.yaw.is_finite()
    }

    /// The attitude of a body-to-NED unit quaternion (w, x, y, z), as PX4 logs it.
    pub fn from_quaternion(q: [f64; 4]) -> Self {
        let [w, x, y, z] = q;
        let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
        let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
        let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
        Self::new(roll, pitch, yaw)
    }

    /// The sines and cosines of the three angles, which the rotation and the Euler-angle
    /// kinematics share.
    #[inline]
    pub fn trig(&self) -> EulerTrig {
        let (sf, cf) = libm::sincos(self.roll);
        let (st, ct) = libm::sincos(self.pitch);
        let (sp, cp) = libm::sincos(self.yaw);
        EulerTrig {
            sf,
            cf,
            st,
            ct,
            sp,
            cp,
        }
    }

    /// The paper's rotation R_zyx(phi, theta, psi), body (forward-right-down) to NED, exactly
    /// as printed.
    #[inline]
    pub fn rotation_ned_from_body(&self) -> Rotation3<f64> {
        self.trig().rotation_ned_from_body()
    }
}

/// sin and cos of roll (`sf`, `cf`), pitch (`st`, `ct`) and yaw (`sp`, `cp`) of an [`Euler321`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(missing_docs)]
pub struct EulerTrig {
    pub sf: f64,
    pub cf: f64,
    pub st: f64,
    pub ct: f64,
    pub sp: f64,
    pub cp: f64,
}

impl EulerTrig {
    /// The body z axis (thrust axis, `-z_b` is up) in NED: the third column of R_zyx.
    #[inline]
    pub fn body_z_ned(&self) -> Vector3<f64> {
        let t = self;
        Vector3::new(
            t.cp * t.st * t.cf + t.sp * t.sf,
            t.sp * t.st * t.cf - t.cp * t.sf,
            t.ct * t.cf,
        )
    }

    /// R_zyx(phi, theta, psi), body to NED, as the paper prints it.
    #[inline]
    pub fn rotation_ned_from_body(&self) -> Rotation3<f64> {
        let t = self;
        let x = Vector3::new(t.ct * t.cp, t.sp * t.ct, -t.st);
        let y = Vector3::new(
            t.cp * t.st * t.sf - t.sp * t.cf,
            t.sp * t.st * t.sf + t.cp * t.cf,
            t.ct * t.sf,
        );
        Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, self.body_z_ned()]))
    }
}

/// The three components of `v` as separate mutable places (x, y, z), for code that pairs
/// each with a name (a file column).
#[inline]
pub fn components_mut(v: &mut Vector3<f64>) -> [&mut f64; 3] {
    let [[x, y, z]] = &mut v.data.0;
    [x, y, z]
}

/// Height above ground (positive up) of a NED down coordinate, m.
#[inline]
pub const fn height_of_down(down: f64) -> f64 {
    -down
}

/// NED down coordinate of a height above ground, m.
#[inline]
pub const fn down_of_height(height: f64) -> f64 {
    -height
}

/// A wind as an nalgebra vector (N, E, D), for algebra.
#[inline]
pub fn wind_vector(w: WindNed<f64>) -> Vector3<f64> {
    Vector3::new(w.n, w.e, w.d)
}

/// An nalgebra vector (N, E, D) as a wind.
#[inline]
pub fn wind_of(v: Vector3<f64>) -> WindNed<f64> {
    WindNed::new(v.x, v.y, v.z)
}

/// Horizontal wind speed sqrt(U_N^2 + U_E^2), m/s.
#[inline]
pub fn horizontal_speed(w: WindNed<f64>) -> f64 {
    w.n.hypot(w.e)
}

/// Meteorological direction the horizontal wind blows from, degrees clockwise from north in
/// [0, 360).
#[inline]
pub fn direction_from_deg(w: WindNed<f64>) -> f64 {
    (-w.e).atan2(-w.n).to_degrees().rem_euclid(360.0)
}

/// Component-wise mean of `winds` (zero when empty).
pub fn mean_wind(winds: &[WindNed<f64>]) -> WindNed<f64> {
    let n = winds.len().max(1) as f64;
    let sum = |c: fn(&WindNed<f64>) -> f64| winds.iter().map(c).sum::<f64>() / n;
    WindNed::new(sum(|w| w.n), sum(|w| w.e), sum(|w| w.d))
}

/// Serde for a per-component score held as a [`WindNed<f64>`] (an RMSE, a relative error per
/// wind component) as a plain `[n, e, d]` array, the shape report files have always had; used
/// as `#[serde(with = "sim_host::ned::ned_array")]`.
pub mod ned_array {
    use super::WindNed;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// Writes `[n, e, d]`.
    pub fn serialize<S: Serializer>(w: &WindNed<f64>, s: S) -> Result<S::Ok, S::Error> {
        w.to_array().serialize(s)
    }

    /// Reads `[n, e, d]`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<WindNed<f64>, D::Error> {
        <[f64; 3]>::deserialize(d).map(WindNed::from_array)
    }
}

/// Serde for a per-axis vector of a config table as a plain array (`kp_att = [1.3, 1.3, 1.2]`),
/// used as `#[serde(with = "crate::ned::axes")]`. Written here rather than through
/// nalgebra's serde feature, which would also switch on num-complex's and so rebuild every
/// crate above it (burn included).
pub mod axes {
    use super::SVector;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// Writes the components as an array.
    pub fn serialize<S: Serializer, const N: usize>(
        v: &SVector<f64, N>,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        v.as_slice().serialize(s)
    }

    /// Reads an array of exactly `N` numbers.
    pub fn deserialize<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<SVector<f64, N>, D::Error> {
        let values = Vec::<f64>::deserialize(d)?;
        let got = values.len();
        <[f64; N]>::try_from(values)
            .map(SVector::from)
            .map_err(|_| {
                serde::de::Error::invalid_length(got, &format!("an array of {N} numbers").as_str())
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_321_is_one_convention_for_matrix_and_quaternion() {
        let e = Euler321::new(0.3, -0.2, 1.1);
        let r = e.rotation_ned_from_body();
        // Orthonormal, and its third column is the thrust axis the dynamics use.
        assert!((r.matrix() * r.matrix().transpose() - Matrix3::identity()).norm() < 1e-12);
        assert_eq!(r.matrix().column(2).into_owned(), e.trig().body_z_ned());
        // Pure yaw of 90 deg turns body forward to east.
        let yaw = Euler321::new(0.0, 0.0, core::f64::consts::FRAC_PI_2).rotation_ned_from_body();
        assert!((yaw * Vector3::x() - Vector3::y()).norm() < 1e-12);
        // The quaternion of the same rotation reads back as the same angles.
        let q = nalgebra::UnitQuaternion::from_rotation_matrix(&r);
        let back = Euler321::from_quaternion([q.w, q.i, q.j, q.k]);
        assert!(
            (back.to_vector() - e.to_vector()).norm() < 1e-12,
            "{back:?}"
        );
    }

    #[derive(serde::Serialize, serde::Deserialize, Debug, PartialEq)]
    struct Gains {
        #[serde(with = "axes")]
        k: Vector3<f64>,
        #[serde(with = "ned_array")]
        rmse: WindNed<f64>,
    }

    #[test]
    fn vectors_and_scores_are_plain_arrays_in_files() {
        let g = Gains {
            k: Vector3::new(1.3, 1.3, 1.2),
            rmse: WindNed::new(0.1, 0.2, 0.3),
        };
        let text = serde_json::to_string(&g).unwrap();
        assert_eq!(text, r#"{"k":[1.3,1.3,1.2],"rmse":[0.1,0.2,0.3]}"#);
        assert_eq!(serde_json::from_str::<Gains>(&text).unwrap(), g);
        let short = r#"{"k":[1.3,1.3],"rmse":[0.1,0.2,0.3]}"#;
        let e = serde_json::from_str::<Gains>(short)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("invalid length 2") && e.contains("3 numbers"),
            "{e}"
        );
    }

    #[test]
    fn flight_is_negative_down() {
        assert_eq!(height_of_down(-350.0), 350.0);
        assert_eq!(down_of_height(height_of_down(-1.25)), -1.25);
    }
}

//! Seed derivation: every random stream in the simulator comes from one user seed.
//!
//! Streams are separated by a label so that, for example, the turbulence of realization 3 and
//! the sensor noise of vehicle 2 never share random numbers, whatever the thread count.

/// SplitMix64 finaliser: a bijective, well-mixing map of 64-bit values.
const fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Derives an independent seed for the random stream `stream` of the run seeded with `seed`.
pub const fn derive(seed: u64, stream: u64) -> u64 {
    mix64(
        mix64(seed ^ 0x9e37_79b9_7f4a_7c15)
            .wrapping_add(mix64(stream.wrapping_add(0x5851_f42d_4c95_7f2d))),
    )
}

/// Stream labels used across the crate, one per kind of randomness.
pub mod stream {
    /// Drawing the wind-regime parameters (U_ref, shear, veer, gust, intensity, direction).
    pub const WIND_PARAMS: u64 = 1;
    /// The turbulence field's random Fourier amplitudes.
    pub const TURBULENCE: u64 = 2;
    /// Sensor noise; vehicle `i` uses `SENSOR_NOISE + i`.
    pub const SENSOR_NOISE: u64 = 1 << 32;
    /// A dataset's randomised airframe (`dataset::randomise`).
    pub const AIRFRAME: u64 = 3;
}

/// Uniform draw in [lo, hi) from the top 53 bits: stable across crate versions, unlike
/// library range samplers whose algorithms may change.
pub fn uniform(rng: &mut rand_xoshiro::Xoshiro256PlusPlus, (lo, hi): (f64, f64)) -> f64 {
    use rand::Rng;
    let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
    lo + (hi - lo) * u
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_and_are_stable() {
        assert_ne!(derive(7, 1), derive(7, 2));
        assert_ne!(derive(7, 1), derive(8, 1));
        assert_eq!(derive(7, 1), derive(7, 1));
    }
}

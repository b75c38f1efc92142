//! The C interface of estimator-core for flight stacks that are not Rust (PX4, ArduPilot):
//! `extern "C"` entry points over caller-provided storage; `staticlib/` builds them into
//! `libwindswarm_estimator.a`, and cbindgen generates `windswarm_estimator.h` from this file.
//!
//! No panic can cross this boundary: nothing here or in the core panics (clippy denies
//! `unwrap`, `expect`, `panic` and unchecked indexing), so nothing is caught. Every entry
//! point checks its pointers and returns a `WS_ERR_*` code instead.
//!
//! The estimator is sized for [`estimator_core::Arch::DEFAULT`]'s capacities (window and scratch live
//! inside the caller's storage; nothing is allocated). It borrows the weight blob: the bytes
//! must stay valid and unchanged while the estimator is used, as flash does.

#![no_std]

use estimator_core::{
    Activation, AirframeParams, Blob, BlobError, DefaultEstimator, EstimatorError, EstimatorParams,
    FeatureFrame, PhysicsParams, Source, Status, WindNed,
};

/// Version of this interface; bumped on any incompatible change of a type or entry point
/// (2: blobs of format 3, which record their airframe; `ws_estimator_init_airframe`. 3: blobs
/// of format 4, the weights in blocks of four rows; older blobs give `WS_ERR_BLOB`, and
/// `sim-host upgrade-blob` converts them).
pub const WS_ABI_VERSION: u32 = 3;

/// Bytes of storage that always hold a [`WsEstimator`] on 32- and 64-bit targets (checked at
/// compile time; [`ws_estimator_size`] gives the exact size of this build).
pub const WS_ESTIMATOR_STORAGE_SIZE: usize = 12288;
/// Alignment that always suffices for a [`WsEstimator`] ([`ws_estimator_align`] is exact).
pub const WS_ESTIMATOR_STORAGE_ALIGN: usize = 8;

const _: () = assert!(core::mem::size_of::<WsEstimator>() <= WS_ESTIMATOR_STORAGE_SIZE);
const _: () = assert!(core::mem::align_of::<WsEstimator>() <= WS_ESTIMATOR_STORAGE_ALIGN);
const _: () = assert!(WS_STATUS_WARMING_UP == Status::WARMING_UP.bits() as u32);
const _: () = assert!(WS_STATUS_INPUT_NOT_FINITE == Status::INPUT_NOT_FINITE.bits() as u32);
const _: () = assert!(WS_STATUS_OUTPUT_NOT_FINITE == Status::OUTPUT_NOT_FINITE.bits() as u32);
const _: () = assert!(WS_STATUS_FALLBACK_USED == Status::FALLBACK_USED.bits() as u32);
const _: () = assert!(WS_STATUS_HELD == Status::HELD.bits() as u32);
const _: () = assert!(WS_STATUS_LOW_AIRSPEED == Status::LOW_AIRSPEED.bits() as u32);
const _: () = assert!(WS_STATUS_INPUT_OUT_OF_RANGE == Status::INPUT_OUT_OF_RANGE.bits() as u32);
const _: () =
    assert!(WS_STATUS_OUTSIDE_TRAINING_ENVELOPE == Status::OUTSIDE_TRAINING_ENVELOPE.bits() as u32);
const _: () = assert!(WS_STATUS_AIRFRAME_MISMATCH == Status::AIRFRAME_MISMATCH.bits() as u32);

/// Success.
pub const WS_OK: i32 = 0;
/// A required pointer was NULL.
pub const WS_ERR_NULL: i32 = -1;
/// The storage is smaller than [`ws_estimator_size`].
pub const WS_ERR_STORAGE_SIZE: i32 = -2;
/// The storage is not aligned to [`ws_estimator_align`].
pub const WS_ERR_STORAGE_ALIGN: i32 = -3;
/// The blob was refused (magic, version, shapes, names, envelope or CRC).
pub const WS_ERR_BLOB: i32 = -4;
/// The blob is not 4-byte aligned in memory (its weights are read in place as f32).
pub const WS_ERR_BLOB_ALIGN: i32 = -5;
/// The blob's model needs a larger window or scratch than the default architecture's.
pub const WS_ERR_CAPACITY: i32 = -6;
/// The handle was not set up by a successful [`ws_estimator_init`].
pub const WS_ERR_NOT_INITIALISED: i32 = -7;
/// The activation is neither [`WS_ACTIVATION_FAST`] nor [`WS_ACTIVATION_LIBM`].
pub const WS_ERR_ACTIVATION: i32 = -8;

/// The estimator parameters were refused: a [`WsAirframe`] value the drag inversion cannot
/// use, or `network_every` 0 (not reachable with the paper's airframe).
pub const WS_ERR_PARAMS: i32 = -9;

/// Gate activations by range reduction and a polynomial (the default).
pub const WS_ACTIVATION_FAST: u32 = 0;
/// Gate activations by `libm::expf` / `libm::tanhf`.
pub const WS_ACTIVATION_LIBM: u32 = 1;

/// Status bits of [`WsEstimate::status`]: the stable bits of [`Status`] (literals, so cbindgen
/// can write them; checked against the core at compile time).
pub const WS_STATUS_WARMING_UP: u32 = 0x01;
/// See [`Status::INPUT_NOT_FINITE`].
pub const WS_STATUS_INPUT_NOT_FINITE: u32 = 0x02;
/// See [`Status::OUTPUT_NOT_FINITE`].
pub const WS_STATUS_OUTPUT_NOT_FINITE: u32 = 0x04;
/// See [`Status::FALLBACK_USED`].
pub const WS_STATUS_FALLBACK_USED: u32 = 0x08;
/// See [`Status::HELD`].
pub const WS_STATUS_HELD: u32 = 0x10;
/// See [`Status::LOW_AIRSPEED`].
pub const WS_STATUS_LOW_AIRSPEED: u32 = 0x20;
/// See [`Status::INPUT_OUT_OF_RANGE`].
pub const WS_STATUS_INPUT_OUT_OF_RANGE: u32 = 0x40;
/// See [`Status::OUTSIDE_TRAINING_ENVELOPE`].
pub const WS_STATUS_OUTSIDE_TRAINING_ENVELOPE: u32 = 0x80;
/// See [`Status::AIRFRAME_MISMATCH`]: the airframe given to [`ws_estimator_init_airframe`]
/// differs from the one the blob was trained for by more than 5 % in some constant.
pub const WS_STATUS_AIRFRAME_MISMATCH: u32 = 0x100;

/// [`WsEstimate::source`]: the Bi-LSTM answered.
pub const WS_SOURCE_NETWORK: u32 = 0;
/// [`WsEstimate::source`]: the drag inversion answered.
pub const WS_SOURCE_PHYSICS: u32 = 1;
/// [`WsEstimate::source`]: nothing could be computed; the last wind is held.
pub const WS_SOURCE_HELD: u32 = 2;

/// Marks storage set up by [`ws_estimator_init`] ("WSES").
const MAGIC: u32 = 0x5345_5357;

/// One 10 Hz frame, the paper's 11 features in its order, NED (see [`FeatureFrame`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WsFrame {
    /// Velocity north, m/s.
    pub vn: f32,
    /// Velocity east, m/s.
    pub ve: f32,
    /// Velocity down, m/s.
    pub vd: f32,
    /// Acceleration north, m/s^2.
    pub an: f32,
    /// Acceleration east, m/s^2.
    pub ae: f32,
    /// Acceleration down, m/s^2.
    pub ad: f32,
    /// Commanded collective thrust, N.
    pub thrust_cmd: f32,
    /// Roll, rad (3-2-1 Euler).
    pub roll: f32,
    /// Pitch, rad (nose down negative).
    pub pitch: f32,
    /// Position error north n - n_ref, m.
    pub dn: f32,
    /// Position error east e - e_ref, m.
    pub de: f32,
}

impl WsFrame {
    fn to_frame(self) -> FeatureFrame {
        FeatureFrame {
            vn: self.vn,
            ve: self.ve,
            vd: self.vd,
            an: self.an,
            ae: self.ae,
            ad: self.ad,
            thrust_cmd: self.thrust_cmd,
            roll: self.roll,
            pitch: self.pitch,
            dn: self.dn,
            de: self.de,
        }
    }
}

/// The vehicle and log rate the estimator inverts: the constants of
/// [`estimator_core::AirframeParams`] the drag inversion reads, and the time between frames.
/// [`ws_airframe_paper`] fills in the paper's quadrotor at 10 Hz.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WsAirframe {
    /// Vehicle mass, kg (paper: 2.59).
    pub mass: f64,
    /// Rotor thrust coefficient k_T in f = k_T w^2, N s^2 / rad^2 (paper: 1.1e-5).
    pub k_thrust: f64,
    /// First-order motor time constant, s (paper: 0.10).
    pub motor_tau: f64,
    /// Lower rotor-speed limit, rad/s (paper: 0).
    pub omega_min: f64,
    /// Upper rotor-speed limit, rad/s (paper: 1200).
    pub omega_max: f64,
    /// Air density, kg/m^3 (paper: 1.225).
    pub air_density: f64,
    /// Horizontal drag coefficient C_d,xy, area folded in, m^2 (paper: 0.072).
    pub cd_xy: f64,
    /// Vertical drag coefficient C_d,z, area folded in, m^2 (paper: 0.10).
    pub cd_z: f64,
    /// Gravitational acceleration, m/s^2 (9.81).
    pub gravity: f64,
    /// Time between frames, s (0.1 at 10 Hz).
    pub sample_period: f32,
}

impl WsAirframe {
    const PAPER: Self = Self::of(&PhysicsParams::DEFAULT);

    const fn of(p: &PhysicsParams) -> Self {
        let a = &p.airframe;
        Self {
            mass: a.mass,
            k_thrust: a.k_thrust,
            motor_tau: a.motor_tau,
            omega_min: a.omega_min,
            omega_max: a.omega_max,
            air_density: a.air_density,
            cd_xy: a.cd_xy,
            cd_z: a.cd_z,
            gravity: a.gravity,
            sample_period: p.sample_period,
        }
    }

    /// The physics parameters: these constants; the ones the inversion does not read
    /// (inertia, arm, spin, moment ratio) and the noise and envelope are the core's defaults.
    fn physics(&self) -> PhysicsParams {
        PhysicsParams {
            airframe: AirframeParams {
                mass: self.mass,
                k_thrust: self.k_thrust,
                motor_tau: self.motor_tau,
                omega_min: self.omega_min,
                omega_max: self.omega_max,
                air_density: self.air_density,
                cd_xy: self.cd_xy,
                cd_z: self.cd_z,
                gravity: self.gravity,
                ..AirframeParams::PAPER
            },
            sample_period: self.sample_period,
            ..PhysicsParams::DEFAULT
        }
    }
}

/// Writes the paper's airframe at 10 Hz to `*out` (to change a few constants from). Returns
/// `WS_OK` or `WS_ERR_NULL`.
///
/// # Safety
/// `out` must be writable or NULL.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ws_airframe_paper(out: *mut WsAirframe) -> i32 {
    if out.is_null() {
        return WS_ERR_NULL;
    }
    // SAFETY: non-null and writable (caller contract); unaligned for a packed C buffer.
    unsafe { out.write_unaligned(WsAirframe::PAPER) };
    WS_OK
}

/// A NED vector, m/s (`d` positive down).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WsWind {
    /// North.
    pub n: f32,
    /// East.
    pub e: f32,
    /// Down.
    pub d: f32,
}

impl From<WindNed> for WsWind {
    fn from(w: WindNed) -> Self {
        Self {
            n: w.n,
            e: w.e,
            d: w.d,
        }
    }
}

/// One output of [`ws_estimator_push`] (see [`estimator_core::Estimate`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WsEstimate {
    /// The wind estimate for the time of the next frame, never NaN.
    pub wind: WsWind,
    /// This frame's drag inversion (NaN when the frame was rejected).
    pub physics: WsWind,
    /// 1-sigma of `physics` per component (infinite when rejected).
    pub physics_sigma: WsWind,
    /// `WS_STATUS_*` bits.
    pub status: u32,
    /// `WS_SOURCE_*`.
    pub source: u32,
}

/// The estimator behind a C handle; C sees it only as an opaque pointer into its storage.
pub struct WsEstimator {
    magic: u32,
    est: DefaultEstimator<'static>,
}

/// Exact bytes of storage [`ws_estimator_init`] needs in this build.
#[unsafe(no_mangle)]
pub extern "C" fn ws_estimator_size() -> usize {
    core::mem::size_of::<WsEstimator>()
}

/// Exact alignment of that storage in this build.
#[unsafe(no_mangle)]
pub extern "C" fn ws_estimator_align() -> usize {
    core::mem::align_of::<WsEstimator>()
}

fn error_code(e: &EstimatorError) -> i32 {
    match e {
        EstimatorError::Blob(BlobError::CapacityExceeded { .. }) => WS_ERR_CAPACITY,
        EstimatorError::Blob(_) => WS_ERR_BLOB,
        EstimatorError::Param(_) => WS_ERR_PARAMS,
    }
}

/// Sets up an estimator in `storage` (`storage_len` bytes, aligned to
/// [`ws_estimator_align`]) and writes its handle (the same address) to `*out`. With `blob`
/// NULL and `blob_len` 0 it is the drag inversion alone; otherwise `blob` is a weight blob
/// (format v3, 4-byte aligned) that must stay valid while the handle is used. Uses the
/// paper's airframe at 10 Hz and `activation` (`WS_ACTIVATION_*`), the network on every
/// frame: [`ws_estimator_init_airframe`] with NULL and 1. Returns `WS_OK` or a `WS_ERR_*`
/// code; on error `*out` is NULL, and the storage holds no estimator (except after
/// `WS_ERR_NULL`, `WS_ERR_STORAGE_SIZE`, `WS_ERR_STORAGE_ALIGN`, `WS_ERR_ACTIVATION` or
/// `WS_ERR_PARAMS`, which leave it untouched: release a live estimator with
/// [`ws_estimator_release`] before reusing its storage).
///
/// # Safety
/// `storage` must point to `storage_len` writable bytes not used otherwise while the handle
/// lives; `blob` to `blob_len` readable bytes that outlive the handle; `out` must be writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ws_estimator_init(
    storage: *mut core::ffi::c_void,
    storage_len: usize,
    blob: *const u8,
    blob_len: usize,
    activation: u32,
    out: *mut *mut WsEstimator,
) -> i32 {
    // SAFETY: the same contract, and a NULL airframe.
    unsafe {
        ws_estimator_init_airframe(
            storage,
            storage_len,
            blob,
            blob_len,
            activation,
            core::ptr::null(),
            1,
            out,
        )
    }
}

/// [`ws_estimator_init`] for another vehicle: the drag inversion inverts `*airframe` (NULL:
/// the paper's at 10 Hz, see [`ws_airframe_paper`]), and the network runs on every
/// `network_every`-th frame only (1: every frame; the drag inversion answers in between, with
/// `WS_STATUS_FALLBACK_USED`). When the airframe differs from the one the blob was trained
/// for by more than 5 % in a constant, every estimate carries `WS_STATUS_AIRFRAME_MISMATCH`.
/// A value the inversion cannot use, or `network_every` 0, is `WS_ERR_PARAMS`. Returns as
/// [`ws_estimator_init`].
///
/// # Safety
/// As for [`ws_estimator_init`]; `airframe` readable or NULL.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)] // A C entry point: one plain argument per setting.
pub unsafe extern "C" fn ws_estimator_init_airframe(
    storage: *mut core::ffi::c_void,
    storage_len: usize,
    blob: *const u8,
    blob_len: usize,
    activation: u32,
    airframe: *const WsAirframe,
    network_every: u16,
    out: *mut *mut WsEstimator,
) -> i32 {
    if out.is_null() {
        return WS_ERR_NULL;
    }
    // SAFETY: `out` is non-null and writable (caller contract).
    unsafe { out.write(core::ptr::null_mut()) };
    if storage.is_null() || (blob.is_null() && blob_len != 0) {
        return WS_ERR_NULL;
    }
    if storage_len < ws_estimator_size() {
        return WS_ERR_STORAGE_SIZE;
    }
    let handle = storage.cast::<WsEstimator>();
    if !handle.is_aligned() {
        return WS_ERR_STORAGE_ALIGN;
    }
    let activation = match activation {
        WS_ACTIVATION_FAST => Activation::Fast,
        WS_ACTIVATION_LIBM => Activation::Libm,
        _ => return WS_ERR_ACTIVATION,
    };
    let vehicle = if airframe.is_null() {
        WsAirframe::PAPER
    } else {
        // SAFETY: non-null and readable (caller contract); unaligned for a packed C buffer.
        unsafe { airframe.read_unaligned() }
    };
    let params = EstimatorParams {
        activation,
        network_every,
        ..EstimatorParams::for_physics(vehicle.physics())
    };
    if params.validate().is_err() {
        return WS_ERR_PARAMS;
    }
    // SAFETY: `handle` is non-null, aligned and points to enough writable bytes (checked).
    // Written unusable first, so a failed setup leaves no valid handle behind.
    unsafe {
        handle.write(WsEstimator {
            magic: 0,
            est: DefaultEstimator::physics_only(&params),
        })
    };
    // SAFETY: just initialised; the caller does not use the storage otherwise.
    let h = unsafe { &mut *handle };
    if !blob.is_null() {
        // SAFETY: `blob_len` readable bytes that outlive the handle (caller contract).
        let bytes: &'static [u8] = unsafe { core::slice::from_raw_parts(blob, blob_len) };
        let model = match Blob::new_checked(bytes).and_then(|b| b.model_aligned()) {
            Ok(m) => m,
            Err(BlobError::Misaligned) => return WS_ERR_BLOB_ALIGN,
            Err(BlobError::CapacityExceeded { .. }) => return WS_ERR_CAPACITY,
            Err(_) => return WS_ERR_BLOB,
        };
        if let Err(e) = h.est.set_model(model, &params) {
            return error_code(&e);
        }
    }
    h.magic = MAGIC;
    // SAFETY: `out` is writable (caller contract).
    unsafe { out.write(handle) };
    WS_OK
}

/// The estimator behind a handle, if it was set up by [`ws_estimator_init`].
///
/// # Safety
/// `est` is NULL or points to storage passed to `ws_estimator_init` (initialised or not).
unsafe fn estimator<'a>(est: *mut WsEstimator) -> Option<&'a mut WsEstimator> {
    if est.is_null() || !est.is_aligned() {
        return None;
    }
    // SAFETY: non-null, aligned, and storage of a handle (caller contract); the magic word
    // is read before anything else is trusted.
    let magic = unsafe { core::ptr::addr_of!((*est).magic).read() };
    // SAFETY: as above; the magic says `ws_estimator_init` completed on this storage.
    (magic == MAGIC).then(|| unsafe { &mut *est })
}

/// Pushes one 10 Hz frame and the logged yaw (rad) and writes the estimate to `*out`.
/// Returns `WS_OK`, `WS_ERR_NULL` or `WS_ERR_NOT_INITIALISED` (then `*out` is untouched).
///
/// # Safety
/// `est` as returned by [`ws_estimator_init`] (or NULL), used by one thread at a time;
/// `frame` readable and `out` writable, or NULL.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ws_estimator_push(
    est: *mut WsEstimator,
    frame: *const WsFrame,
    yaw: f32,
    out: *mut WsEstimate,
) -> i32 {
    if frame.is_null() || out.is_null() {
        return WS_ERR_NULL;
    }
    // SAFETY: caller contract.
    let Some(h) = (unsafe { estimator(est) }) else {
        return if est.is_null() {
            WS_ERR_NULL
        } else {
            WS_ERR_NOT_INITIALISED
        };
    };
    // SAFETY: `frame` is non-null and readable (caller contract); read unaligned so a packed
    // C buffer works too.
    let f = unsafe { frame.read_unaligned() }.to_frame();
    let e = h.est.push(&f, yaw);
    let estimate = WsEstimate {
        wind: e.wind.into(),
        physics: e.physics.into(),
        physics_sigma: e.physics_sigma.into(),
        status: u32::from(e.status.bits()),
        source: match e.source {
            Source::Network => WS_SOURCE_NETWORK,
            Source::Physics => WS_SOURCE_PHYSICS,
            Source::Held => WS_SOURCE_HELD,
        },
    };
    // SAFETY: `out` is non-null and writable (caller contract).
    unsafe { out.write_unaligned(estimate) };
    WS_OK
}

/// Records a frame that never arrived (the motor lag integrates over the longer interval;
/// the network waits one window). Returns `WS_OK`, `WS_ERR_NULL` or `WS_ERR_NOT_INITIALISED`.
///
/// # Safety
/// As for [`ws_estimator_push`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ws_estimator_skip_sample(est: *mut WsEstimator) -> i32 {
    // SAFETY: caller contract.
    match unsafe { estimator(est) } {
        Some(h) => {
            h.est.skip_sample();
            WS_OK
        }
        None if est.is_null() => WS_ERR_NULL,
        None => WS_ERR_NOT_INITIALISED,
    }
}

/// Empties the window and forgets the motor state and the held wind (e.g. after landing).
/// Returns `WS_OK`, `WS_ERR_NULL` or `WS_ERR_NOT_INITIALISED`.
///
/// # Safety
/// As for [`ws_estimator_push`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ws_estimator_reset(est: *mut WsEstimator) -> i32 {
    // SAFETY: caller contract.
    match unsafe { estimator(est) } {
        Some(h) => {
            h.est.reset();
            WS_OK
        }
        None if est.is_null() => WS_ERR_NULL,
        None => WS_ERR_NOT_INITIALISED,
    }
}

/// Makes the storage unusable as a handle (clears its mark); the caller may then reuse it.
/// Returns `WS_OK`, `WS_ERR_NULL` or `WS_ERR_NOT_INITIALISED`.
///
/// # Safety
/// As for [`ws_estimator_push`]; the handle is invalid afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ws_estimator_release(est: *mut WsEstimator) -> i32 {
    // SAFETY: caller contract.
    match unsafe { estimator(est) } {
        Some(h) => {
            h.magic = 0;
            WS_OK
        }
        None if est.is_null() => WS_ERR_NULL,
        None => WS_ERR_NOT_INITIALISED,
    }
}

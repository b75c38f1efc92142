//! no_std proof for estimator-core: a staticlib with its own panic handler that exercises the
//! public API, so a dependency that links std fails this build (duplicate lang item).
#![no_std]

use core::panic::PanicInfo;
use estimator_core::{Arch, Blob, EstimatorParams, FeatureFrame, LeF32, Status, WindEstimator};

#[panic_handler]
fn panic(_info: &PanicInfo<'_>) -> ! {
    loop {}
}

const L: usize = Arch::DEFAULT.window as usize;
const S: usize = Arch::DEFAULT.scratch_len();

/// Parses a blob and runs one push (yaw 0); returns the status bits, or 0xffff if the blob is
/// refused (0xfffe if it does not fit).
///
/// # Safety
/// `ptr` must point to `len` readable bytes and `frame` to 11 readable f32.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn wind_check(ptr: *const u8, len: usize, frame: *const f32) -> u16 {
    // SAFETY: guaranteed by the caller.
    let bytes = unsafe { core::slice::from_raw_parts(ptr, len) };
    // SAFETY: guaranteed by the caller.
    let features = unsafe { *(frame as *const [f32; 11]) };
    let Ok(blob) = Blob::new_checked(bytes) else {
        return 0xffff;
    };
    let Ok(mut est) =
        WindEstimator::<L, S, LeF32<'_>>::new(blob.model(), &EstimatorParams::default())
    else {
        return 0xfffe;
    };
    let e = est.push(&FeatureFrame::from_array(features), 0.0);
    (e.status | Status::empty()).bits()
}

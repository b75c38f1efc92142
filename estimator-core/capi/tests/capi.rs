//! The C interface gives the bits of the Rust estimator on the golden stream
//! and refuses every bad argument with its named code instead of touching memory.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic
)]

#[path = "../../tests/common/mod.rs"]
mod common;

use common::golden::{FRAME_VALUES, Line};
use estimator_capi::*;
use estimator_core::{Arch, N_FEATURES, Status};

/// A committed golden file of estimator-core (`tests/golden.rs` checks them against the core;
/// `golden_expected.txt` is the host core's output on the other two).
fn data(name: &str) -> Vec<u8> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/data")
        .join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Storage as C would declare it: the header's bound, 8-byte aligned.
#[repr(C, align(8))]
struct Storage([u8; WS_ESTIMATOR_STORAGE_SIZE]);

fn storage() -> Box<Storage> {
    Box::new(Storage([0xa5; WS_ESTIMATOR_STORAGE_SIZE]))
}

/// A 4-byte aligned copy of `bytes` (with `offset` leading bytes, to misalign it on purpose).
fn aligned_copy(bytes: &[u8], offset: usize) -> (Vec<u32>, usize) {
    let mut words = vec![0u32; (bytes.len() + offset).div_ceil(4)];
    let dst: &mut [u8] = bytemuck::cast_slice_mut(&mut words);
    dst[offset..offset + bytes.len()].copy_from_slice(bytes);
    (words, offset)
}

/// [`WsAirframe`] of the host's golden `other_airframe` (its network_every apart).
fn other_airframe() -> (WsAirframe, u16) {
    let p = common::golden::other_airframe();
    let a = p.physics.airframe;
    let mut w = std::mem::MaybeUninit::<WsAirframe>::uninit();
    // SAFETY: writable.
    assert_eq!(unsafe { ws_airframe_paper(w.as_mut_ptr()) }, WS_OK);
    // SAFETY: written above.
    let mut w = unsafe { w.assume_init() };
    w.mass = a.mass;
    w.k_thrust = a.k_thrust;
    w.motor_tau = a.motor_tau;
    w.omega_min = a.omega_min;
    w.omega_max = a.omega_max;
    w.air_density = a.air_density;
    w.cd_xy = a.cd_xy;
    w.cd_z = a.cd_z;
    w.gravity = a.gravity;
    w.sample_period = p.physics.sample_period;
    (w, p.network_every)
}

fn init_airframe(
    st: &mut Storage,
    blob: &[u8],
    airframe: Option<&WsAirframe>,
    network_every: u16,
) -> (i32, *mut WsEstimator) {
    let mut h = std::ptr::null_mut();
    // SAFETY: storage and blob outlive every use of the handle in these tests.
    let rc = unsafe {
        ws_estimator_init_airframe(
            st.0.as_mut_ptr().cast(),
            st.0.len(),
            blob.as_ptr(),
            blob.len(),
            WS_ACTIVATION_FAST,
            airframe.map_or(std::ptr::null(), |a| a as *const WsAirframe),
            network_every,
            &mut h,
        )
    };
    (rc, h)
}

fn init(st: &mut Storage, blob: &[u8], act: u32) -> (i32, *mut WsEstimator) {
    let mut h = std::ptr::null_mut();
    // SAFETY: storage and blob outlive every use of the handle in these tests.
    let rc = unsafe {
        ws_estimator_init(
            st.0.as_mut_ptr().cast(),
            st.0.len(),
            blob.as_ptr(),
            blob.len(),
            act,
            &mut h,
        )
    };
    (rc, h)
}

#[test]
fn c_entry_points_give_the_rust_estimators_bits() {
    let bytes = data("golden_default.bin");
    let (words, _) = aligned_copy(&bytes, 0);
    let blob: &[u8] = &bytemuck::cast_slice(&words)[..bytes.len()];
    let raw = data("golden_frames.bin");
    let mut st = storage();
    let mut lines = Vec::new();
    let (other, every) = other_airframe();
    for tag in ['F', 'L', 'A'] {
        let (rc, h) = match tag {
            'F' => init(&mut st, blob, WS_ACTIVATION_FAST),
            'L' => init(&mut st, blob, WS_ACTIVATION_LIBM),
            _ => init_airframe(&mut st, blob, Some(&other), every),
        };
        assert_eq!(rc, WS_OK);
        assert_eq!(h.cast::<u8>(), st.0.as_mut_ptr());
        for (k, chunk) in raw.chunks_exact(4 * FRAME_VALUES).enumerate() {
            let a: [f32; FRAME_VALUES] = core::array::from_fn(|i| {
                f32::from_le_bytes(chunk[4 * i..4 * i + 4].try_into().unwrap())
            });
            let f = WsFrame {
                vn: a[0],
                ve: a[1],
                vd: a[2],
                an: a[3],
                ae: a[4],
                ad: a[5],
                thrust_cmd: a[6],
                roll: a[7],
                pitch: a[8],
                dn: a[9],
                de: a[10],
            };
            let mut e = WsEstimate::default();
            // SAFETY: valid handle, frame and output.
            assert_eq!(
                unsafe { ws_estimator_push(h, &f, a[N_FEATURES], &mut e) },
                WS_OK
            );
            let w = [e.wind, e.physics, e.physics_sigma];
            lines.push(Line {
                act: tag,
                frame: k,
                status: u16::try_from(e.status).unwrap(),
                source: u8::try_from(e.source).unwrap(),
                wind: core::array::from_fn(|i| {
                    let v = w[i / 3];
                    [v.n, v.e, v.d][i % 3].to_bits()
                }),
            });
        }
    }
    let expected: Vec<Line> = String::from_utf8(data("golden_expected.txt"))
        .unwrap()
        .lines()
        .map(|l| Line::parse(l).unwrap())
        .collect();
    assert_eq!(lines.len(), expected.len());
    for (got, want) in lines.iter().zip(&expected) {
        assert_eq!(got, want, "C entry points differ from the host core");
    }
}

#[test]
fn status_and_source_constants_are_the_cores_bits() {
    let pairs = [
        (WS_STATUS_WARMING_UP, Status::WARMING_UP),
        (WS_STATUS_INPUT_NOT_FINITE, Status::INPUT_NOT_FINITE),
        (WS_STATUS_OUTPUT_NOT_FINITE, Status::OUTPUT_NOT_FINITE),
        (WS_STATUS_FALLBACK_USED, Status::FALLBACK_USED),
        (WS_STATUS_HELD, Status::HELD),
        (WS_STATUS_LOW_AIRSPEED, Status::LOW_AIRSPEED),
        (WS_STATUS_INPUT_OUT_OF_RANGE, Status::INPUT_OUT_OF_RANGE),
        (
            WS_STATUS_OUTSIDE_TRAINING_ENVELOPE,
            Status::OUTSIDE_TRAINING_ENVELOPE,
        ),
        (WS_STATUS_AIRFRAME_MISMATCH, Status::AIRFRAME_MISMATCH),
    ];
    let mut all = 0;
    for (i, (c, s)) in pairs.iter().enumerate() {
        assert_eq!(*c, 1 << i);
        assert_eq!(*c, u32::from(s.bits()));
        all |= c;
    }
    assert_eq!(all, u32::from(Status::ALL.bits()));
    assert!(ws_estimator_size() <= WS_ESTIMATOR_STORAGE_SIZE);
    assert!(ws_estimator_align() <= WS_ESTIMATOR_STORAGE_ALIGN);
}

#[test]
fn the_airframe_init_takes_the_vehicle_and_refuses_what_the_inversion_cannot_use() {
    let bytes = data("golden_default.bin");
    let (words, _) = aligned_copy(&bytes, 0);
    let blob: &[u8] = &bytemuck::cast_slice(&words)[..bytes.len()];
    let mut st = storage();
    // NULL is the paper's airframe: the old init's bits, no mismatch.
    let (rc, h) = init_airframe(&mut st, blob, None, 1);
    assert_eq!(rc, WS_OK);
    let f = WsFrame {
        thrust_cmd: 25.4,
        ..WsFrame::default()
    };
    let mut e = WsEstimate::default();
    // SAFETY: valid handle, frame and output.
    assert_eq!(unsafe { ws_estimator_push(h, &f, 0.0, &mut e) }, WS_OK);
    assert_eq!(e.status & WS_STATUS_AIRFRAME_MISMATCH, 0);
    let (other, _) = other_airframe();
    let (rc, h) = init_airframe(&mut st, blob, Some(&other), 1);
    assert_eq!(rc, WS_OK);
    // SAFETY: as above.
    assert_eq!(unsafe { ws_estimator_push(h, &f, 0.0, &mut e) }, WS_OK);
    assert_ne!(e.status & WS_STATUS_AIRFRAME_MISMATCH, 0);
    // Refused before the storage is touched.
    let mut bad = other;
    bad.cd_z = -1.0;
    let mut fresh = storage();
    assert_eq!(
        init_airframe(&mut fresh, blob, Some(&bad), 1).0,
        WS_ERR_PARAMS
    );
    assert_eq!(
        init_airframe(&mut fresh, blob, Some(&other), 0).0,
        WS_ERR_PARAMS
    );
    bad = other;
    bad.sample_period = f32::NAN;
    assert_eq!(
        init_airframe(&mut fresh, blob, Some(&bad), 1).0,
        WS_ERR_PARAMS
    );
    assert!(fresh.0.iter().all(|b| *b == 0xa5));
    // SAFETY: NULL output.
    assert_eq!(
        unsafe { ws_airframe_paper(std::ptr::null_mut()) },
        WS_ERR_NULL
    );
}

#[test]
fn bad_arguments_get_their_codes() {
    let bytes = data("golden_default.bin");
    let (words, _) = aligned_copy(&bytes, 0);
    let blob: &[u8] = &bytemuck::cast_slice(&words)[..bytes.len()];
    let mut st = storage();
    let mut h = std::ptr::null_mut();
    // SAFETY (all calls below): pointers are valid or NULL, lengths match or are smaller.
    unsafe {
        let p = st.0.as_mut_ptr().cast();
        assert_eq!(
            ws_estimator_init(
                p,
                st.0.len(),
                blob.as_ptr(),
                blob.len(),
                0,
                std::ptr::null_mut()
            ),
            WS_ERR_NULL
        );
        assert_eq!(
            ws_estimator_init(
                std::ptr::null_mut(),
                1 << 20,
                blob.as_ptr(),
                blob.len(),
                0,
                &mut h
            ),
            WS_ERR_NULL
        );
        assert_eq!(
            ws_estimator_init(p, st.0.len(), std::ptr::null(), 4, 0, &mut h),
            WS_ERR_NULL
        );
        assert_eq!(
            ws_estimator_init(
                p,
                ws_estimator_size() - 1,
                blob.as_ptr(),
                blob.len(),
                0,
                &mut h
            ),
            WS_ERR_STORAGE_SIZE
        );
        let odd = st.0.as_mut_ptr().add(1).cast();
        assert_eq!(
            ws_estimator_init(odd, st.0.len() - 1, blob.as_ptr(), blob.len(), 0, &mut h),
            WS_ERR_STORAGE_ALIGN
        );
        assert_eq!(
            ws_estimator_init(p, st.0.len(), blob.as_ptr(), blob.len(), 2, &mut h),
            WS_ERR_ACTIVATION
        );
        assert_eq!(
            ws_estimator_init(p, st.0.len(), blob.as_ptr(), blob.len() - 1, 0, &mut h),
            WS_ERR_BLOB
        );
        let (shifted, off) = aligned_copy(&bytes, 1);
        let mis = &bytemuck::cast_slice::<u32, u8>(&shifted)[off..off + bytes.len()];
        assert_eq!(
            ws_estimator_init(p, st.0.len(), mis.as_ptr(), mis.len(), 0, &mut h),
            WS_ERR_BLOB_ALIGN
        );
        assert!(h.is_null(), "a failed init leaves no handle");
        // The failed inits above left the storage unmarked: it is not a handle.
        let fake: *mut WsEstimator = p.cast();
        let f = WsFrame::default();
        let mut e = WsEstimate::default();
        assert_eq!(
            ws_estimator_push(fake, &f, 0.0, &mut e),
            WS_ERR_NOT_INITIALISED
        );
        assert_eq!(ws_estimator_skip_sample(fake), WS_ERR_NOT_INITIALISED);
        assert_eq!(
            ws_estimator_push(std::ptr::null_mut(), &f, 0.0, &mut e),
            WS_ERR_NULL
        );
        assert_eq!(
            ws_estimator_push(fake, std::ptr::null(), 0.0, &mut e),
            WS_ERR_NULL
        );
        assert_eq!(
            ws_estimator_push(fake, &f, 0.0, std::ptr::null_mut()),
            WS_ERR_NULL
        );
        assert_eq!(ws_estimator_reset(std::ptr::null_mut()), WS_ERR_NULL);
        assert_eq!(
            e,
            WsEstimate::default(),
            "a refused push leaves the output untouched"
        );
        // A blob whose model needs more than the default capacities.
        let big = Arch {
            hidden: 32,
            ..Arch::DEFAULT
        };
        let big_blob = common::make_blob_meta(
            &big,
            &estimator_core::ModelMeta::paper(big.window),
            &common::norm_stats(),
            &common::random_tensors(&big, 1),
        );
        let (bw, _) = aligned_copy(&big_blob, 0);
        assert_eq!(
            ws_estimator_init(p, st.0.len(), bw.as_ptr().cast(), big_blob.len(), 0, &mut h),
            WS_ERR_CAPACITY
        );
    }
}

#[test]
fn skip_sample_release_and_physics_only() {
    let mut st = storage();
    let mut h = std::ptr::null_mut();
    let f = WsFrame {
        thrust_cmd: 30.0,
        ..WsFrame::default()
    };
    let mut e = WsEstimate::default();
    // SAFETY: valid storage; NULL blob with length 0 is the physics-only estimator.
    unsafe {
        assert_eq!(
            ws_estimator_init(
                st.0.as_mut_ptr().cast(),
                st.0.len(),
                std::ptr::null(),
                0,
                0,
                &mut h
            ),
            WS_OK
        );
        assert_eq!(ws_estimator_push(h, &f, 0.0, &mut e), WS_OK);
        assert_eq!(e.source, WS_SOURCE_PHYSICS);
        assert_eq!(e.status & WS_STATUS_FALLBACK_USED, 0);
        assert_eq!(ws_estimator_skip_sample(h), WS_OK);
        assert_eq!(ws_estimator_reset(h), WS_OK);
        assert_eq!(ws_estimator_release(h), WS_OK);
        assert_eq!(
            ws_estimator_push(h, &f, 0.0, &mut e),
            WS_ERR_NOT_INITIALISED
        );
    }
}

//! The C entry points (`estimator_capi`, i.e. `libwindswarm_estimator.a`) driven by a byte
//! program: init with arbitrary blob bytes, storage sizes and offsets, pushes of arbitrary
//! frames, skips, resets, releases and NULL arguments. Every call returns one of its
//! documented codes, never panics, and a successful push gives a finite wind with flags
//! consistent with its source.
#![no_main]

use estimator_capi::*;
use libfuzzer_sys::fuzz_target;

#[repr(C, align(8))]
struct Storage([u8; WS_ESTIMATOR_STORAGE_SIZE + 8]);

/// The next `n` bytes of the program (fewer at its end).
fn take<'a>(data: &mut &'a [u8], n: usize) -> &'a [u8] {
    let (a, b) = data.split_at(n.min(data.len()));
    *data = b;
    a
}

fuzz_target!(|input: &[u8]| {
    let mut st = Box::new(Storage([0; WS_ESTIMATOR_STORAGE_SIZE + 8]));
    // Each blob lives in a 4-byte aligned buffer (offset 0 unless an op misaligns it), kept
    // until the end so no handle outlives its blob.
    let mut blobs: Vec<Vec<u32>> = Vec::new();
    let mut h: *mut WsEstimator = std::ptr::null_mut();
    let mut live = false;
    let mut data = input;
    while let Some((&op, rest)) = data.split_first() {
        data = rest;
        match op % 8 {
            0 | 1 => {
                // init: u16 blob length, u8 flags (bit 0 misaligned blob, bit 1 short storage,
                // bit 2 odd storage, bit 3 libm, bit 4 NULL blob, bit 5 an airframe: then 9 f64,
                // an f32 and a u16 network_every for ws_estimator_init_airframe), then the blob
                // bytes.
                let len = u16::from_le_bytes([
                    *take(&mut data, 1).first().unwrap_or(&0),
                    *take(&mut data, 1).first().unwrap_or(&0),
                ]) as usize;
                let flags = *take(&mut data, 1).first().unwrap_or(&0);
                let airframe = (flags & 32 != 0).then(|| {
                    let mut raw = [0u8; 78];
                    let got = take(&mut data, raw.len());
                    raw[..got.len()].copy_from_slice(got);
                    let d = |i: usize| {
                        f64::from_le_bytes(raw[8 * i..8 * i + 8].try_into().unwrap_or([0; 8]))
                    };
                    let a = WsAirframe {
                        mass: d(0),
                        k_thrust: d(1),
                        motor_tau: d(2),
                        omega_min: d(3),
                        omega_max: d(4),
                        air_density: d(5),
                        cd_xy: d(6),
                        cd_z: d(7),
                        gravity: d(8),
                        sample_period: f32::from_le_bytes([raw[72], raw[73], raw[74], raw[75]]),
                    };
                    (a, u16::from_le_bytes([raw[76], raw[77]]))
                });
                let bytes = take(&mut data, len);
                let off = usize::from(flags & 1);
                if live {
                    // As a C caller would: the old estimator is released before its storage
                    // is reused (an init refused for size or alignment leaves it untouched).
                    // SAFETY: `h` is the live handle.
                    assert_eq!(unsafe { ws_estimator_release(h) }, WS_OK);
                }
                blobs.push(vec![0u32; (bytes.len() + off).div_ceil(4) + 1]);
                let Some(words) = blobs.last_mut() else {
                    return;
                };
                let buf: &mut [u8] = bytemuck_bytes(words);
                buf[off..off + bytes.len()].copy_from_slice(bytes);
                let (ptr, blen) = if flags & 16 != 0 {
                    (std::ptr::null(), 0)
                } else {
                    (buf[off..].as_ptr(), bytes.len())
                };
                let soff = usize::from(flags & 4 != 0);
                let slen = if flags & 2 != 0 {
                    ws_estimator_size() - 1
                } else {
                    WS_ESTIMATOR_STORAGE_SIZE
                };
                let act = if flags & 8 != 0 {
                    WS_ACTIVATION_LIBM
                } else {
                    WS_ACTIVATION_FAST
                };
                let mut out = std::ptr::null_mut();
                // SAFETY: storage and blob outlive the handle (blobs are kept to the end).
                let rc = unsafe {
                    match &airframe {
                        None => ws_estimator_init(
                            st.0.as_mut_ptr().add(soff).cast(),
                            slen,
                            ptr,
                            blen,
                            act,
                            &mut out,
                        ),
                        Some((a, every)) => ws_estimator_init_airframe(
                            st.0.as_mut_ptr().add(soff).cast(),
                            slen,
                            ptr,
                            blen,
                            act,
                            a,
                            *every,
                            &mut out,
                        ),
                    }
                };
                assert!(
                    [
                        WS_OK,
                        WS_ERR_STORAGE_SIZE,
                        WS_ERR_STORAGE_ALIGN,
                        WS_ERR_BLOB,
                        WS_ERR_BLOB_ALIGN,
                        WS_ERR_CAPACITY,
                        WS_ERR_PARAMS
                    ]
                    .contains(&rc),
                    "init returned {rc}"
                );
                assert_eq!(rc == WS_OK, !out.is_null());
                if flags & 2 != 0 {
                    assert_eq!(rc, WS_ERR_STORAGE_SIZE);
                } else if flags & 4 != 0 {
                    assert_eq!(rc, WS_ERR_STORAGE_ALIGN);
                }
                live = rc == WS_OK;
                h = if live { out } else { st.0.as_mut_ptr().cast() };
            }
            2..=4 => {
                // push: 12 f32 (11 features, yaw).
                let b = take(&mut data, 48);
                let mut v = [0f32; 12];
                for (x, c) in v.iter_mut().zip(b.chunks_exact(4)) {
                    *x = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
                }
                let f = WsFrame {
                    vn: v[0],
                    ve: v[1],
                    vd: v[2],
                    an: v[3],
                    ae: v[4],
                    ad: v[5],
                    thrust_cmd: v[6],
                    roll: v[7],
                    pitch: v[8],
                    dn: v[9],
                    de: v[10],
                };
                let mut e = WsEstimate::default();
                // SAFETY: `h` is a live handle, or storage the init left unmarked.
                let rc = unsafe { ws_estimator_push(h, &f, v[11], &mut e) };
                if !live {
                    assert!(
                        h.is_null() && rc == WS_ERR_NULL || rc == WS_ERR_NOT_INITIALISED,
                        "push {rc}"
                    );
                    continue;
                }
                assert_eq!(rc, WS_OK);
                assert!(e.wind.n.is_finite() && e.wind.e.is_finite() && e.wind.d.is_finite());
                assert!(e.status <= 0x1ff && e.source <= WS_SOURCE_HELD);
                assert_eq!(e.source == WS_SOURCE_HELD, e.status & WS_STATUS_HELD != 0);
                if e.source == WS_SOURCE_NETWORK {
                    let allowed = WS_STATUS_LOW_AIRSPEED | WS_STATUS_AIRFRAME_MISMATCH;
                    assert_eq!(e.status & !allowed, 0);
                }
            }
            5 => {
                // SAFETY: as for push.
                let rc = unsafe { ws_estimator_skip_sample(h) };
                assert_eq!(
                    rc,
                    if live {
                        WS_OK
                    } else if h.is_null() {
                        WS_ERR_NULL
                    } else {
                        WS_ERR_NOT_INITIALISED
                    }
                );
            }
            6 => {
                // SAFETY: as for push.
                let rc = unsafe { ws_estimator_reset(h) };
                assert_eq!(
                    rc,
                    if live {
                        WS_OK
                    } else if h.is_null() {
                        WS_ERR_NULL
                    } else {
                        WS_ERR_NOT_INITIALISED
                    }
                );
            }
            _ => {
                // SAFETY: as for push; NULL frame and output are refused before use.
                unsafe {
                    assert_eq!(
                        ws_estimator_push(h, std::ptr::null(), 0.0, std::ptr::null_mut()),
                        WS_ERR_NULL
                    );
                    let rc = ws_estimator_release(h);
                    assert_eq!(
                        rc,
                        if live {
                            WS_OK
                        } else if h.is_null() {
                            WS_ERR_NULL
                        } else {
                            WS_ERR_NOT_INITIALISED
                        }
                    );
                }
                live = false;
            }
        }
    }
});

fn bytemuck_bytes(w: &mut [u32]) -> &mut [u8] {
    // SAFETY: u32 has no padding and any byte pattern is valid; the length is in bytes.
    unsafe { std::slice::from_raw_parts_mut(w.as_mut_ptr().cast(), w.len() * 4) }
}

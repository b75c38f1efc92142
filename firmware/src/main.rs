//! Cortex-M4F test program for estimator-core under QEMU (mps2-an386, semihosting).
//!
//! Modes, from the semihosting command line (`-semihosting-config ...,arg=fw,arg=MODE,...`):
//! - `golden` (default): runs the committed golden blob over the committed frame stream with
//!   both activations, then with another airframe (the host's `golden::other_airframe`, tag
//!   `A`), and prints one line per frame,
//!   `G <act F|L> <frame> <status hex> <source 0 net|1 physics|2 held>` then the wind, the
//!   physics estimate and its sigma (n e d each, f32 bit patterns in hex), then the stack
//!   high-water mark and `DONE`.
//!   `estimator-core/tests/firmware_bits.rs` compares these bits with the host's.
//! - `bench <what> <n>`: runs `what` n times, for instruction counting with a QEMU plugin as
//!   the difference between n and 0 repetitions (see estimator-core/docs/measurements.md). `infer-blob`
//!   runs the size-study blob chosen at build time (WINDSWARM_BENCH_BLOB, see build.rs).
#![no_std]
#![no_main]

use core::hint::black_box;
// Links cortex-m's single-core critical-section implementation (semihosting output uses it).
use cortex_m as _;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use estimator_core::activation::Activation;
use estimator_core::{
    Arch, Blob, DefaultEstimator, DragInversion, EstimatorParams, FeatureFrame, MAX_INPUTS,
    N_FEATURES, Source,
};

#[repr(C, align(4))]
struct Aligned<T: ?Sized>(T);

/// The golden model (default architecture), as it would sit in flash.
static BLOB: &Aligned<[u8]> = &Aligned(*include_bytes!(
    "../../estimator-core/tests/data/golden_default.bin"
));
/// The size-study blob (build.rs: WINDSWARM_BENCH_BLOB at build time; empty without it).
static BENCH_BLOB: &Aligned<[u8]> =
    &Aligned(*include_bytes!(concat!(env!("OUT_DIR"), "/bench.bin")));
include!(concat!(env!("OUT_DIR"), "/bench.rs"));

/// The golden input stream: frames of 11 features and the yaw, little-endian f32.
static FRAMES: &[u8] = include_bytes!("../../estimator-core/tests/data/golden_frames.bin");
/// Values per golden frame.
const FRAME_VALUES: usize = N_FEATURES + 1;

const L: usize = Arch::DEFAULT.window as usize;
const S: usize = Arch::DEFAULT.scratch_len();
const PAINT: u32 = 0xA5A5_5A5A;

type Estimator = DefaultEstimator<'static>;

/// The estimator lives in a static (as in a flight controller), initialised at compile time,
/// so neither its window nor its scratch is ever a stack temporary.
static mut ESTIMATOR: Estimator = Estimator::physics_only(&EstimatorParams::DEFAULT);

/// The single estimator. Called once per mode, never while another borrow is alive.
fn estimator() -> &'static mut Estimator {
    // SAFETY: single-threaded program, no interrupts use it, one borrow at a time (see callers).
    unsafe { &mut *core::ptr::addr_of_mut!(ESTIMATOR) }
}

unsafe extern "C" {
    static _stack_start: u32;
    static _stack_end: u32;
}

/// Golden frame `k` and its yaw.
fn frame(k: usize) -> (FeatureFrame, f32) {
    let mut a = [0.0f32; FRAME_VALUES];
    let base = k * 4 * FRAME_VALUES;
    for (i, v) in a.iter_mut().enumerate() {
        let o = base + 4 * i;
        if let Some(b) = FRAMES.get(o..o + 4) {
            *v = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        }
    }
    let features: [f32; N_FEATURES] = core::array::from_fn(|i| a[i]);
    (FeatureFrame::from_array(features), a[N_FEATURES])
}

fn n_frames() -> usize {
    FRAMES.len() / (4 * FRAME_VALUES)
}

fn sp() -> usize {
    let sp: usize;
    // SAFETY: reads the stack pointer only.
    unsafe { core::arch::asm!("mov {}, sp", out(reg) sp) };
    sp
}

/// Fills the free stack below the current frame with a pattern.
#[inline(never)]
fn paint_stack() {
    let bottom = core::ptr::addr_of!(_stack_end) as usize;
    let top = sp() - 64;
    let mut p = bottom;
    while p < top {
        // SAFETY: [_stack_end, sp - 64) is unused RAM between .bss and the live stack.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

/// Bytes of stack ever used: from the top down to the lowest overwritten word.
fn stack_high_water() -> usize {
    let bottom = core::ptr::addr_of!(_stack_end) as usize;
    let top = core::ptr::addr_of!(_stack_start) as usize;
    let mut p = bottom;
    // SAFETY: reads RAM inside the stack region.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    top - p
}

fn source_code(s: Source) -> u8 {
    match s {
        Source::Network => 0,
        Source::Physics => 1,
        Source::Held => 2,
    }
}

/// The golden stream's third vehicle (tag `A`): the same constants as the host's
/// `tests/common/golden.rs::other_airframe` (the bit comparison checks that they are).
fn other_airframe() -> EstimatorParams {
    let mut p = EstimatorParams::DEFAULT;
    let a = &mut p.physics.airframe;
    a.mass = 3.2;
    a.k_thrust = 1.3e-5;
    a.motor_tau = 0.06;
    a.omega_max = 1100.0;
    a.air_density = 1.15;
    a.cd_xy = 0.09;
    a.cd_z = 0.13;
    p.network_every = 2;
    p
}

#[inline(never)]
fn golden(blob: &Blob<'static>) {
    let paper = |activation| EstimatorParams {
        activation,
        ..EstimatorParams::default()
    };
    let passes = [
        ('F', paper(Activation::Fast)),
        ('L', paper(Activation::Libm)),
        ('A', other_airframe()),
    ];
    for (tag, params) in passes {
        let est = estimator();
        let Ok(model) = blob.model_aligned() else {
            hprintln!("FAIL blob not 4-byte aligned");
            debug::exit(debug::EXIT_FAILURE);
            return;
        };
        if est.set_model(model, &params).is_err() {
            hprintln!("FAIL estimator capacity");
            debug::exit(debug::EXIT_FAILURE);
            return;
        }
        for k in 0..n_frames() {
            let (f, yaw) = frame(k);
            let e = est.push(&f, yaw);
            let (w, p, s) = (e.wind, e.physics, e.physics_sigma);
            hprintln!(
                "G {} {} {:02x} {} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x}",
                tag,
                k,
                e.status.bits(),
                source_code(e.source),
                w.n.to_bits(),
                w.e.to_bits(),
                w.d.to_bits(),
                p.n.to_bits(),
                p.e.to_bits(),
                p.d.to_bits(),
                s.n.to_bits(),
                s.e.to_bits(),
                s.d.to_bits()
            );
        }
    }
}

const ACT_INPUTS: usize = 64;

#[inline(never)]
fn bench(blob: &Blob<'static>, what: &str, n: usize) -> bool {
    let frames: [FeatureFrame; L] = core::array::from_fn(|k| frame(k).0);
    let xs: [f32; ACT_INPUTS] = core::array::from_fn(|i| (i as f32 - 32.0) * 0.25);
    let mut sink = 0.0f32;
    match what {
        "infer-fast" | "infer-libm" => {
            let act = if what == "infer-fast" {
                Activation::Fast
            } else {
                Activation::Libm
            };
            let Ok(model) = blob.model_aligned() else {
                return false;
            };
            let model = model.with_activation(act);
            let mut scratch = [0.0f32; S];
            for _ in 0..n {
                if let Ok(w) = model.infer(black_box(&frames).iter(), &mut scratch) {
                    sink += w.n;
                }
            }
        }
        "infer-bytes" => {
            // Unaligned-safe borrowed bytes (LeF32), for comparison with the aligned view.
            let model = blob.model();
            let mut scratch = [0.0f32; S];
            for _ in 0..n {
                if let Ok(w) = model.infer(black_box(&frames).iter(), &mut scratch) {
                    sink += w.n;
                }
            }
        }
        "push" => {
            let est = estimator();
            let Ok(model) = blob.model_aligned() else {
                return false;
            };
            if est.set_model(model, &EstimatorParams::DEFAULT).is_err() {
                return false;
            }
            for f in &frames {
                est.push(f, 0.0);
            }
            for i in 0..n {
                sink += est.push(&frames[i % L], 0.0).wind.n;
            }
        }
        "physics" => {
            let mut p = DragInversion::new(&Default::default());
            for i in 0..n {
                if let Ok(e) = p.update(&frames[i % L], 0.0) {
                    sink += e.wind.n + e.sigma.n;
                }
            }
        }
        "sigmoid-fast" | "sigmoid-libm" | "tanh-fast" | "tanh-libm" => {
            let act = if what.ends_with("fast") {
                Activation::Fast
            } else {
                Activation::Libm
            };
            let sig = what.starts_with("sigmoid");
            for i in 0..n {
                let x = black_box(xs[i % ACT_INPUTS]);
                sink += if sig { act.sigmoid(x) } else { act.tanh(x) };
            }
        }
        "infer-blob" => return bench_blob(&frames, n),
        "none" => {}
        _ => return false,
    }
    black_box(sink);
    true
}

/// `n` inferences of the size-study blob (fast activations, aligned weights), its scratch on
/// the stack (only this mode uses it, so the golden run's stack figure is unchanged).
#[inline(never)]
fn bench_blob(frames: &[FeatureFrame; L], n: usize) -> bool {
    let Ok(blob) = Blob::new_checked(&BENCH_BLOB.0) else {
        return false;
    };
    let Ok(model) = blob.model_aligned() else {
        return false;
    };
    let mut scratch = [0.0f32; BENCH_SCRATCH];
    // Rows of the widest input: the frame, then a physics wind (read only by a hybrid model,
    // whose cost is its network's; the residual's causal mean is a few adds).
    let mut rows = [[0.0f32; MAX_INPUTS]; L];
    for (row, f) in rows.iter_mut().zip(frames) {
        for (r, v) in row
            .iter_mut()
            .zip(f.to_array().iter().chain(&[-3.0, 1.5, 0.1]))
        {
            *r = *v;
        }
    }
    let mut sink = 0.0f32;
    let mut answered = true;
    for _ in 0..n {
        match model.infer_rows(black_box(&rows).iter(), &mut scratch) {
            Ok(w) => sink += w.n,
            Err(_) => answered = false,
        }
    }
    black_box(sink);
    // A blob the bench cannot run must not pass as a cheap one.
    answered
}

/// The semihosting command line (SYS_GET_CMDLINE), or "" if none.
// The host writes the length back into `block`, hence `&mut` although `syscall` takes `&T`.
#[allow(clippy::unnecessary_mut_passed)]
fn cmdline(buf: &mut [u8; 128]) -> &str {
    let mut block = [buf.as_mut_ptr() as usize, buf.len()];
    // SAFETY: the host writes at most `buf.len()` bytes into `buf` and the length into block[1].
    let r =
        unsafe { cortex_m_semihosting::syscall(cortex_m_semihosting::nr::GET_CMDLINE, &mut block) };
    let len = black_box(block[1]).min(buf.len());
    if r != 0 {
        return "";
    }
    core::str::from_utf8(buf.get(..len).unwrap_or(&[])).unwrap_or("")
}

fn parse_usize(s: &str) -> Option<usize> {
    let mut v: usize = 0;
    for c in s.bytes() {
        v = v
            .checked_mul(10)?
            .checked_add(usize::from(c.checked_sub(b'0').filter(|d| *d < 10)?))?;
    }
    Some(v)
}

#[entry]
fn main() -> ! {
    paint_stack();
    let mut buf = [0u8; 128];
    let line = cmdline(&mut buf);
    let mut args = line.split(' ').filter(|a| !a.is_empty()).skip(1);
    let ok = match Blob::new_checked(&BLOB.0) {
        Err(e) => {
            hprintln!("FAIL golden blob refused: {}", e);
            false
        }
        Ok(blob) => match args.next() {
            None | Some("golden") => {
                golden(&blob);
                true
            }
            Some("bench") => {
                let what = args.next().unwrap_or("none");
                let n = args.next().and_then(parse_usize).unwrap_or(0);
                let ok = bench(&blob, what, n);
                hprintln!("BENCH {} {} {}", what, n, if ok { "ok" } else { "unknown" });
                ok
            }
            Some(other) => {
                hprintln!("FAIL unknown mode {}", other);
                false
            }
        },
    };
    hprintln!(
        "STACK {} bytes used of {}",
        stack_high_water(),
        core::ptr::addr_of!(_stack_start) as usize - core::ptr::addr_of!(_stack_end) as usize
    );
    hprintln!("DONE");
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(_info: &core::panic::PanicInfo<'_>) -> ! {
    hprintln!("FAIL panic");
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

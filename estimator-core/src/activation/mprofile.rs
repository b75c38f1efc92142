//! The LSTM cell update with the fast activations on the Cortex-M (FPv4/FPv5): operation for
//! operation the scalar code of [`super::segment_cubic`] and [`crate::cell`].
//!
//! Per unit: `i, f, o = sigmoid(g_i, g_f, g_o)`, `g = tanh(g_c)`, `c = f c + i g`,
//! `h = o tanh(c)`; each activation is `16 (x + 16)` converted to fixed point (`VCVT` with
//! four fraction bits: truncating, saturating, NaN to 0, as Rust's `as`), the index clamped by
//! `USAT`, the segment's four coefficients by one `VLDM`, its start back by `VCVT` from fixed
//! point, `v = x - start`, and Horner's rule in `VMUL`/`VADD` (no fused or chained rounding).

use super::{SegmentTable, TABLE_LIMIT, tables};

/// The kernel's arguments, read with one `LDM` (the field order is the assembly's).
#[repr(C)]
struct Job {
    gi: *const f32,
    c: *mut f32,
    h_new: *mut f32,
    units: usize,
    stride: usize,
    sigmoid: *const SegmentTable,
    tanh: *const SegmentTable,
}

/// Updates the first `n` units (`n` the shortest of the six runs) with `FastAct`'s bits;
/// returns `n`.
#[inline(always)]
pub(crate) fn fast_units(gates: [&[f32]; 4], c: &mut [f32], h_new: &mut [f32]) -> usize {
    let [gi, gf, go, gc] = gates;
    let n = [gi.len(), gf.len(), go.len(), gc.len(), c.len(), h_new.len()]
        .into_iter()
        .min()
        .unwrap_or(0);
    // The kernel walks the four gates from one pointer, so they must be the consecutive
    // runs of one buffer (as `cell::update` splits them); otherwise the portable code runs.
    let base = gi.as_ptr();
    let consecutive = [gf, go, gc]
        .iter()
        .zip(1..)
        .all(|(g, k)| g.as_ptr() == base.wrapping_add(k * gi.len()));
    if n == 0 || !consecutive {
        return 0;
    }
    let job = Job {
        gi: base,
        c: c.as_mut_ptr(),
        h_new: h_new.as_mut_ptr(),
        units: n,
        stride: 4 * gi.len(),
        sigmoid: &tables::SIGMOID,
        tanh: &tables::TANH,
    };
    // SAFETY: the kernel reads units 0..n of each gate run (gate k of unit u at
    // `gi + k * gi.len() + u`, inside run k, which the check above places there), reads and
    // writes 0..n of `c` and writes 0..n of `h_new`, all within the slices, word-aligned f32
    // pointers; it reads table segments at indices clamped to the tables. AAPCS-VFP: r4-r9
    // and s16-s31 are saved and restored, the stack balanced.
    unsafe { cell_kernel(&job) };
    n
}

// The kernel holds -16 (the start's offset) and 16 in registers.
const _: () = assert!(TABLE_LIMIT == 16.0 && super::SEGMENT_SCALE == 16.0);

/// The kernel (see the module docs). r1-r3 walk the input gates, `c` and `h_new`; r4 counts
/// units; r5-r7 walk the forget, output and cell gates; r8 and r9 hold the tables.
#[unsafe(naked)]
unsafe extern "C" fn cell_kernel(job: *const Job) {
    core::arch::naked_asm!(
        ".fpu fpv4-sp-d16",
        // One activation of `src` into `dst` (may be the same register) from `table`; s16 holds
        // 16.0. Temporaries s1-s7, r0.
        r"
        .macro ws_act dst, src, table
        vadd.f32 s1, \src, s16
        vcvt.s32.f32 s1, s1, #4
        vmov r0, s1
        usat r0, #9, r0
        add r0, \table, r0, lsl #4
        vldmia r0, {{s4-s7}}
        vcvt.f32.s32 s1, s1, #4
        vsub.f32 s1, s1, s16
        vsub.f32 s1, \src, s1
        vmul.f32 s3, s7, s1
        vadd.f32 s3, s3, s6
        vmul.f32 s3, s3, s1
        vadd.f32 s3, s3, s5
        vmul.f32 s3, s3, s1
        vadd.f32 \dst, s3, s4
        .endm
        ",
        r"
        push {{r4-r9, lr}}
        vpush {{s16}}
        ldm r0, {{r1-r5, r8, r9}}
        add r5, r1, r5
        add r6, r5, r5
        subs r6, r6, r1
        add r7, r6, r6
        subs r7, r7, r5
        vmov.f32 s16, #16.0
        1:
        vldmia r1!, {{s8}}
        ws_act s8, s8, r8
        vldmia r5!, {{s9}}
        ws_act s9, s9, r8
        vldmia r6!, {{s10}}
        ws_act s10, s10, r8
        vldmia r7!, {{s11}}
        ws_act s11, s11, r9
        vldr s12, [r2]
        vmul.f32 s12, s9, s12
        vmul.f32 s13, s8, s11
        vadd.f32 s12, s12, s13
        vstmia r2!, {{s12}}
        ws_act s13, s12, r9
        vmul.f32 s13, s10, s13
        vstmia r3!, {{s13}}
        subs r4, r4, #1
        bne 1b
        vpop {{s16}}
        pop {{r4-r9, pc}}
        .purgem ws_act
        ",
    )
}

//! The LSTM cell update with the fast activations on the Cortex-M (FPv4/FPv5): operation for
//! operation the scalar code of [`super`] and [`crate::cell`], with the constants held in
//! s16-s30 for a whole step instead of reloaded for every activation.
//!
//! Per unit: `i, f, o = sigmoid(g_i, g_f, g_o)`, `g = tanh(g_c)`, `c = f c + i g`,
//! `h = o tanh(c)`; each activation is the clamp (`MI`/`GT` after `VCMP`: false for NaN,
//! which passes), `exp_clamped` (the same multiplies, adds and integer steps on the bits, in
//! the same order, `VMUL` then `VADD`: no fused or chained rounding) and the `VDIV`.

use super::{EXP_TAYLOR, LN2_HI, LN2_LO, LOG2_E, ROUND_MAGIC, SIGMOID_LIMIT, TANH_LIMIT};

/// The constants in their registers' order, s16 to s30.
static CONSTANTS: [f32; 15] = [
    SIGMOID_LIMIT,
    -SIGMOID_LIMIT,
    TANH_LIMIT,
    -TANH_LIMIT,
    LOG2_E,
    ROUND_MAGIC,
    LN2_HI,
    LN2_LO,
    EXP_TAYLOR[6],
    EXP_TAYLOR[5],
    EXP_TAYLOR[4],
    EXP_TAYLOR[3],
    EXP_TAYLOR[2],
    1.0,
    2.0,
];

// The kernel folds c0 and c1 into the register holding 1.0, and its integer step uses the
// magic's bits minus the exponent bias as one immediate pair.
const _: () = assert!(EXP_TAYLOR[0] == 1.0 && EXP_TAYLOR[1] == 1.0);
const _: () = assert!(ROUND_MAGIC.to_bits() - 127 == 0x4B3F_FF81);

/// The kernel's arguments, read with one `LDM` (the field order is the assembly's).
#[repr(C)]
struct Job {
    gi: *const f32,
    c: *mut f32,
    h_new: *mut f32,
    units: usize,
    stride: usize,
    constants: *const f32,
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
        constants: CONSTANTS.as_ptr(),
    };
    // SAFETY: the kernel reads units 0..n of each gate run (gate k of unit u at
    // `gi + k * gi.len() + u`, inside run k, which the check above places there), reads and
    // writes 0..n of `c` and writes 0..n of `h_new`, all within the slices, word-aligned f32
    // pointers; it reads the 15 constants. AAPCS-VFP: r4-r8 and s16-s31 are saved and
    // restored, the stack balanced.
    unsafe { cell_kernel(&job) };
    n
}

/// The kernel (see the module docs). r1-r3 walk the input gates, `c` and `h_new`; r4 counts
/// units; r5-r7 walk the forget, output and cell gates; r12 holds the magic's bits - 127.
#[unsafe(naked)]
unsafe extern "C" fn cell_kernel(job: *const Job) {
    core::arch::naked_asm!(
        ".fpu fpv4-sp-d16",
        // The clamp to [-lim, lim], skipped when |src| <= lim (and for NaN: `LE` holds for an
        // unordered compare), where it is the identity. Then Horner's rule on r in s0 (`mul`
        // VNMUL when s0 holds -r: every product changes sign exactly, round to nearest being
        // symmetric). Then one activation of `src` (clobbered) into `dst`: sigmoid, or tanh
        // when `tanh`; the sigmoid's -x never exists: its products with -x are VNMULs by x
        // and its subtractions of k ln 2 additions to x, so s0 holds -r.
        r"
        .macro ws_horner mul
        \mul s4, s0, s24
        vadd.f32 s4, s4, s25
        \mul s4, s4, s0
        vadd.f32 s4, s4, s26
        \mul s4, s4, s0
        vadd.f32 s4, s4, s27
        \mul s4, s4, s0
        vadd.f32 s4, s4, s28
        \mul s4, s4, s0
        vadd.f32 s4, s4, s29
        \mul s4, s4, s0
        vadd.f32 s4, s4, s29
        .endm
        .macro ws_clamp src, lim, neglim
        vabs.f32 s0, \src
        vcmp.f32 s0, \lim
        vmrs APSR_nzcv, fpscr
        ble 3f
        vcmp.f32 \src, \neglim
        vmrs APSR_nzcv, fpscr
        it mi
        vmovmi.f32 \src, \neglim
        vcmp.f32 \src, \lim
        vmrs APSR_nzcv, fpscr
        it gt
        vmovgt.f32 \src, \lim
        3:
        .endm
        .macro ws_act dst, src, tanh
        .if \tanh
        ws_clamp \src, s18, s19
        vadd.f32 s0, \src, \src
        vmul.f32 s1, s0, s20
        .else
        ws_clamp \src, s16, s17
        vnmul.f32 s1, \src, s20
        .endif
        vadd.f32 s1, s1, s21
        vsub.f32 s2, s1, s21
        vmul.f32 s3, s2, s22
        .if \tanh
        vsub.f32 s0, s0, s3
        vmul.f32 s3, s2, s23
        vsub.f32 s0, s0, s3
        ws_horner vmul.f32
        .else
        vadd.f32 s0, \src, s3
        vmul.f32 s3, s2, s23
        vadd.f32 s0, s0, s3
        ws_horner vnmul.f32
        .endif
        vmov r0, s1
        subs r0, r0, r12
        lsls r0, r0, #23
        vmov s3, r0
        vmul.f32 s4, s4, s3
        vadd.f32 s4, s29, s4
        .if \tanh
        vdiv.f32 \dst, s30, s4
        vsub.f32 \dst, s29, \dst
        .else
        vdiv.f32 \dst, s29, s4
        .endif
        .endm
        ",
        r"
        push {{r4-r8, lr}}
        vpush {{s16-s31}}
        ldm r0, {{r1-r6}}
        vldmia r6, {{s16-s30}}
        add r5, r1, r5
        add r6, r5, r5
        subs r6, r6, r1
        add r7, r6, r6
        subs r7, r7, r5
        movw r12, #0xFF81
        movt r12, #0x4B3F
        1:
        vldmia r1!, {{s5}}
        ws_act s8, s5, 0
        vldmia r5!, {{s5}}
        ws_act s9, s5, 0
        vldmia r6!, {{s5}}
        ws_act s10, s5, 0
        vldmia r7!, {{s5}}
        ws_act s11, s5, 1
        vldr s12, [r2]
        vmul.f32 s12, s9, s12
        vmul.f32 s13, s8, s11
        vadd.f32 s12, s12, s13
        vstmia r2!, {{s12}}
        vmov.f32 s5, s12
        ws_act s13, s5, 1
        vmul.f32 s13, s10, s13
        vstmia r3!, {{s13}}
        subs r4, r4, #1
        bne 1b
        vpop {{s16-s31}}
        pop {{r4-r8, pc}}
        .purgem ws_act
        .purgem ws_horner
        .purgem ws_clamp
        ",
    )
}

//! The Cortex-M (FPv4/FPv5, s0-s31) matrix kernel: the summation order of [`super`], a block
//! of four rows in s0-s3, the input in s16-s31, each block's weights by multi-register loads in
//! the order they are consumed.
//!
//! Row `r`'s sum starts from `b[r]` (or `out[r] + b[r]`, or, for a later chunk of a long
//! row, the sum so far in `out[r]`) and takes `w[r][k] x[k]` for k in order: `VMLA.F32` is the
//! unfused multiply-accumulate (the product is rounded, then the sum), so it has the bits of
//! `acc + w * x`. A block's weights are stored column by column (four rows of column 0, then
//! column 1, ...), so one `VLDM` of twelve registers brings three columns. Rows of more than
//! 16 values run in chunks of 16 columns, one call per chunk; a chunk is straight-line code
//! per (columns, start), 48 loops from the assembler macros below, picked by a table branch.

use crate::arch::ROW_BLOCK;

/// The kernel's arguments, read with one `LDM` (the field order is the assembly's).
#[repr(C)]
struct Job {
    w: *const f32,
    x: *const f32,
    b: *const f32,
    out: *mut f32,
    blocks: usize,
    variant: usize,
    stride: usize,
}

/// Columns per chunk: the input registers s16-s31.
const CHUNK: usize = 16;

/// `out = b + W x` (or `out = (out + b) + W x` when `add`) for the whole blocks of four rows
/// that `out`, `b` and `w` (the stored layout, `x.len()` columns) all cover; returns the rows
/// done (a multiple of four), the rest left to the portable code.
#[inline(always)]
pub(super) fn affine_blocks(add: bool, w: &[f32], b: &[f32], x: &[f32], out: &mut [f32]) -> usize {
    let n = x.len();
    if n == 0 {
        return 0;
    }
    let blocks = (out.len() / ROW_BLOCK)
        .min(b.len() / ROW_BLOCK)
        .min(w.len() / (ROW_BLOCK * n));
    if blocks == 0 {
        return 0;
    }
    for (c, xc) in x.chunks(CHUNK).enumerate() {
        let start = match (c, add) {
            (0, false) => 0,
            (0, true) => 1,
            _ => 2,
        };
        let job = Job {
            w: w.as_ptr().wrapping_add(ROW_BLOCK * CHUNK * c),
            x: xc.as_ptr(),
            b: b.as_ptr(),
            out: out.as_mut_ptr(),
            blocks,
            variant: xc.len() - 1 + CHUNK * start,
            stride: 4 * ROW_BLOCK * n,
        };
        // SAFETY: for each of the `blocks` blocks the kernel reads the chunk's `4 xc.len()`
        // weights at `w + 4 n block + 64 c` (within the block's `4 n`, so within `w`), 4
        // biases (first chunk) and reads and writes 4 values of `out`, all within the slices
        // (`blocks` is bounded by each), and reads `xc.len()` (1..=16) values of `x`;
        // word-aligned f32 pointers; `variant` indexes the 48-entry table. AAPCS-VFP: r4-r7
        // and s16-s31 are saved and restored, the stack balanced.
        unsafe { affine_kernel(&job) };
    }
    ROW_BLOCK * blocks
}

/// The kernel (see the module docs). r1 the block's chunk of weights, r2 x, r3 the biases, r4
/// the output, r5 blocks left, r7 the block stride in bytes, r12 the weight walker.
#[unsafe(naked)]
unsafe extern "C" fn affine_kernel(job: *const Job) {
    core::arch::naked_asm!(
        // The FPU for the assembler (a naked function's text is assembled apart from the
        // target's features); single-precision VFPv4 is common to the M4F, M7 and M33.
        ".fpu fpv4-sp-d16",
        // Column `xr` of the block's four rows, weights in w0-w3: `VMLA` (one instruction,
        // three cycles on the M4F) or, in the accumulating form (`mode` 1), `VMUL` into the
        // weight registers and `VADD` (two instructions, two cycles): the same bits.
        r"
        .macro ws_col w0, w1, w2, w3, xr, mode
        .if \mode == 1
        vmul.f32 \w0, \w0, \xr
        vmul.f32 \w1, \w1, \xr
        vmul.f32 \w2, \w2, \xr
        vmul.f32 \w3, \w3, \xr
        vadd.f32 s0, s0, \w0
        vadd.f32 s1, s1, \w1
        vadd.f32 s2, s2, \w2
        vadd.f32 s3, s3, \w3
        .else
        vmla.f32 s0, \w0, \xr
        vmla.f32 s1, \w1, \xr
        vmla.f32 s2, \w2, \xr
        vmla.f32 s3, \w3, \xr
        .endif
        .endm
        ",
        // Where the sums start: 0 the biases, 1 the output plus the biases, 2 the output.
        r"
        .macro ws_init mode
        .if \mode == 0
        vldmia r3!, {{s0-s3}}
        .elseif \mode == 1
        vldmia r4, {{s0-s3}}
        vldmia r3!, {{s4-s7}}
        vadd.f32 s0, s0, s4
        vadd.f32 s1, s1, s5
        vadd.f32 s2, s2, s6
        vadd.f32 s3, s3, s7
        .else
        vldmia r4, {{s0-s3}}
        .endif
        .endm
        .macro ws_next
        vstmia r4!, {{s0-s3}}
        add r1, r1, r7
        subs r5, r5, #1
        bne 1b
        b .Lws_done
        .endm
        ",
        // One loop per column count: x into s16.., then the blocks.
        r"
        .macro ws_cols_1 mode
        vldmia r2, {{s16}}
        1:
        mov r12, r1
        ws_init \mode
        vldmia r12!, {{s4-s7}}
        ws_col s4, s5, s6, s7, s16, \mode
        ws_next
        .endm
        .macro ws_cols_2 mode
        vldmia r2, {{s16-s17}}
        1:
        mov r12, r1
        ws_init \mode
        vldmia r12!, {{s4-s11}}
        ws_col s4, s5, s6, s7, s16, \mode
        ws_col s8, s9, s10, s11, s17, \mode
        ws_next
        .endm
        .macro ws_cols_3 mode
        vldmia r2, {{s16-s18}}
        1:
        mov r12, r1
        ws_init \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s16, \mode
        ws_col s8, s9, s10, s11, s17, \mode
        ws_col s12, s13, s14, s15, s18, \mode
        ws_next
        .endm
        .macro ws_cols_4 mode
        vldmia r2, {{s16-s19}}
        1:
        mov r12, r1
        ws_init \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s16, \mode
        ws_col s8, s9, s10, s11, s17, \mode
        ws_col s12, s13, s14, s15, s18, \mode
        vldmia r12!, {{s4-s7}}
        ws_col s4, s5, s6, s7, s19, \mode
        ws_next
        .endm
        .macro ws_cols_5 mode
        vldmia r2, {{s16-s20}}
        1:
        mov r12, r1
        ws_init \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s16, \mode
        ws_col s8, s9, s10, s11, s17, \mode
        ws_col s12, s13, s14, s15, s18, \mode
        vldmia r12!, {{s4-s11}}
        ws_col s4, s5, s6, s7, s19, \mode
        ws_col s8, s9, s10, s11, s20, \mode
        ws_next
        .endm
        .macro ws_cols_6 mode
        vldmia r2, {{s16-s21}}
        1:
        mov r12, r1
        ws_init \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s16, \mode
        ws_col s8, s9, s10, s11, s17, \mode
        ws_col s12, s13, s14, s15, s18, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s19, \mode
        ws_col s8, s9, s10, s11, s20, \mode
        ws_col s12, s13, s14, s15, s21, \mode
        ws_next
        .endm
        .macro ws_cols_7 mode
        vldmia r2, {{s16-s22}}
        1:
        mov r12, r1
        ws_init \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s16, \mode
        ws_col s8, s9, s10, s11, s17, \mode
        ws_col s12, s13, s14, s15, s18, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s19, \mode
        ws_col s8, s9, s10, s11, s20, \mode
        ws_col s12, s13, s14, s15, s21, \mode
        vldmia r12!, {{s4-s7}}
        ws_col s4, s5, s6, s7, s22, \mode
        ws_next
        .endm
        .macro ws_cols_8 mode
        vldmia r2, {{s16-s23}}
        1:
        mov r12, r1
        ws_init \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s16, \mode
        ws_col s8, s9, s10, s11, s17, \mode
        ws_col s12, s13, s14, s15, s18, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s19, \mode
        ws_col s8, s9, s10, s11, s20, \mode
        ws_col s12, s13, s14, s15, s21, \mode
        vldmia r12!, {{s4-s11}}
        ws_col s4, s5, s6, s7, s22, \mode
        ws_col s8, s9, s10, s11, s23, \mode
        ws_next
        .endm
        .macro ws_cols_9 mode
        vldmia r2, {{s16-s24}}
        1:
        mov r12, r1
        ws_init \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s16, \mode
        ws_col s8, s9, s10, s11, s17, \mode
        ws_col s12, s13, s14, s15, s18, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s19, \mode
        ws_col s8, s9, s10, s11, s20, \mode
        ws_col s12, s13, s14, s15, s21, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s22, \mode
        ws_col s8, s9, s10, s11, s23, \mode
        ws_col s12, s13, s14, s15, s24, \mode
        ws_next
        .endm
        .macro ws_cols_10 mode
        vldmia r2, {{s16-s25}}
        1:
        mov r12, r1
        ws_init \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s16, \mode
        ws_col s8, s9, s10, s11, s17, \mode
        ws_col s12, s13, s14, s15, s18, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s19, \mode
        ws_col s8, s9, s10, s11, s20, \mode
        ws_col s12, s13, s14, s15, s21, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s22, \mode
        ws_col s8, s9, s10, s11, s23, \mode
        ws_col s12, s13, s14, s15, s24, \mode
        vldmia r12!, {{s4-s7}}
        ws_col s4, s5, s6, s7, s25, \mode
        ws_next
        .endm
        .macro ws_cols_11 mode
        vldmia r2, {{s16-s26}}
        1:
        mov r12, r1
        ws_init \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s16, \mode
        ws_col s8, s9, s10, s11, s17, \mode
        ws_col s12, s13, s14, s15, s18, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s19, \mode
        ws_col s8, s9, s10, s11, s20, \mode
        ws_col s12, s13, s14, s15, s21, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s22, \mode
        ws_col s8, s9, s10, s11, s23, \mode
        ws_col s12, s13, s14, s15, s24, \mode
        vldmia r12!, {{s4-s11}}
        ws_col s4, s5, s6, s7, s25, \mode
        ws_col s8, s9, s10, s11, s26, \mode
        ws_next
        .endm
        .macro ws_cols_12 mode
        vldmia r2, {{s16-s27}}
        1:
        mov r12, r1
        ws_init \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s16, \mode
        ws_col s8, s9, s10, s11, s17, \mode
        ws_col s12, s13, s14, s15, s18, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s19, \mode
        ws_col s8, s9, s10, s11, s20, \mode
        ws_col s12, s13, s14, s15, s21, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s22, \mode
        ws_col s8, s9, s10, s11, s23, \mode
        ws_col s12, s13, s14, s15, s24, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s25, \mode
        ws_col s8, s9, s10, s11, s26, \mode
        ws_col s12, s13, s14, s15, s27, \mode
        ws_next
        .endm
        .macro ws_cols_13 mode
        vldmia r2, {{s16-s28}}
        1:
        mov r12, r1
        ws_init \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s16, \mode
        ws_col s8, s9, s10, s11, s17, \mode
        ws_col s12, s13, s14, s15, s18, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s19, \mode
        ws_col s8, s9, s10, s11, s20, \mode
        ws_col s12, s13, s14, s15, s21, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s22, \mode
        ws_col s8, s9, s10, s11, s23, \mode
        ws_col s12, s13, s14, s15, s24, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s25, \mode
        ws_col s8, s9, s10, s11, s26, \mode
        ws_col s12, s13, s14, s15, s27, \mode
        vldmia r12!, {{s4-s7}}
        ws_col s4, s5, s6, s7, s28, \mode
        ws_next
        .endm
        .macro ws_cols_14 mode
        vldmia r2, {{s16-s29}}
        1:
        mov r12, r1
        ws_init \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s16, \mode
        ws_col s8, s9, s10, s11, s17, \mode
        ws_col s12, s13, s14, s15, s18, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s19, \mode
        ws_col s8, s9, s10, s11, s20, \mode
        ws_col s12, s13, s14, s15, s21, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s22, \mode
        ws_col s8, s9, s10, s11, s23, \mode
        ws_col s12, s13, s14, s15, s24, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s25, \mode
        ws_col s8, s9, s10, s11, s26, \mode
        ws_col s12, s13, s14, s15, s27, \mode
        vldmia r12!, {{s4-s11}}
        ws_col s4, s5, s6, s7, s28, \mode
        ws_col s8, s9, s10, s11, s29, \mode
        ws_next
        .endm
        .macro ws_cols_15 mode
        vldmia r2, {{s16-s30}}
        1:
        mov r12, r1
        ws_init \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s16, \mode
        ws_col s8, s9, s10, s11, s17, \mode
        ws_col s12, s13, s14, s15, s18, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s19, \mode
        ws_col s8, s9, s10, s11, s20, \mode
        ws_col s12, s13, s14, s15, s21, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s22, \mode
        ws_col s8, s9, s10, s11, s23, \mode
        ws_col s12, s13, s14, s15, s24, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s25, \mode
        ws_col s8, s9, s10, s11, s26, \mode
        ws_col s12, s13, s14, s15, s27, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s28, \mode
        ws_col s8, s9, s10, s11, s29, \mode
        ws_col s12, s13, s14, s15, s30, \mode
        ws_next
        .endm
        .macro ws_cols_16 mode
        vldmia r2, {{s16-s31}}
        1:
        mov r12, r1
        ws_init \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s16, \mode
        ws_col s8, s9, s10, s11, s17, \mode
        ws_col s12, s13, s14, s15, s18, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s19, \mode
        ws_col s8, s9, s10, s11, s20, \mode
        ws_col s12, s13, s14, s15, s21, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s22, \mode
        ws_col s8, s9, s10, s11, s23, \mode
        ws_col s12, s13, s14, s15, s24, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s25, \mode
        ws_col s8, s9, s10, s11, s26, \mode
        ws_col s12, s13, s14, s15, s27, \mode
        vldmia r12!, {{s4-s15}}
        ws_col s4, s5, s6, s7, s28, \mode
        ws_col s8, s9, s10, s11, s29, \mode
        ws_col s12, s13, s14, s15, s30, \mode
        vldmia r12!, {{s4-s7}}
        ws_col s4, s5, s6, s7, s31, \mode
        ws_next
        .endm
        ",
        r"
        push {{r4-r7, lr}}
        vpush {{s16-s31}}
        ldm r0, {{r1-r7}}
        tbh [pc, r6, lsl #1]
        .Lws_table:
        .hword (.Lws_v1_0 - .Lws_table) / 2
        .hword (.Lws_v2_0 - .Lws_table) / 2
        .hword (.Lws_v3_0 - .Lws_table) / 2
        .hword (.Lws_v4_0 - .Lws_table) / 2
        .hword (.Lws_v5_0 - .Lws_table) / 2
        .hword (.Lws_v6_0 - .Lws_table) / 2
        .hword (.Lws_v7_0 - .Lws_table) / 2
        .hword (.Lws_v8_0 - .Lws_table) / 2
        .hword (.Lws_v9_0 - .Lws_table) / 2
        .hword (.Lws_v10_0 - .Lws_table) / 2
        .hword (.Lws_v11_0 - .Lws_table) / 2
        .hword (.Lws_v12_0 - .Lws_table) / 2
        .hword (.Lws_v13_0 - .Lws_table) / 2
        .hword (.Lws_v14_0 - .Lws_table) / 2
        .hword (.Lws_v15_0 - .Lws_table) / 2
        .hword (.Lws_v16_0 - .Lws_table) / 2
        .hword (.Lws_v1_1 - .Lws_table) / 2
        .hword (.Lws_v2_1 - .Lws_table) / 2
        .hword (.Lws_v3_1 - .Lws_table) / 2
        .hword (.Lws_v4_1 - .Lws_table) / 2
        .hword (.Lws_v5_1 - .Lws_table) / 2
        .hword (.Lws_v6_1 - .Lws_table) / 2
        .hword (.Lws_v7_1 - .Lws_table) / 2
        .hword (.Lws_v8_1 - .Lws_table) / 2
        .hword (.Lws_v9_1 - .Lws_table) / 2
        .hword (.Lws_v10_1 - .Lws_table) / 2
        .hword (.Lws_v11_1 - .Lws_table) / 2
        .hword (.Lws_v12_1 - .Lws_table) / 2
        .hword (.Lws_v13_1 - .Lws_table) / 2
        .hword (.Lws_v14_1 - .Lws_table) / 2
        .hword (.Lws_v15_1 - .Lws_table) / 2
        .hword (.Lws_v16_1 - .Lws_table) / 2
        .hword (.Lws_v1_2 - .Lws_table) / 2
        .hword (.Lws_v2_2 - .Lws_table) / 2
        .hword (.Lws_v3_2 - .Lws_table) / 2
        .hword (.Lws_v4_2 - .Lws_table) / 2
        .hword (.Lws_v5_2 - .Lws_table) / 2
        .hword (.Lws_v6_2 - .Lws_table) / 2
        .hword (.Lws_v7_2 - .Lws_table) / 2
        .hword (.Lws_v8_2 - .Lws_table) / 2
        .hword (.Lws_v9_2 - .Lws_table) / 2
        .hword (.Lws_v10_2 - .Lws_table) / 2
        .hword (.Lws_v11_2 - .Lws_table) / 2
        .hword (.Lws_v12_2 - .Lws_table) / 2
        .hword (.Lws_v13_2 - .Lws_table) / 2
        .hword (.Lws_v14_2 - .Lws_table) / 2
        .hword (.Lws_v15_2 - .Lws_table) / 2
        .hword (.Lws_v16_2 - .Lws_table) / 2
        .Lws_v1_0: ws_cols_1 0
        .Lws_v2_0: ws_cols_2 0
        .Lws_v3_0: ws_cols_3 0
        .Lws_v4_0: ws_cols_4 0
        .Lws_v5_0: ws_cols_5 0
        .Lws_v6_0: ws_cols_6 0
        .Lws_v7_0: ws_cols_7 0
        .Lws_v8_0: ws_cols_8 0
        .Lws_v9_0: ws_cols_9 0
        .Lws_v10_0: ws_cols_10 0
        .Lws_v11_0: ws_cols_11 0
        .Lws_v12_0: ws_cols_12 0
        .Lws_v13_0: ws_cols_13 0
        .Lws_v14_0: ws_cols_14 0
        .Lws_v15_0: ws_cols_15 0
        .Lws_v16_0: ws_cols_16 0
        .Lws_v1_1: ws_cols_1 1
        .Lws_v2_1: ws_cols_2 1
        .Lws_v3_1: ws_cols_3 1
        .Lws_v4_1: ws_cols_4 1
        .Lws_v5_1: ws_cols_5 1
        .Lws_v6_1: ws_cols_6 1
        .Lws_v7_1: ws_cols_7 1
        .Lws_v8_1: ws_cols_8 1
        .Lws_v9_1: ws_cols_9 1
        .Lws_v10_1: ws_cols_10 1
        .Lws_v11_1: ws_cols_11 1
        .Lws_v12_1: ws_cols_12 1
        .Lws_v13_1: ws_cols_13 1
        .Lws_v14_1: ws_cols_14 1
        .Lws_v15_1: ws_cols_15 1
        .Lws_v16_1: ws_cols_16 1
        .Lws_v1_2: ws_cols_1 2
        .Lws_v2_2: ws_cols_2 2
        .Lws_v3_2: ws_cols_3 2
        .Lws_v4_2: ws_cols_4 2
        .Lws_v5_2: ws_cols_5 2
        .Lws_v6_2: ws_cols_6 2
        .Lws_v7_2: ws_cols_7 2
        .Lws_v8_2: ws_cols_8 2
        .Lws_v9_2: ws_cols_9 2
        .Lws_v10_2: ws_cols_10 2
        .Lws_v11_2: ws_cols_11 2
        .Lws_v12_2: ws_cols_12 2
        .Lws_v13_2: ws_cols_13 2
        .Lws_v14_2: ws_cols_14 2
        .Lws_v15_2: ws_cols_15 2
        .Lws_v16_2: ws_cols_16 2
        .Lws_done:
        vpop {{s16-s31}}
        pop {{r4-r7, pc}}
        .purgem ws_col
        .purgem ws_init
        .purgem ws_next
        .purgem ws_cols_1
        .purgem ws_cols_2
        .purgem ws_cols_3
        .purgem ws_cols_4
        .purgem ws_cols_5
        .purgem ws_cols_6
        .purgem ws_cols_7
        .purgem ws_cols_8
        .purgem ws_cols_9
        .purgem ws_cols_10
        .purgem ws_cols_11
        .purgem ws_cols_12
        .purgem ws_cols_13
        .purgem ws_cols_14
        .purgem ws_cols_15
        .purgem ws_cols_16
        ",
    )
}

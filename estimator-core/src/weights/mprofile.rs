//! The Cortex-M (FPv4/FPv5, s0-s31) matrix kernel: the scalar summation order of [`super`],
//! with the input in registers and each row's weights fetched by multi-register loads.
//!
//! Every row's sum is `((a0 + a1) + (a2 + a3)) + tail`, then `+ bias` (and `out + that` for the
//! accumulating form), lane `k` taking elements `k, k + 4, ...` in order, exactly as the
//! portable code. `VMLA.F32` is the unfused multiply-accumulate (the product is rounded, then
//! the sum), so it has the bits of `acc + w * x`. The lane accumulators start from the first
//! products instead of `0 + p`; that changes only the sign of a zero lane sum, which the tail
//! (starting at `+0.0`, so never `-0.0`) then absorbs, as in the SSE kernel.
//!
//! Registers: `x` in s16-s31, sixteen values (a *chunk* of four blocks) at a time; the lane
//! accumulators in s0-s3; a row's weights of one chunk in s4-s15 (`VLDM`, up to 12 at a
//! time). A row longer than one chunk (more than 16 + 3 values) keeps its lane sums on the
//! stack between chunks, for groups of up to 16 rows. Every loop is straight-line code per
//! (blocks in the chunk, first chunk, last chunk, tail length, store or add): 68 loops from
//! the assembler macros below, picked once per chunk by a table branch.

/// The kernel's arguments, read with one `LDM` (the field order is the assembly's).
#[repr(C)]
struct Job {
    w: *const f32,
    x: *const f32,
    b: *const f32,
    out: *mut f32,
    rows: usize,
    n: usize,
    add: usize,
}

/// `out[r] = dot(w_r, x) + b[r]` (or `out[r] += ...` when `add`) for the rows that `out`,
/// `b` and `w` (row-major, `x.len()` values a row) all cover; returns that row count. Rows of
/// fewer than 4 values are left to the portable code (returns 0).
#[inline(always)]
pub(super) fn affine_rows(add: bool, w: &[f32], b: &[f32], x: &[f32], out: &mut [f32]) -> usize {
    let n = x.len();
    if n < 4 {
        return 0;
    }
    let rows = out.len().min(b.len()).min(w.len() / n);
    if rows == 0 {
        return 0;
    }
    let job = Job {
        w: w.as_ptr(),
        x: x.as_ptr(),
        b: b.as_ptr(),
        out: out.as_mut_ptr(),
        rows,
        n,
        add: usize::from(add),
    };
    // SAFETY: the kernel reads `rows * n` values of `w`, `rows` of `b` and `n` of `x`, and
    // reads and writes `rows` of `out`, all within the slices (`rows` is bounded by each),
    // through word-aligned pointers (f32 slices). It follows the AAPCS-VFP calling
    // convention (r4-r11 and s16-s31 saved and restored) and keeps its stack frame (388
    // bytes) balanced.
    unsafe { affine_kernel(&job) };
    rows
}

/// The kernel (see the module docs). Stack frame: 256 bytes of lane sums (16 rows x 4), then
/// at `sp + 256`: x, the group's first row, rows left, whole blocks per row `nb`, tail length,
/// 64 x chunks (the end of the chunk offsets), the tail's x.
///
/// In the row loops: r2 the lane-sum walker, r3 the bias, r4 the output, r5 `add`, r6 the row
/// stride (bytes), r8 zero, r9 the chunk's byte offset in a row, r10 the rows of the group,
/// r11 rows left in the group, r12 the weights walker, lr the row start.
#[unsafe(naked)]
unsafe extern "C" fn affine_kernel(job: *const Job) {
    core::arch::naked_asm!(
        // The FPU for the assembler (a naked function's text is assembled apart from the
        // target's features); single-precision VFPv4 is common to the M4F, M7 and M33.
        ".fpu fpv4-sp-d16",
        // Four lanes of one block: the first block of a row multiplies, the others accumulate.
        r"
        .macro ws_mac4 first, w0, w1, w2, w3, x0, x1, x2, x3
        .if \first
        vmul.f32 s0, \w0, \x0
        vmul.f32 s1, \w1, \x1
        vmul.f32 s2, \w2, \x2
        vmul.f32 s3, \w3, \x3
        .else
        vmla.f32 s0, \w0, \x0
        vmla.f32 s1, \w1, \x1
        vmla.f32 s2, \w2, \x2
        vmla.f32 s3, \w3, \x3
        .endif
        .endm
        ",
        // One row's `nbk` blocks of the chunk, weights in order from r12.
        r"
        .macro ws_blocks nbk, first
        .if \nbk == 1
        vldmia r12!, {{s4-s7}}
        ws_mac4 \first, s4, s5, s6, s7, s16, s17, s18, s19
        .elseif \nbk == 2
        vldmia r12!, {{s4-s11}}
        ws_mac4 \first, s4, s5, s6, s7, s16, s17, s18, s19
        ws_mac4 0, s8, s9, s10, s11, s20, s21, s22, s23
        .else
        vldmia r12!, {{s4-s15}}
        ws_mac4 \first, s4, s5, s6, s7, s16, s17, s18, s19
        ws_mac4 0, s8, s9, s10, s11, s20, s21, s22, s23
        ws_mac4 0, s12, s13, s14, s15, s24, s25, s26, s27
        .if \nbk == 4
        vldmia r12!, {{s4-s7}}
        ws_mac4 0, s4, s5, s6, s7, s28, s29, s30, s31
        .endif
        .endif
        .endm
        ",
        // The end of a row: the fixed combine, the tail (`+0.0`, then one product per tail
        // value, x from xt0.. or, with xtmem, from memory), the bias, the store or add.
        r"
        .macro ws_finish rem, xt0, xt1, xt2, xtmem, add
        vadd.f32 s0, s0, s1
        vadd.f32 s2, s2, s3
        vadd.f32 s0, s0, s2
        vmov s8, r8
        .if \rem
        .if \xtmem
        ldr r0, [sp, #280]
        .if \rem == 1
        vldmia r0, {{s12}}
        .elseif \rem == 2
        vldmia r0, {{s12-s13}}
        .else
        vldmia r0, {{s12-s14}}
        .endif
        .endif
        .if \rem == 1
        vldmia r12!, {{s4}}
        .elseif \rem == 2
        vldmia r12!, {{s4-s5}}
        .else
        vldmia r12!, {{s4-s6}}
        .endif
        vmla.f32 s8, s4, \xt0
        .if \rem > 1
        vmla.f32 s8, s5, \xt1
        .endif
        .if \rem > 2
        vmla.f32 s8, s6, \xt2
        .endif
        .endif
        vadd.f32 s0, s0, s8
        vldmia r3!, {{s9}}
        vadd.f32 s0, s0, s9
        .if \add
        vldr s10, [r4]
        vadd.f32 s0, s10, s0
        .endif
        vstmia r4!, {{s0}}
        .endm
        ",
        // One chunk over the group's rows: x (and, in a last chunk of at most 3 blocks, the
        // tail's x right after it) up to register xend, then the row loop. A row of one
        // chunk ends where the next begins, so r12 just runs on.
        r"
        .macro ws_chunk nbk, first, last, rem, xend, xt0, xt1, xt2, xtmem, add
        ldr r0, [sp, #256]
        add r0, r0, r9
        vldmia r0, {{s16-\xend}}
        .if (\first + \last) == 2
        mov r12, lr
        .endif
        1:
        .if (\first + \last) != 2
        add r12, lr, r9
        .endif
        .if \first == 0
        vldmia r2!, {{s0-s3}}
        .endif
        ws_blocks \nbk, \first
        .if \last
        ws_finish \rem, \xt0, \xt1, \xt2, \xtmem, \add
        .else
        vstmia r2!, {{s0-s3}}
        .endif
        .if (\first + \last) != 2
        add lr, lr, r6
        .endif
        subs r11, r11, #1
        bne 1b
        .if (\first + \last) == 2
        mov lr, r12
        .endif
        b .Lws_chunk_next
        .endm
        ",
        // The table's entries and the loops, once per form: `add` 0 stores, 1 accumulates
        // (34 further on). Order: 0, 1 the full chunks before the last (first, later); then
        // the last chunk at 2 + 16 first + 4 (blocks - 1) + tail length.
        r"
        .macro ws_entries add
        .hword (.Lws_c0_\add - .Lws_table) / 2, (.Lws_c1_\add - .Lws_table) / 2
        .hword (.Lws_c2_\add - .Lws_table) / 2, (.Lws_c3_\add - .Lws_table) / 2
        .hword (.Lws_c4_\add - .Lws_table) / 2, (.Lws_c5_\add - .Lws_table) / 2
        .hword (.Lws_c6_\add - .Lws_table) / 2, (.Lws_c7_\add - .Lws_table) / 2
        .hword (.Lws_c8_\add - .Lws_table) / 2, (.Lws_c9_\add - .Lws_table) / 2
        .hword (.Lws_c10_\add - .Lws_table) / 2, (.Lws_c11_\add - .Lws_table) / 2
        .hword (.Lws_c12_\add - .Lws_table) / 2, (.Lws_c13_\add - .Lws_table) / 2
        .hword (.Lws_c14_\add - .Lws_table) / 2, (.Lws_c15_\add - .Lws_table) / 2
        .hword (.Lws_c16_\add - .Lws_table) / 2, (.Lws_c17_\add - .Lws_table) / 2
        .hword (.Lws_c18_\add - .Lws_table) / 2, (.Lws_c19_\add - .Lws_table) / 2
        .hword (.Lws_c20_\add - .Lws_table) / 2, (.Lws_c21_\add - .Lws_table) / 2
        .hword (.Lws_c22_\add - .Lws_table) / 2, (.Lws_c23_\add - .Lws_table) / 2
        .hword (.Lws_c24_\add - .Lws_table) / 2, (.Lws_c25_\add - .Lws_table) / 2
        .hword (.Lws_c26_\add - .Lws_table) / 2, (.Lws_c27_\add - .Lws_table) / 2
        .hword (.Lws_c28_\add - .Lws_table) / 2, (.Lws_c29_\add - .Lws_table) / 2
        .hword (.Lws_c30_\add - .Lws_table) / 2, (.Lws_c31_\add - .Lws_table) / 2
        .hword (.Lws_c32_\add - .Lws_table) / 2, (.Lws_c33_\add - .Lws_table) / 2
        .endm
        .macro ws_loops add
                .Lws_c0_\add: ws_chunk 4, 1, 0, 0, s31, s12, s13, s14, 0, \add
                .Lws_c1_\add: ws_chunk 4, 0, 0, 0, s31, s12, s13, s14, 0, \add
                .Lws_c2_\add: ws_chunk 1, 0, 1, 0, s19, s12, s13, s14, 0, \add
                .Lws_c3_\add: ws_chunk 1, 0, 1, 1, s20, s20, s21, s22, 0, \add
                .Lws_c4_\add: ws_chunk 1, 0, 1, 2, s21, s20, s21, s22, 0, \add
                .Lws_c5_\add: ws_chunk 1, 0, 1, 3, s22, s20, s21, s22, 0, \add
                .Lws_c6_\add: ws_chunk 2, 0, 1, 0, s23, s12, s13, s14, 0, \add
                .Lws_c7_\add: ws_chunk 2, 0, 1, 1, s24, s24, s25, s26, 0, \add
                .Lws_c8_\add: ws_chunk 2, 0, 1, 2, s25, s24, s25, s26, 0, \add
                .Lws_c9_\add: ws_chunk 2, 0, 1, 3, s26, s24, s25, s26, 0, \add
                .Lws_c10_\add: ws_chunk 3, 0, 1, 0, s27, s12, s13, s14, 0, \add
                .Lws_c11_\add: ws_chunk 3, 0, 1, 1, s28, s28, s29, s30, 0, \add
                .Lws_c12_\add: ws_chunk 3, 0, 1, 2, s29, s28, s29, s30, 0, \add
                .Lws_c13_\add: ws_chunk 3, 0, 1, 3, s30, s28, s29, s30, 0, \add
                .Lws_c14_\add: ws_chunk 4, 0, 1, 0, s31, s12, s13, s14, 0, \add
                .Lws_c15_\add: ws_chunk 4, 0, 1, 1, s31, s12, s13, s14, 1, \add
                .Lws_c16_\add: ws_chunk 4, 0, 1, 2, s31, s12, s13, s14, 1, \add
                .Lws_c17_\add: ws_chunk 4, 0, 1, 3, s31, s12, s13, s14, 1, \add
                .Lws_c18_\add: ws_chunk 1, 1, 1, 0, s19, s12, s13, s14, 0, \add
                .Lws_c19_\add: ws_chunk 1, 1, 1, 1, s20, s20, s21, s22, 0, \add
                .Lws_c20_\add: ws_chunk 1, 1, 1, 2, s21, s20, s21, s22, 0, \add
                .Lws_c21_\add: ws_chunk 1, 1, 1, 3, s22, s20, s21, s22, 0, \add
                .Lws_c22_\add: ws_chunk 2, 1, 1, 0, s23, s12, s13, s14, 0, \add
                .Lws_c23_\add: ws_chunk 2, 1, 1, 1, s24, s24, s25, s26, 0, \add
                .Lws_c24_\add: ws_chunk 2, 1, 1, 2, s25, s24, s25, s26, 0, \add
                .Lws_c25_\add: ws_chunk 2, 1, 1, 3, s26, s24, s25, s26, 0, \add
                .Lws_c26_\add: ws_chunk 3, 1, 1, 0, s27, s12, s13, s14, 0, \add
                .Lws_c27_\add: ws_chunk 3, 1, 1, 1, s28, s28, s29, s30, 0, \add
                .Lws_c28_\add: ws_chunk 3, 1, 1, 2, s29, s28, s29, s30, 0, \add
                .Lws_c29_\add: ws_chunk 3, 1, 1, 3, s30, s28, s29, s30, 0, \add
                .Lws_c30_\add: ws_chunk 4, 1, 1, 0, s31, s12, s13, s14, 0, \add
                .Lws_c31_\add: ws_chunk 4, 1, 1, 1, s31, s12, s13, s14, 1, \add
                .Lws_c32_\add: ws_chunk 4, 1, 1, 2, s31, s12, s13, s14, 1, \add
                .Lws_c33_\add: ws_chunk 4, 1, 1, 3, s31, s12, s13, s14, 1, \add
        .endm
        ",
        // Entry: save, read the job, derive nb, the tail, the chunk count.
        r"
        push {{r4-r11, lr}}
        vpush {{s16-s31}}
        sub sp, sp, #288
        ldm r0, {{r1-r7}}
        str r2, [sp, #256]
        str r1, [sp, #260]
        str r5, [sp, #264]
        lsrs r0, r6, #2
        str r0, [sp, #268]
        add r1, r2, r0, lsl #4
        str r1, [sp, #280]
        and r1, r6, #3
        str r1, [sp, #272]
        adds r0, r0, #3
        lsrs r0, r0, #2
        lsls r0, r0, #6
        str r0, [sp, #276]
        mov r5, r7
        lsls r6, r6, #2
        movs r8, #0
        ",
        // Groups of up to 16 rows (rows of one chunk keep no lane sums: one group of all);
        // per group, the chunks in order.
        r"
        .Lws_group:
        ldr r0, [sp, #264]
        cmp r0, #0
        beq .Lws_done
        mov r10, r0
        ldr r1, [sp, #276]
        cmp r1, #64
        bls .Lws_group_set
        cmp r10, #16
        it hi
        movhi r10, #16
        .Lws_group_set:
        subs r0, r0, r10
        str r0, [sp, #264]
        movs r9, #0
        .Lws_chunk:
        ldr lr, [sp, #260]
        mov r2, sp
        mov r11, r10
        ldr r0, [sp, #276]
        subs r0, r0, #64
        cmp r9, r0
        bne .Lws_not_last
        ldr r0, [sp, #268]
        sub r0, r0, r9, lsr #4
        subs r0, r0, #1
        ldr r1, [sp, #272]
        add r0, r1, r0, lsl #2
        adds r0, r0, #2
        cmp r9, #0
        it eq
        addeq r0, r0, #16
        b .Lws_dispatch
        .Lws_not_last:
        movs r0, #1
        cmp r9, #0
        it eq
        moveq r0, #0
        .Lws_dispatch:
        cmp r5, #0
        it ne
        addne r0, r0, #34
        tbh [pc, r0, lsl #1]
        .Lws_table:
        ws_entries 0
        ws_entries 1
        ",
        r"
        ws_loops 0
        ws_loops 1
        ",
        // After a chunk: the next one, or (the last done) the next group, whose first row is
        // where this group's last chunk left lr.
        r"
        .Lws_chunk_next:
        add r9, r9, #64
        ldr r0, [sp, #276]
        cmp r9, r0
        blo .Lws_chunk
        str lr, [sp, #260]
        b .Lws_group
        .Lws_done:
        add sp, sp, #288
        vpop {{s16-s31}}
        pop {{r4-r11, pc}}
        .purgem ws_mac4
        .purgem ws_blocks
        .purgem ws_finish
        .purgem ws_chunk
        .purgem ws_entries
        .purgem ws_loops
        ",
    )
}

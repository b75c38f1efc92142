//! The stored turbulence: NED components on the domain grid, periodic in north and east,
//! interpolated by a cubic B-spline in north and east and linearly in height.
//!
//! Why a B-spline: trilinear interpolation low-passes the turbulence between nodes (the 1-D
//! spectrum of the advected field lost 50 % of its power at half the Nyquist wavenumber). The
//! interpolating cubic B-spline (coefficients prefiltered so it passes through every node,
//! periodic like the field) on a grid refined twice by exact trigonometric interpolation keeps
//! it within 10 % there (measured in tests/atmosphere_fidelity.rs) at 4 x 4 x 2 loads per
//! sample. Height
//! stays linear: advection is horizontal, so the truth is sampled on its levels anyway.

use std::ops::Range;
use std::sync::Arc;

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};

use super::synth::transpose;

/// The B-spline lives on a grid this many times finer than the nodes in north and east, filled
/// by trigonometric (exact, periodic) interpolation: a cubic B-spline on the nodes themselves
/// still lost 14 % of the spectrum at half the Nyquist wavenumber.
const REFINE: usize = 2;

/// Turbulent velocity (u'_N, u'_E, u'_D) on `nx x ny x nz` points, already scaled per height.
///
/// Holds the node values and the periodic cubic B-spline coefficients of every level on the
/// grid refined `REFINE` times in north and east, with one ghost row before and two after (so interpolation never wraps an index);
/// heights run from 0 to `top` inclusive and are clamped outside. Levels are outermost, so the
/// four east neighbours of a sample are 64 contiguous bytes (each coefficient holds four `f32`,
/// the fourth zero), one or two cache lines, and a sample touches 8 to 16 lines (14 on average)
/// on two levels. Both arrays are allocated by `huge_page_vec`.
#[derive(Clone, Debug)]
pub struct TurbulenceGrid {
    nx: usize,
    ny: usize,
    nz: usize,
    x0: f64,
    y0: f64,
    inv_dx: f64,
    inv_dy: f64,
    inv_dz: f64,
    /// Periodic counts of refined cells and their inverses as floats, and the top level, for
    /// the hot path; `inv_dx`, `inv_dy` are per refined cell.
    nx_f: [f64; 2],
    ny_f: [f64; 2],
    top_f: f64,
    /// Node values, index (iz * nx + ix) * ny + iy.
    nodes: Vec<[f32; 3]>,
    /// B-spline coefficients on the refined grid with ghosts, index
    /// (iz * (REFINE nx + 3) + px + 1) * (REFINE ny + 3) + py + 1.
    coef: Vec<[f32; 4]>,
}

/// Grid geometry: sizes, the coordinates of point 0, spacings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridGeometry {
    /// Points along north (periodic).
    pub nx: usize,
    /// Points along east (periodic).
    pub ny: usize,
    /// Height levels.
    pub nz: usize,
    /// North coordinate of the first point, m.
    pub x0: f64,
    /// East coordinate of the first point, m.
    pub y0: f64,
    /// North spacing, m.
    pub dx: f64,
    /// East spacing, m.
    pub dy: f64,
    /// Height spacing, m.
    pub dz: f64,
}

impl GridGeometry {
    /// North coordinate of index `i`.
    pub fn north(&self, i: usize) -> f64 {
        self.x0 + i as f64 * self.dx
    }
    /// East coordinate of index `j`.
    pub fn east(&self, j: usize) -> f64 {
        self.y0 + j as f64 * self.dy
    }
    /// Height of level `k`.
    pub fn height(&self, k: usize) -> f64 {
        k as f64 * self.dz
    }
}

/// floor() for values well inside the i64 range, without a libm call.
#[inline(always)]
pub(crate) fn floor_i64(x: f64) -> i64 {
    let i = x as i64;
    if (i as f64) > x { i - 1 } else { i }
}

/// Cell index of a coordinate `u >= 0` measured in cells, at most `max`. Goes through i64:
/// converting f64 to usize directly costs about three times as many instructions on x86-64.
#[inline(always)]
pub(crate) fn cell_index(u: f64, max: usize) -> usize {
    (u as i64).clamp(0, max as i64) as usize
}

impl TurbulenceGrid {
    /// Builds the grid from `value(ix, iy, iz) -> [n, e, d]` evaluated on every domain point.
    pub fn from_fn(
        geom: GridGeometry,
        mut value: impl FnMut(usize, usize, usize) -> [f32; 3],
    ) -> Self {
        let GridGeometry { nx, ny, nz, .. } = geom;
        let mut nodes = huge_page_vec([0.0f32; 3], nx * ny * nz);
        for ix in 0..nx {
            for iy in 0..ny {
                for iz in 0..nz {
                    nodes[(iz * nx + ix) * ny + iy] = value(ix, iy, iz);
                }
            }
        }
        let (fx, fy) = (REFINE * nx, REFINE * ny);
        let (gx, gy) = (fx + 3, fy + 3);
        let mut coef = huge_page_vec([0.0f32; 4], gx * gy * nz);
        let mut refine = Refine::new(nx, ny);
        let mut plane = vec![Complex::new(0.0, 0.0); nx * ny];
        // The refined index behind each ghosted one: rows -1, fx, fx + 1 (and alike in east)
        // are periodic images.
        let ghosted = |f: usize| -> Vec<usize> { (0..f + 3).map(|g| (g + f - 1) % f).collect() };
        let (ghost_x, ghost_y) = (ghosted(fx), ghosted(fy));
        for (level, out) in nodes
            .chunks_exact(nx * ny)
            .zip(coef.chunks_exact_mut(gx * gy))
        {
            // The refinement maps real planes to real planes, so two components travel as the
            // real and imaginary parts of one complex plane: (n, e), then d.
            for pair in [[0, 1], [2, 3]] {
                for (p, v) in plane.iter_mut().zip(level) {
                    *p = Complex::new(v[pair[0]] as f64, v.get(pair[1]).map_or(0.0, |&x| x as f64));
                }
                let fine = refine.apply(&mut plane);
                for (&px, row) in ghost_x.iter().zip(out.chunks_exact_mut(gy)) {
                    for (&py, o) in ghost_y.iter().zip(row.iter_mut()) {
                        let f = fine[px * fy + py];
                        o[pair[0]] = f.re as f32;
                        if pair[1] < 3 {
                            o[pair[1]] = f.im as f32;
                        }
                    }
                }
            }
        }
        Self {
            nx,
            ny,
            nz,
            x0: geom.x0,
            y0: geom.y0,
            inv_dx: REFINE as f64 / geom.dx,
            inv_dy: REFINE as f64 / geom.dy,
            inv_dz: 1.0 / geom.dz,
            nx_f: [fx as f64, 1.0 / fx as f64],
            ny_f: [fy as f64, 1.0 / fy as f64],
            top_f: (nz - 1) as f64,
            nodes,
            coef,
        }
    }

    /// The stored value at a domain grid point, `[n, e, d]`.
    pub fn at(&self, ix: usize, iy: usize, iz: usize) -> [f32; 3] {
        self.nodes[(iz * self.nx + ix) * self.ny + iy]
    }

    /// Interpolation at (north, east, height): cubic B-spline in north and east (periodic),
    /// linear in height (clamped).
    #[inline(always)]
    pub fn sample(&self, north: f64, east: f64, height: f64) -> [f64; 3] {
        let v = self.interpolate(&self.locate(north, east, height));
        [v[0] as f64, v[1] as f64, v[2] as f64]
    }

    /// The cell holding (north, east, height) and the fractions inside it: the index arithmetic
    /// of [`Self::sample`], separated so a batch can locate many points before it loads any
    /// (their memory accesses then overlap).
    #[inline(always)]
    pub fn locate(&self, north: f64, east: f64, height: f64) -> CellPoint {
        let (ix, fx) = wrap((north - self.x0) * self.inv_dx, self.nx_f, REFINE * self.nx);
        let (iy, fy) = wrap((east - self.y0) * self.inv_dy, self.ny_f, REFINE * self.ny);
        let u = (height * self.inv_dz).clamp(0.0, self.top_f);
        // Keep iz + 1 inside the grid; at the top level fz becomes 1.
        let iz = cell_index(u, self.nz.saturating_sub(2));
        // The 4 x 4 coefficients of the cell start one row before it: ghost index ix - 1 + 1.
        CellPoint {
            base: (iz * (REFINE * self.nx + 3) + ix) * (REFINE * self.ny + 3) + iy,
            frac: [fx as f32, fy as f32, (u - iz as f64) as f32],
        }
    }

    /// Asks the memory system for the coefficient lines [`Self::interpolate`] will read at `p`,
    /// without waiting for them: a batch issues this for many points before it interpolates
    /// any, so their cache misses overlap (random points over the 35 MB of coefficients miss
    /// on nearly every line; this doubled the batch throughput). A hint only: no effect on
    /// any value.
    #[inline(always)]
    pub fn prefetch(&self, p: &CellPoint) {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
            let gy = REFINE * self.ny + 3;
            let level = (REFINE * self.nx + 3) * gy;
            let first = self.coef.as_ptr().wrapping_add(p.base);
            for i in 0..4 {
                let row = first.wrapping_add(i * gy);
                // A row of four coefficients spans at most two lines: its first and last.
                for tap in [row, row.wrapping_add(3)] {
                    for line in [tap, tap.wrapping_add(level)] {
                        // SAFETY: a prefetch is a hint that never faults and reads nothing
                        // into the program, whatever the address (computed with wrapping
                        // arithmetic, never dereferenced).
                        unsafe { _mm_prefetch::<_MM_HINT_T0>(line.cast::<i8>()) };
                    }
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = p;
    }

    /// Interpolation inside a located cell: `[n, e, d, 0]`.
    #[inline(always)]
    pub fn interpolate(&self, p: &CellPoint) -> [f32; 4] {
        let [fx, fy, fz] = p.frac;
        let (wx, wy) = (bspline_weights(fx), bspline_weights(fy));
        let gy = REFINE * self.ny + 3;
        let level = (REFINE * self.nx + 3) * gy;
        let mut out = [0.0f32; 4];
        for (i, &wxi) in wx.iter().enumerate() {
            // The four east neighbours on this level and the one above, each contiguous.
            let c = p.base + i * gy;
            let (Some(lo), Some(hi)) = (
                self.coef.get(c..c + 4),
                self.coef.get(c + level..c + level + 4),
            ) else {
                continue;
            };
            let mut col = [0.0f32; 4];
            for ((&wyj, &a), &b) in wy.iter().zip(lo).zip(hi) {
                let v = lerp4(a, b, fz);
                for k in 0..4 {
                    col[k] += wyj * v[k];
                }
            }
            for k in 0..4 {
                out[k] += wxi * col[k];
            }
        }
        out
    }
}

/// `len` copies of the all-zero `zero`, the whole 2 MiB pages of which the kernel is asked to
/// back with transparent huge pages before anything is written. The coefficients are read at
/// random: with 4 KiB pages nearly every sample also missed the TLB (huge pages gave 1.4x on
/// random points) and a tenth of the synthesis went to page faults. A request only: where it
/// is refused or unsupported the pages are ordinary, and no value depends on it.
fn huge_page_vec<T: Clone>(zero: T, len: usize) -> Vec<T> {
    // A zero element makes this a calloc: pages stay untouched until the advice is given.
    let mut v = vec![zero; len];
    #[cfg(target_os = "linux")]
    {
        const HUGE_PAGE: usize = 2 << 20;
        let first = v.as_mut_ptr().cast::<u8>();
        let start = first.addr();
        let end = start + len * size_of::<T>();
        let (lo, hi) = (
            start.next_multiple_of(HUGE_PAGE),
            end / HUGE_PAGE * HUGE_PAGE,
        );
        if hi > lo {
            // SAFETY: [lo, hi) lies inside the allocation `v` owns; MADV_HUGEPAGE changes how
            // its pages are backed, never their contents. A refusal changes nothing.
            let _ = unsafe {
                rustix::mm::madvise(
                    first.wrapping_add(lo - start).cast(),
                    hi - lo,
                    rustix::mm::Advice::LinuxHugepage,
                )
            };
        }
    }
    v
}

/// The cubic B-spline weights of the four coefficients around a point at fraction `f` of its
/// cell (coefficients at -1, 0, 1, 2): they sum to one.
#[inline(always)]
fn bspline_weights(f: f32) -> [f32; 4] {
    let g = 1.0 - f;
    let f2 = f * f;
    let f3 = f2 * f;
    const SIXTH: f32 = 1.0 / 6.0;
    [
        g * g * g * SIXTH,
        (3.0 * f3 - 6.0 * f2 + 4.0) * SIXTH,
        (-3.0 * f3 + 3.0 * f2 + 3.0 * f + 1.0) * SIXTH,
        f3 * SIXTH,
    ]
}

/// Separable 2-D FFTs of an `n0 x n1` plane (index i0 * n1 + i1), unnormalised. Both passes
/// run as batches over contiguous lines: the plane is transposed for the pass along i0 (a
/// column walk with a stride of n1 points missed the L1 cache on every load).
struct Fft2 {
    n: [usize; 2],
    fwd: [Arc<dyn Fft<f64>>; 2],
    inv: [Arc<dyn Fft<f64>>; 2],
    transposed: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
}

impl Fft2 {
    fn new(planner: &mut FftPlanner<f64>, n0: usize, n1: usize) -> Self {
        let fwd = [planner.plan_fft_forward(n0), planner.plan_fft_forward(n1)];
        let inv = [planner.plan_fft_inverse(n0), planner.plan_fft_inverse(n1)];
        let scratch = fwd
            .iter()
            .chain(&inv)
            .map(|p| p.get_inplace_scratch_len())
            .max()
            .unwrap_or(0);
        Self {
            n: [n0, n1],
            fwd,
            inv,
            transposed: vec![Complex::new(0.0, 0.0); n0 * n1],
            scratch: vec![Complex::new(0.0, 0.0); scratch],
        }
    }

    /// Transforms `plane` in place. Only the lines i0 in `live` may be non-zero on entry (the
    /// others are skipped in the first pass: their transform is zero).
    fn process(&mut self, plane: &mut [Complex<f64>], forward: bool, live: [Range<usize>; 2]) {
        let [n0, n1] = self.n;
        let plans = if forward { &self.fwd } else { &self.inv };
        for rows in live {
            if let Some(lines) = plane.get_mut(rows.start * n1..rows.end * n1) {
                plans[1].process_with_scratch(lines, &mut self.scratch);
            }
        }
        transpose(plane, &mut self.transposed, n0, n1);
        plans[0].process_with_scratch(&mut self.transposed, &mut self.scratch);
        transpose(&self.transposed, plane, n1, n0);
    }
}

/// Turns the node values of a periodic `nx x ny` plane (index ix * ny + iy) into the cubic
/// B-spline coefficients on the grid refined [`REFINE`] times: in wave space, the spectrum is
/// zero-padded (exact trigonometric interpolation of the periodic field; a Nyquist coefficient
/// is split between +k and -k so the refined field stays real) and divided by the B-spline's
/// sampled transfer (4 + 2 cos theta) / 6 per axis (never below 1/3).
struct Refine {
    n: [usize; 2],
    coarse: Fft2,
    fine: Fft2,
    spectrum: Vec<Complex<f64>>,
    /// 1 / transfer of the B-spline per refined wavenumber, north and east.
    inv_transfer: [Vec<f64>; 2],
}

impl Refine {
    fn new(nx: usize, ny: usize) -> Self {
        let mut planner = FftPlanner::new();
        let (fx, fy) = (REFINE * nx, REFINE * ny);
        Self {
            n: [nx, ny],
            coarse: Fft2::new(&mut planner, nx, ny),
            fine: Fft2::new(&mut planner, fx, fy),
            spectrum: vec![Complex::new(0.0, 0.0); fx * fy],
            inv_transfer: [fx, fy].map(|n| {
                (0..n)
                    .map(|m| {
                        let theta = 2.0 * std::f64::consts::PI * m as f64 / n as f64;
                        6.0 / (4.0 + 2.0 * theta.cos())
                    })
                    .collect()
            }),
        }
    }

    /// `plane` (coarse node values) in, coefficients of the fine plane out (index
    /// px * REFINE ny + py).
    fn apply(&mut self, plane: &mut [Complex<f64>]) -> &[Complex<f64>] {
        let [nx, ny] = self.n;
        let (fx, fy) = (REFINE * nx, REFINE * ny);
        self.coarse.process(plane, true, [0..nx, 0..0]);
        self.spectrum.fill(Complex::new(0.0, 0.0));
        let targets = |m: usize, n: usize, f: usize| -> ([usize; 2], usize, f64) {
            if 2 * m == n {
                ([m, f - m], 2, 0.5)
            } else if 2 * m < n {
                ([m, 0], 1, 1.0)
            } else {
                ([f - (n - m), 0], 1, 1.0)
            }
        };
        for mx in 0..nx {
            let (tx, cx, wx) = targets(mx, nx, fx);
            for my in 0..ny {
                let (ty, cy, wy) = targets(my, ny, fy);
                let v = plane[mx * ny + my] * (wx * wy);
                for &px in &tx[..cx] {
                    for &py in &ty[..cy] {
                        self.spectrum[px * fy + py] += v;
                    }
                }
            }
        }
        let scale = 1.0 / (nx * ny) as f64;
        let [tx, ty] = &self.inv_transfer;
        for (row, &wx) in self.spectrum.chunks_exact_mut(fy).zip(tx) {
            for (v, &wy) in row.iter_mut().zip(ty) {
                *v *= scale * wx * wy;
            }
        }
        // Rows px in (nx / 2, fx - nx / 2) hold the zero padding.
        self.fine
            .process(&mut self.spectrum, false, [0..nx / 2 + 1, fx - nx / 2..fx]);
        &self.spectrum
    }
}

/// A point located in the grid: the index of its cell's lowest corner and the fractions
/// (north, east, height) inside the cell.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CellPoint {
    base: usize,
    frac: [f32; 3],
}

/// Lane-wise a + f (b - a): one SSE multiply-add pair for all four lanes.
#[inline(always)]
fn lerp4(a: [f32; 4], b: [f32; 4], f: f32) -> [f32; 4] {
    let mut out = [0.0f32; 4];
    for k in 0..4 {
        out[k] = a[k] + f * (b[k] - a[k]);
    }
    out
}

/// Periodic cell index and fraction of coordinate `u` (in cells from point 0) on an axis of
/// `n` cells; `n_f` is `[n, 1 / n]` as floats.
#[inline(always)]
fn wrap(u: f64, n_f: [f64; 2], n: usize) -> (usize, f64) {
    let q = floor_i64(u * n_f[1]);
    let r = u - q as f64 * n_f[0];
    // Rounding can leave r at nf (or, for NaN, anything): the index is clamped.
    let i = cell_index(r, n - 1);
    (i, (r - i as f64).clamp(0.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geom() -> GridGeometry {
        GridGeometry {
            nx: 4,
            ny: 5,
            nz: 3,
            x0: -2.0,
            y0: -2.5,
            dx: 1.0,
            dy: 1.0,
            dz: 2.0,
        }
    }

    #[test]
    fn huge_page_vec_is_zeroed_and_sized() {
        // Larger than two huge pages, so an aligned interior exists and is advised.
        let v = huge_page_vec([0.0f32; 4], 3 << 18);
        assert_eq!(v.len(), 3 << 18);
        assert!(v.iter().all(|c| *c == [0.0; 4]));
    }

    #[test]
    fn reproduces_grid_points_and_wraps() {
        let g = geom();
        let grid = TurbulenceGrid::from_fn(g, |i, j, k| [i as f32, j as f32, k as f32 * 10.0]);
        for i in 0..g.nx {
            for j in 0..g.ny {
                for k in 0..g.nz {
                    let s = grid.sample(g.north(i), g.east(j), g.height(k));
                    let want = [i as f64, j as f64, k as f64 * 10.0];
                    for c in 0..3 {
                        assert!((s[c] - want[c]).abs() < 1e-5, "{s:?} vs {want:?}");
                    }
                    assert_eq!(grid.at(i, j, k), [i as f32, j as f32, k as f32 * 10.0]);
                    // One period away in north and east is the same point.
                    let w = grid.sample(g.north(i) + 4.0 * 3.0, g.east(j) - 5.0, g.height(k));
                    for c in 0..3 {
                        assert!((w[c] - s[c]).abs() < 1e-5, "{w:?} vs {s:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn interpolates_smooth_fields_between_nodes_and_clamps_height() {
        // A periodic wave of 2 cells in 16: the B-spline follows it between nodes (trilinear
        // would miss it by 1 - cos(pi / 8) = 8 % at mid-cell).
        let g = GridGeometry {
            nx: 16,
            ny: 16,
            ..geom()
        };
        let wave = |u: f64| (2.0 * std::f64::consts::PI * u / 16.0).sin();
        let grid = TurbulenceGrid::from_fn(g, |i, j, k| {
            [wave(i as f64) as f32, wave(j as f64) as f32, k as f32]
        });
        for u in [0.5, 3.25, 7.5, 15.5] {
            let s = grid.sample(g.x0 + u, g.y0 + u, 1.0);
            assert!((s[0] - wave(u)).abs() < 2e-3, "north {u}: {}", s[0]);
            assert!((s[1] - wave(u)).abs() < 2e-3, "east {u}: {}", s[1]);
            assert!((s[2] - 0.5).abs() < 1e-6, "height: {}", s[2]);
        }
        assert!(grid.sample(0.0, 0.0, -5.0)[2].abs() < 1e-6);
        assert!((grid.sample(0.0, 0.0, 50.0)[2] - 2.0).abs() < 1e-6);
        // A constant field is reproduced everywhere.
        let flat = TurbulenceGrid::from_fn(g, |_, _, _| [1.5, -2.0, 0.25]);
        let s = flat.sample(3.3, -7.1, 2.2);
        assert!(
            (s[0] - 1.5).abs() < 1e-6 && (s[1] + 2.0).abs() < 1e-6 && (s[2] - 0.25).abs() < 1e-6
        );
    }
}

//! The stored turbulence: NED components on the domain grid, periodic in north and east,
//! with trilinear interpolation.

/// Turbulent velocity (u'_N, u'_E, u'_D) on `nx x ny x nz` points, already scaled per height.
///
/// North and east are periodic with one ghost row each (so interpolation never wraps an index);
/// heights run from 0 to `top` inclusive and are clamped outside. Each point holds four `f32`
/// (the fourth is zero) so a pair of vertically adjacent points is one 32-byte load.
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
    /// Periodic cell counts and their inverses as floats, and the top level, for the hot path.
    nx_f: [f64; 2],
    ny_f: [f64; 2],
    top_f: f64,
    data: Vec<[f32; 4]>,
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
        let mut data = vec![[0.0f32; 4]; (nx + 1) * (ny + 1) * nz];
        for ix in 0..=nx {
            for iy in 0..=ny {
                let base = (ix * (ny + 1) + iy) * nz;
                for iz in 0..nz {
                    let [n, e, d] = if ix < nx && iy < ny {
                        value(ix, iy, iz)
                    } else {
                        // Ghost row: copy of the periodic image, filled from stored values.
                        let src = ((ix % nx) * (ny + 1) + iy % ny) * nz + iz;
                        let p = data[src];
                        [p[0], p[1], p[2]]
                    };
                    data[base + iz] = [n, e, d, 0.0];
                }
            }
        }
        Self {
            nx,
            ny,
            nz,
            x0: geom.x0,
            y0: geom.y0,
            inv_dx: 1.0 / geom.dx,
            inv_dy: 1.0 / geom.dy,
            inv_dz: 1.0 / geom.dz,
            nx_f: [nx as f64, 1.0 / nx as f64],
            ny_f: [ny as f64, 1.0 / ny as f64],
            top_f: (nz - 1) as f64,
            data,
        }
    }

    /// The stored value at a domain grid point, `[n, e, d]`.
    pub fn at(&self, ix: usize, iy: usize, iz: usize) -> [f32; 3] {
        let p = self.data[(ix * (self.ny + 1) + iy) * self.nz + iz];
        [p[0], p[1], p[2]]
    }

    /// Trilinear interpolation at (north, east, height); periodic in north and east, clamped in height.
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
        let (ix, fx) = wrap((north - self.x0) * self.inv_dx, self.nx_f, self.nx);
        let (iy, fy) = wrap((east - self.y0) * self.inv_dy, self.ny_f, self.ny);
        let u = (height * self.inv_dz).clamp(0.0, self.top_f);
        // Keep iz + 1 inside the grid; at the top level fz becomes 1.
        let iz = cell_index(u, self.nz.saturating_sub(2));
        CellPoint {
            base: (ix * (self.ny + 1) + iy) * self.nz + iz,
            frac: [fx as f32, fy as f32, (u - iz as f64) as f32],
        }
    }

    /// Trilinear interpolation inside a located cell: `[n, e, d, 0]`.
    #[inline(always)]
    pub fn interpolate(&self, p: &CellPoint) -> [f32; 4] {
        let [fx, fy, fz] = p.frac;
        let stride_y = self.nz;
        let stride_x = (self.ny + 1) * self.nz;
        let c00 = p.base;
        // Each vertical pair (iz, iz + 1) is adjacent in memory: four pair loads, four checks.
        let pair = |c: usize| -> [f32; 4] {
            match self.data.get(c..c + 2) {
                Some(&[a, b]) => lerp4(a, b, fz),
                _ => [0.0; 4],
            }
        };
        let y0 = lerp4(pair(c00), pair(c00 + stride_y), fy);
        let y1 = lerp4(pair(c00 + stride_x), pair(c00 + stride_x + stride_y), fy);
        lerp4(y0, y1, fx)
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
    fn reproduces_grid_points_and_wraps() {
        let g = geom();
        let grid = TurbulenceGrid::from_fn(g, |i, j, k| [i as f32, j as f32, k as f32 * 10.0]);
        for i in 0..g.nx {
            for j in 0..g.ny {
                for k in 0..g.nz {
                    let s = grid.sample(g.north(i), g.east(j), g.height(k));
                    assert_eq!(s, [i as f64, j as f64, k as f64 * 10.0]);
                    // One period away in north and east is the same point.
                    let w = grid.sample(g.north(i) + 4.0 * 3.0, g.east(j) - 5.0, g.height(k));
                    assert_eq!(w, s);
                }
            }
        }
    }

    #[test]
    fn interpolates_linearly_and_clamps_height() {
        let g = geom();
        let grid = TurbulenceGrid::from_fn(g, |_, _, k| [0.0, 0.0, k as f32]);
        assert!((grid.sample(0.3, 0.1, 1.0)[2] - 0.5).abs() < 1e-6);
        assert_eq!(grid.sample(0.0, 0.0, -5.0)[2], 0.0);
        assert_eq!(grid.sample(0.0, 0.0, 50.0)[2], 2.0);
        // Between the last and the first north point the field wraps: value is the average.
        let h = TurbulenceGrid::from_fn(g, |i, _, _| [i as f32, 0.0, 0.0]);
        assert!((h.sample(1.5, 0.0, 0.0)[0] - 1.5).abs() < 1e-6);
        assert!((h.sample(-2.5, 0.0, 0.0)[0] - 1.5).abs() < 1e-6);
    }
}

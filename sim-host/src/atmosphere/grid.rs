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
fn floor_i64(x: f64) -> i64 {
    let i = x as i64;
    if (i as f64) > x { i - 1 } else { i }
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
            data,
        }
    }

    /// The stored value at a domain grid point, `[n, e, d]`.
    pub fn at(&self, ix: usize, iy: usize, iz: usize) -> [f32; 3] {
        let p = self.data[(ix * (self.ny + 1) + iy) * self.nz + iz];
        [p[0], p[1], p[2]]
    }

    /// Trilinear interpolation at (north, east, height); periodic in north and east, clamped in height.
    #[inline]
    pub fn sample(&self, north: f64, east: f64, height: f64) -> [f64; 3] {
        let (ix, fx) = wrap(north, self.x0, self.inv_dx, self.nx);
        let (iy, fy) = wrap(east, self.y0, self.inv_dy, self.ny);
        let zmax = (self.nz - 1) as f64;
        let u = (height * self.inv_dz).clamp(0.0, zmax);
        // Keep iz + 1 inside the grid; at the top level fz becomes 1.
        let iz = (u as usize).min(self.nz.saturating_sub(2));
        let fz = (u - iz as f64) as f32;
        let (fx, fy) = (fx as f32, fy as f32);
        let row = self.ny + 1;
        let nz = self.nz;
        let c00 = (ix * row + iy) * nz + iz;
        let c01 = c00 + nz;
        let c10 = c00 + row * nz;
        let c11 = c10 + nz;
        let lerp_z = |c: usize| -> [f32; 4] {
            let (a, b) = (self.data[c], self.data[c + 1]);
            std::array::from_fn(|k| a[k] + fz * (b[k] - a[k]))
        };
        let (p00, p01, p10, p11) = (lerp_z(c00), lerp_z(c01), lerp_z(c10), lerp_z(c11));
        std::array::from_fn(|k| {
            let y0 = p00[k] + fy * (p01[k] - p00[k]);
            let y1 = p10[k] + fy * (p11[k] - p10[k]);
            (y0 + fx * (y1 - y0)) as f64
        })
    }
}

/// Periodic cell index and fraction of coordinate `x` on an axis starting at `x0`.
#[inline(always)]
fn wrap(x: f64, x0: f64, inv_dx: f64, n: usize) -> (usize, f64) {
    let u = (x - x0) * inv_dx;
    let nf = n as f64;
    // Finite inputs only reach here through the public API; a NaN maps to cell 0.
    let q = floor_i64(u * (1.0 / nf));
    let mut r = u - q as f64 * nf;
    if !(r >= 0.0 && r < nf) {
        r = if r >= nf { r - nf } else { 0.0 };
    }
    let i = (r as usize).min(n - 1);
    (i, r - i as f64)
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

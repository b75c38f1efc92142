//! The atmosphere a swarm flies through: mean wind plus height-scaled turbulence advected by
//! Taylor's frozen-flow hypothesis, sampled at any (north, east, height, t).

use super::config::{Advection, WindConfig};
use super::grid::{CellPoint, GridGeometry, TurbulenceGrid};
use super::mean::{MeanTable, MeanWind};
use super::spectrum::sigma_profile;
use super::synth::{PeriodicBox, PeriodicField, TurbulenceSynth};
use super::{AtmosphereError, WindField, WindNed};

/// Where the atmosphere is defined: north and east in `[lo, hi)` (periodic beyond), height in
/// `[lo, hi]` above ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    /// North extent, m.
    pub north: [f64; 2],
    /// East extent, m.
    pub east: [f64; 2],
    /// Height extent above ground, m.
    pub height: [f64; 2],
}

impl Domain {
    /// True when the point lies inside the domain (north, east in m; height above ground, m).
    pub fn contains(&self, north: f64, east: f64, height: f64) -> bool {
        (self.north[0]..=self.north[1]).contains(&north)
            && (self.east[0]..=self.east[1]).contains(&east)
            && (self.height[0]..=self.height[1]).contains(&height)
    }
}

/// A point and time at which to sample the atmosphere.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SamplePoint {
    /// North, m.
    pub north: f64,
    /// East, m.
    pub east: f64,
    /// Height above ground, m (positive up).
    pub height: f64,
    /// Time since mission start, s.
    pub t: f64,
}

/// A synthesised atmosphere: immutable once built, shareable across threads.
#[derive(Clone, Debug)]
pub struct Atmosphere {
    config: WindConfig,
    mean: MeanWind,
    table: MeanTable,
    turbulence: TurbulenceGrid,
    geometry: GridGeometry,
    domain: Domain,
    /// Uniform advection: the mean-wind profiles [A_N, A_E, C, S] at the advection height,
    /// which carry every height; None for local advection.
    carrier: Option<[f64; 4]>,
}

impl Atmosphere {
    /// Validates `config` and synthesises its turbulence.
    pub fn new(config: &WindConfig) -> Result<Self, AtmosphereError> {
        config.validate()?;
        let mut plan = TurbulenceSynth::new(Self::synthesis_box(config));
        Self::with_plan(config, &mut plan)
    }

    /// As [`Atmosphere::new`], reusing a synthesis plan (for many realisations on one grid).
    /// The plan must have been made for [`Atmosphere::synthesis_box`] of this config.
    pub fn with_plan(
        config: &WindConfig,
        plan: &mut TurbulenceSynth,
    ) -> Result<Self, AtmosphereError> {
        config.validate()?;
        let want = Self::synthesis_box(config);
        if plan.dims() != want {
            return Err(AtmosphereError::invalid(
                "grid",
                format!("{:?}", config.grid),
                "the grid the synthesis plan was made for",
            ));
        }
        let field = plan.synthesize(config.turbulence.seed, config.turbulence.length_scale);
        Ok(Self::from_periodic(config, &field))
    }

    /// The periodic box the turbulence of `config` is synthesised on: the domain in north and
    /// east, and the domain's height plus the vertical padding (cropped after synthesis).
    pub fn synthesis_box(config: &WindConfig) -> PeriodicBox {
        let g = &config.grid;
        let nz = config.synthesis_levels();
        PeriodicBox {
            nx: g.nx,
            ny: g.ny,
            nz,
            lx: g.length_north,
            ly: g.length_east,
            lz: nz as f64 * config.dz(),
        }
    }

    /// Crops the periodic field to the domain, normalises each component to zero mean and unit
    /// standard deviation over the domain (the paper's sigma_0), and scales each height by the
    /// intensity profile.
    fn from_periodic(config: &WindConfig, field: &PeriodicField<'_>) -> Self {
        let g = &config.grid;
        let (nx, ny, nz) = (g.nx, g.ny, g.nz);
        let nzs = field.dims.nz;
        let idx = |ix: usize, iy: usize, iz: usize| (ix * ny + iy) * nzs + iz;
        let stats: [(f64, f64); 3] = std::array::from_fn(|c| {
            let comp = field.components[c];
            let (mut s, mut s2) = (0.0, 0.0);
            for col in comp.chunks_exact(nzs) {
                for &v in &col[..nz] {
                    s += v;
                    s2 += v * v;
                }
            }
            let n = (nx * ny * nz) as f64;
            let mean = s / n;
            let var = (s2 / n - mean * mean).max(0.0);
            (mean, if var > 0.0 { 1.0 / var.sqrt() } else { 0.0 })
        });
        let mean = MeanWind::new(&config.mean);
        let geometry = GridGeometry {
            nx,
            ny,
            nz,
            x0: -0.5 * g.length_north,
            y0: -0.5 * g.length_east,
            dx: g.length_north / nx as f64,
            dy: g.length_east / ny as f64,
            dz: config.dz(),
        };
        let t = &config.turbulence;
        let u20 = mean.u20();
        let sigmas: Vec<[f64; 3]> = (0..nz)
            .map(|k| {
                let h = geometry.height(k);
                sigma_profile(
                    t.intensity_profile,
                    h,
                    u20,
                    mean.speed(h),
                    t.constant_intensity,
                    t.intensity_factor,
                )
            })
            .collect();
        let turbulence = TurbulenceGrid::from_fn(geometry, |ix, iy, iz| {
            let i = idx(ix, iy, iz);
            let unit = |c: usize| (field.components[c][i] - stats[c].0) * stats[c].1;
            let s = sigmas[iz];
            // The synthesised third component points up; U_D points down.
            [
                (unit(0) * s[0]) as f32,
                (unit(1) * s[1]) as f32,
                (-unit(2) * s[2]) as f32,
            ]
        });
        let domain = Domain {
            north: [geometry.x0, -geometry.x0],
            east: [geometry.y0, -geometry.y0],
            height: [0.0, g.height],
        };
        let table = MeanTable::new(&mean, g.height);
        let mut atmo = Self {
            config: config.clone(),
            table,
            mean,
            turbulence,
            geometry,
            domain,
            carrier: None,
        };
        if t.advection == Advection::Uniform {
            atmo.carrier = Some(atmo.profiles(t.advection_height));
        }
        atmo
    }

    /// The parameters this atmosphere was built from.
    pub fn config(&self) -> &WindConfig {
        &self.config
    }

    /// The analytic mean wind.
    pub fn mean_wind(&self) -> &MeanWind {
        &self.mean
    }

    /// Where the atmosphere is defined.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// The grid the turbulence is stored on.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// The stored (unadvected, t = 0) turbulence at a grid point, NED m/s.
    pub fn turbulence_at_node(&self, ix: usize, iy: usize, iz: usize) -> WindNed<f64> {
        let [n, e, d] = self.turbulence.at(ix, iy, iz);
        WindNed::new(n as f64, e as f64, d as f64)
    }

    /// Target standard deviations (sigma_N, sigma_E, sigma_D) of the turbulence at `height`, m/s.
    pub fn target_sigma(&self, height: f64) -> [f64; 3] {
        let t = &self.config.turbulence;
        let m = &self.mean;
        sigma_profile(
            t.intensity_profile,
            height,
            m.u20(),
            m.speed(height),
            t.constant_intensity,
            t.intensity_factor,
        )
    }

    /// The frozen turbulence (without advection) at a point, NED m/s.
    pub fn frozen_turbulence(&self, north: f64, east: f64, height: f64) -> WindNed<f64> {
        WindNed::from_array(self.turbulence.sample(north, east, height))
    }

    /// Horizontal distance (north, east) the turbulence at `height` has been carried from
    /// time 0 to `t`, m: the integral of the mean wind at `height` (local advection) or at the
    /// advection height (uniform). The wind at x is the frozen turbulence at x minus this.
    pub fn advection_displacement(&self, height: f64, t: f64) -> [f64; 2] {
        let (_, gust_int) = self.table.gust_terms(t);
        self.shift(self.profiles(height), t, gust_int)
    }

    /// The advection displacement from the profiles at the sample's height.
    #[inline(always)]
    fn shift(&self, local: [f64; 4], t: f64, gust_int: f64) -> [f64; 2] {
        let [an, ae, c, s] = self.carrier.unwrap_or(local);
        [an * t + gust_int * c, ae * t + gust_int * s]
    }

    /// Mean wind profiles [A_N, A_E, C, S] at `height` (see [`MeanTable`]).
    #[inline]
    fn profiles(&self, height: f64) -> [f64; 4] {
        self.table.profiles(height).unwrap_or_else(|| {
            let z = height.max(0.0);
            let u = self.mean.speed(z);
            let (s, c) = self.mean.direction(z).sin_cos();
            [-u * c, -u * s, -c, -s]
        })
    }

    /// Total wind (mean + advected turbulence) at one point, NED m/s.
    #[inline]
    pub fn sample(&self, p: SamplePoint) -> WindNed<f64> {
        let (mean, cell) = self.prepare(&p, self.table.gust_terms(p.t));
        Self::combine(mean, self.turbulence.interpolate(&cell))
    }

    /// The mean wind at `p` and the grid cell of its advected position; `gust` is the gust
    /// term and its integral at `p.t`.
    #[inline(always)]
    fn prepare(&self, p: &SamplePoint, (gust, gust_int): (f64, f64)) -> ([f64; 2], CellPoint) {
        let local = self.profiles(p.height);
        let [an, ae, c, s] = local;
        let [shift_n, shift_e] = self.shift(local, p.t, gust_int);
        let cell = self
            .turbulence
            .locate(p.north - shift_n, p.east - shift_e, p.height);
        ([an + gust * c, ae + gust * s], cell)
    }

    #[inline(always)]
    fn combine(mean: [f64; 2], turb: [f32; 4]) -> WindNed<f64> {
        WindNed::new(
            mean[0] + turb[0] as f64,
            mean[1] + turb[1] as f64,
            turb[2] as f64,
        )
    }

    /// Samples every point of `points` into `out`, allocating nothing. Points are handled in
    /// blocks: all of a block's cells are located and prefetched before any is interpolated,
    /// so the cache misses of different points overlap; consecutive points at the same time
    /// share the gust terms. Each output has the bits [`Atmosphere::sample`] gives.
    ///
    /// # Panics
    /// When `out` and `points` differ in length.
    pub fn sample_batch(&self, points: &[SamplePoint], out: &mut [WindNed<f64>]) {
        assert_eq!(
            points.len(),
            out.len(),
            "sample_batch: points and out differ in length"
        );
        // 8 points (128 prefetched lines) kept the memory system as busy as 16 did.
        const BLOCK: usize = 8;
        let mut t_last = f64::NAN;
        let mut gust = (0.0, 0.0);
        let mut prepared = [([0.0f64; 2], CellPoint::default()); BLOCK];
        for (pb, ob) in points.chunks(BLOCK).zip(out.chunks_mut(BLOCK)) {
            for (p, slot) in pb.iter().zip(prepared.iter_mut()) {
                if p.t != t_last {
                    t_last = p.t;
                    gust = self.table.gust_terms(p.t);
                }
                *slot = self.prepare(p, gust);
                self.turbulence.prefetch(&slot.1);
            }
            for ((mean, cell), o) in prepared.iter().zip(ob.iter_mut()) {
                *o = Self::combine(*mean, self.turbulence.interpolate(cell));
            }
        }
    }
}

impl WindField for Atmosphere {
    fn wind_at(&self, north: f64, east: f64, height: f64, t: f64) -> WindNed<f64> {
        self.sample(SamplePoint {
            north,
            east,
            height,
            t,
        })
    }
}

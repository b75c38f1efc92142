//! Export of the truth field to NetCDF-3 (64-bit offset) with CF attributes, so xarray, ncview
//! and Panoply open it as is.
//!
//! Layout: dimensions (t, z, y, x) with t the record dimension; U_N, U_E, U_D (total wind) on all
//! four, U_N_mean, U_E_mean, U_D_mean (the turbulence-free part) on (t, z). x is north, y east,
//! z height above ground (`positive: up`). The full [`WindConfig`] is stored as the global
//! attribute `windswarm_config` (TOML), so a file says how to rebuild its atmosphere.

use std::cell::RefCell;
use std::io::{Seek, SeekFrom, Write};
use std::path::Path;
use std::rc::Rc;

use netcdf3::{DataSet, FileWriter, Version};

use super::AtmosphereError;
use super::field::{Atmosphere, SamplePoint};
use crate::output::AtomicFile;

/// What part of space and time to export.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TruthExport {
    /// Last time written, s (inclusive when it falls on the time step). Default 400.
    pub t_end: f64,
    /// Time between records, s. Default 10.
    pub t_step: f64,
    /// Keep every `stride`-th grid point along x, y and z. Default 1.
    pub stride: usize,
}

impl Default for TruthExport {
    fn default() -> Self {
        Self {
            t_end: 400.0,
            t_step: 10.0,
            stride: 1,
        }
    }
}

/// Refuse exports beyond this many records (a typo such as `--t-step 0.0001`).
const MAX_RECORDS: usize = 100_000;

impl TruthExport {
    /// Checks the export parameters; the error names the bad one.
    pub fn validate(&self) -> Result<(), AtmosphereError> {
        if !(self.t_end.is_finite() && self.t_end >= 0.0) {
            return Err(AtmosphereError::invalid(
                "t_end",
                self.t_end,
                "a finite time >= 0 s",
            ));
        }
        if !(self.t_step.is_finite() && self.t_step > 0.0) {
            return Err(AtmosphereError::invalid(
                "t_step",
                self.t_step,
                "a finite time step > 0 s",
            ));
        }
        if self.stride == 0 {
            return Err(AtmosphereError::invalid(
                "stride",
                self.stride,
                "a stride >= 1",
            ));
        }
        if self.times().len() > MAX_RECORDS {
            return Err(AtmosphereError::invalid(
                "t_step",
                self.t_step,
                "at most 100000 time records up to t_end",
            ));
        }
        Ok(())
    }

    /// The record times 0, t_step, 2 t_step, ... <= t_end (with a 1e-9 relative tolerance).
    pub fn times(&self) -> Vec<f64> {
        let n = (self.t_end / self.t_step * (1.0 + 1e-9)).floor();
        if !(n.is_finite() && n >= 0.0) || n > MAX_RECORDS as f64 {
            return vec![0.0; MAX_RECORDS + 1];
        }
        (0..=n as usize).map(|i| i as f64 * self.t_step).collect()
    }
}

struct Coordinates {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    t: Vec<f64>,
}

fn coordinates(atmo: &Atmosphere, export: &TruthExport) -> Coordinates {
    let g = atmo.geometry();
    let s = export.stride;
    Coordinates {
        x: (0..g.nx).step_by(s).map(|i| g.north(i)).collect(),
        y: (0..g.ny).step_by(s).map(|j| g.east(j)).collect(),
        z: (0..g.nz).step_by(s).map(|k| g.height(k)).collect(),
        t: export.times(),
    }
}

fn header(atmo: &Atmosphere, c: &Coordinates) -> Result<DataSet, netcdf3::InvalidDataSet> {
    let mut ds = DataSet::new();
    ds.set_unlimited_dim("t", c.t.len())?;
    ds.add_fixed_dim("z", c.z.len())?;
    ds.add_fixed_dim("y", c.y.len())?;
    ds.add_fixed_dim("x", c.x.len())?;

    let coords: [(&str, &str, &str, &str); 4] = [
        ("x", "distance north of the domain centre", "X", ""),
        ("y", "distance east of the domain centre", "Y", ""),
        ("z", "height above ground", "Z", "height"),
        ("t", "time since mission start", "T", "time"),
    ];
    for (name, long_name, axis, standard_name) in coords {
        ds.add_var_f64(name, &[name])?;
        ds.add_var_attr_string(name, "units", if name == "t" { "s" } else { "m" })?;
        ds.add_var_attr_string(name, "long_name", long_name)?;
        ds.add_var_attr_string(name, "axis", axis)?;
        if !standard_name.is_empty() {
            ds.add_var_attr_string(name, "standard_name", standard_name)?;
        }
    }
    ds.add_var_attr_string("z", "positive", "up")?;

    let winds: [(&str, &str, &str); 3] = [
        ("U_N", "northward wind", "northward_wind"),
        ("U_E", "eastward wind", "eastward_wind"),
        ("U_D", "downward wind (positive toward the ground)", ""),
    ];
    for (name, long_name, standard_name) in winds {
        ds.add_var_f32(name, &["t", "z", "y", "x"])?;
        ds.add_var_attr_string(name, "units", "m s-1")?;
        ds.add_var_attr_string(
            name,
            "long_name",
            format!("{long_name}, mean plus turbulence"),
        )?;
        if !standard_name.is_empty() {
            ds.add_var_attr_string(name, "standard_name", standard_name)?;
        }
        let mean_name = format!("{name}_mean");
        ds.add_var_f32(&mean_name, &["t", "z"])?;
        ds.add_var_attr_string(&mean_name, "units", "m s-1")?;
        ds.add_var_attr_string(
            &mean_name,
            "long_name",
            format!("{long_name}, mean part (turbulence-free)"),
        )?;
    }
    ds.add_var_attr_string(
        "U_D",
        "comment",
        "U_D = -upward_air_velocity; NED wind vector (U_N, U_E, U_D)",
    )?;

    let cfg = atmo.config();
    ds.add_global_attr_string("Conventions", "CF-1.8")?;
    ds.add_global_attr_string(
        "title",
        "windswarm synthetic atmosphere: von Karman turbulence plus mean wind",
    )?;
    ds.add_global_attr_string(
        "source",
        concat!("windswarm sim-host ", env!("CARGO_PKG_VERSION")),
    )?;
    ds.add_global_attr_string(
        "comment",
        "Wind is NED (U_D positive down); x is north, y east, z height above ground. \
         Turbulence is frozen and advected with the local mean wind (Taylor), periodic in x and y.",
    )?;
    if let Some(regime) = cfg.regime {
        ds.add_global_attr_string("regime", regime.name())?;
    }
    if let Some(seed) = cfg.seed {
        ds.add_global_attr_string("seed", seed.to_string())?;
    }
    let m = &cfg.mean;
    for (name, v) in [
        ("u_ref", m.u_ref),
        ("z_ref", m.z_ref),
        ("shear_exponent", m.shear_exponent),
        ("direction_deg", m.direction_deg),
        ("veer_deg_per_100m", m.veer_deg_per_100m),
        ("gust_amplitude", m.gust_amplitude),
        ("gust_period", m.gust_period),
        ("length_scale", cfg.turbulence.length_scale),
        ("intensity_factor", cfg.turbulence.intensity_factor),
    ] {
        ds.add_global_attr_f64(name, vec![v])?;
    }
    ds.add_global_attr_string("windswarm_config", cfg.to_toml_string())?;
    Ok(ds)
}

impl Atmosphere {
    /// Writes the truth field to `path` (NetCDF-3, 64-bit offset). The file is written under a
    /// temporary name beside `path` and renamed when complete; on error nothing is left.
    pub fn write_truth_netcdf(
        &self,
        path: &Path,
        export: &TruthExport,
    ) -> Result<(), AtmosphereError> {
        export.validate()?;
        let err = |e: &dyn std::fmt::Debug| AtmosphereError::output(path, format!("{e:?}"));
        let c = coordinates(self, export);
        let ds = header(self, &c).map_err(|e| err(&e))?;
        let file = AtomicFile::create(path).map_err(|e| AtmosphereError::output(path, e))?;
        let shared = SharedFile(Rc::new(RefCell::new(file)));
        let name = path.to_string_lossy();
        let mut w =
            FileWriter::open_seek_write(&name, Box::new(shared.clone())).map_err(|e| err(&e))?;
        w.set_def(&ds, Version::Offset64Bit, 0)
            .map_err(|e| err(&e))?;
        self.write_records(&mut w, &c).map_err(|e| err(&e))?;
        w.close().map_err(|e| err(&e))?;
        // The NetCDF writer has dropped its handle: commit (flush, sync, rename) explicitly so
        // a failed write is reported, not lost in a destructor.
        let file = Rc::try_unwrap(shared.0).map_err(|_| err(&"file still shared"))?;
        file.into_inner()
            .commit()
            .map_err(|e| AtmosphereError::output(path, e))
    }

    /// Coordinates, then one record per time: the total wind sampled on the (strided) grid
    /// and the mean wind per height.
    fn write_records(&self, w: &mut FileWriter<'_>, c: &Coordinates) -> Result<(), String> {
        let err = |e: &dyn std::fmt::Debug| format!("{e:?}");
        for (name, v) in [("x", &c.x), ("y", &c.y), ("z", &c.z), ("t", &c.t)] {
            w.write_var_f64(name, v).map_err(|e| err(&e))?;
        }
        let plane = c.x.len() * c.y.len();
        let mut total: [Vec<f32>; 3] = std::array::from_fn(|_| vec![0.0; plane * c.z.len()]);
        let mut mean: [Vec<f32>; 3] = std::array::from_fn(|_| vec![0.0; c.z.len()]);
        let mut points = vec![SamplePoint::default(); c.x.len()];
        let mut row = vec![super::WindNed::default(); c.x.len()];
        for (rec, &t) in c.t.iter().enumerate() {
            for (iz, &h) in c.z.iter().enumerate() {
                let m = self.mean_wind().at(h, t);
                for (k, v) in m.to_array().into_iter().enumerate() {
                    mean[k][iz] = v as f32;
                }
                for (iy, &e) in c.y.iter().enumerate() {
                    for (p, &n) in points.iter_mut().zip(&c.x) {
                        *p = SamplePoint {
                            north: n,
                            east: e,
                            height: h,
                            t,
                        };
                    }
                    self.sample_batch(&points, &mut row);
                    let base = iz * plane + iy * c.x.len();
                    for (ix, w) in row.iter().enumerate() {
                        total[0][base + ix] = w.n as f32;
                        total[1][base + ix] = w.e as f32;
                        total[2][base + ix] = w.d as f32;
                    }
                }
            }
            for (k, name) in ["U_N", "U_E", "U_D"].into_iter().enumerate() {
                w.write_record_f32(name, rec, &total[k])
                    .map_err(|e| err(&e))?;
                w.write_record_f32(&format!("{name}_mean"), rec, &mean[k])
                    .map_err(|e| err(&e))?;
            }
        }
        Ok(())
    }
}

/// The output file, owned by the NetCDF writer while we keep a handle to commit it at the end
/// (buffered: the writer issues one write per value).
#[derive(Clone)]
struct SharedFile(Rc<RefCell<AtomicFile>>);

impl Write for SharedFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.borrow_mut().write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.0.borrow_mut().flush()
    }
}

impl Seek for SharedFile {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.0.borrow_mut().seek(pos)
    }
}

//! The wind-field NetCDF file (truth and reconstruction alike): NetCDF-3 (64-bit offset) with
//! CF-1.8 metadata, so xarray, ncview, Panoply and the IOOS compliance checker accept it as is.
//!
//! Layout: dimensions (t, z, y, x) with t the record dimension; U_N, U_E, U_D (total wind) on all
//! four and, where the file has them, U_N_mean, U_E_mean, U_D_mean (the turbulence-free part) on
//! (t, z). x is north and y east of the domain centre in a local Cartesian frame (CF projection
//! coordinates with the grid mapping variable `crs`), z height above ground (`positive: up`),
//! t seconds since the mission start (the config's `mission_start`). [`write_wind_netcdf`] writes
//! any gridded (U_N, U_E, U_D) fields on such coordinates: the truth ([`Atmosphere`]) and the
//! reconstructions the PINN writes on the truth's coordinates use the same writer, so both read
//! back with [`super::read_truth`].

use std::cell::RefCell;
use std::io::{Seek, SeekFrom, Write};
use std::path::Path;
use std::rc::Rc;

use netcdf3::{DataSet, FileWriter, Version};

use super::AtmosphereError;
use super::field::{Atmosphere, SamplePoint};
use crate::output::AtomicFile;
use crate::validate;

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
        validate::non_negative("t_end", self.t_end)?;
        validate::positive("t_step", self.t_step)?;
        validate::at_least("stride", self.stride, 1, "a stride >= 1")?;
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

/// The coordinates of a wind file: x north and y east of the domain centre, z height above
/// ground (m), t seconds since the mission start.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WindCoordinates {
    /// North, m.
    pub x: Vec<f64>,
    /// East, m.
    pub y: Vec<f64>,
    /// Height above ground, m.
    pub z: Vec<f64>,
    /// Time since the mission start, s.
    pub t: Vec<f64>,
}

impl WindCoordinates {
    /// Values in one (z, y, x) record of a gridded field.
    pub fn record_len(&self) -> usize {
        self.x.len() * self.y.len() * self.z.len()
    }
}

/// What a wind file says about itself (global attributes).
#[derive(Clone, Debug, PartialEq)]
pub struct WindFileInfo {
    /// `title`: what the file holds.
    pub title: String,
    /// `comment`: how it was made.
    pub comment: String,
    /// Mission start (t = 0), `YYYY-MM-DDTHH:MM:SSZ`: the epoch of the time units.
    pub mission_start: String,
    /// Whether the file stores the mean-wind profiles U_N_mean, U_E_mean, U_D_mean on (t, z).
    pub with_mean: bool,
    /// Whether the file stores each wind variable's standard error (U_N_standard_error, ...,
    /// on the same grid), linked as CF `ancillary_variables`: a reconstruction's posterior
    /// standard deviation.
    pub with_standard_error: bool,
    /// The TOML wind config of the atmosphere, stored as `windswarm_config`.
    pub config_toml: Option<String>,
    /// Further global attributes, strings.
    pub text_attributes: Vec<(String, String)>,
    /// Further global attributes, numbers.
    pub number_attributes: Vec<(String, f64)>,
}

/// One time record: U_N, U_E, U_D on (z, y, x), x fastest, the mean-wind profiles on z and
/// the standard errors on (z, y, x) (each left empty when the file has none).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WindRecord {
    /// (U_N, U_E, U_D), each of [`WindCoordinates::record_len`] values, m/s.
    pub wind: [Vec<f32>; 3],
    /// (U_N_mean, U_E_mean, U_D_mean), each one value per height, m/s.
    pub mean: [Vec<f32>; 3],
    /// (U_N_standard_error, ...), each of [`WindCoordinates::record_len`] values, m/s.
    pub standard_error: [Vec<f32>; 3],
}

/// Name of a wind variable's standard-error variable.
pub fn standard_error_name(var: &str) -> String {
    format!("{var}_standard_error")
}

/// The wind variables: name, long name, CF standard name (empty: none in the CF table).
pub(crate) const WIND_VARS: [(&str, &str, &str); 3] = [
    ("U_N", "northward wind", "northward_wind"),
    ("U_E", "eastward wind", "eastward_wind"),
    ("U_D", "downward wind (positive toward the ground)", ""),
];

/// Name of the grid mapping variable that describes the local Cartesian frame.
pub(crate) const GRID_MAPPING: &str = "crs";

/// `2026-01-01T00:00:00Z` -> `2026-01-01 00:00:00` (UDUNITS reference time); None when the
/// text is not an ISO 8601 UTC date and time of that exact shape.
pub(crate) fn udunits_epoch(iso: &str) -> Option<String> {
    let b = iso.as_bytes();
    let digits = [0, 1, 2, 3, 5, 6, 8, 9, 11, 12, 14, 15, 17, 18];
    let shape = b.len() == 20
        && digits.iter().all(|&i| b[i].is_ascii_digit())
        && [
            (4, b'-'),
            (7, b'-'),
            (10, b'T'),
            (13, b':'),
            (16, b':'),
            (19, b'Z'),
        ]
        .iter()
        .all(|&(i, c)| b[i] == c);
    if !shape {
        return None;
    }
    let num = |r: std::ops::Range<usize>| iso[r].parse::<u32>().ok();
    let (month, day, hour, min, sec) = (
        num(5..7)?,
        num(8..10)?,
        num(11..13)?,
        num(14..16)?,
        num(17..19)?,
    );
    let valid =
        (1..=12).contains(&month) && (1..=31).contains(&day) && hour < 24 && min < 60 && sec < 60;
    valid.then(|| format!("{} {}", &iso[..10], &iso[11..19]))
}

fn header(c: &WindCoordinates, info: &WindFileInfo) -> Result<DataSet, String> {
    let e = |e: netcdf3::InvalidDataSet| format!("{e:?}");
    let epoch = udunits_epoch(&info.mission_start).ok_or_else(|| {
        format!(
            "mission_start = {:?}: expected an ISO 8601 UTC time YYYY-MM-DDTHH:MM:SSZ",
            info.mission_start
        )
    })?;
    let mut ds = DataSet::new();
    ds.set_unlimited_dim("t", c.t.len()).map_err(e)?;
    ds.add_fixed_dim("z", c.z.len()).map_err(e)?;
    ds.add_fixed_dim("y", c.y.len()).map_err(e)?;
    ds.add_fixed_dim("x", c.x.len()).map_err(e)?;

    // x points north and y east: CF's projection_y_coordinate is the northing, x the easting.
    let time_units = format!("seconds since {epoch}");
    let coords: [(&str, &str, &str, &str, &str); 4] = [
        (
            "x",
            "distance north of the domain centre",
            "Y",
            "projection_y_coordinate",
            "m",
        ),
        (
            "y",
            "distance east of the domain centre",
            "X",
            "projection_x_coordinate",
            "m",
        ),
        ("z", "height above ground", "Z", "height", "m"),
        ("t", "time since mission start", "T", "time", &time_units),
    ];
    for (name, long_name, axis, standard_name, units) in coords {
        ds.add_var_f64(name, &[name]).map_err(e)?;
        ds.add_var_attr_string(name, "units", units).map_err(e)?;
        ds.add_var_attr_string(name, "long_name", long_name)
            .map_err(e)?;
        ds.add_var_attr_string(name, "axis", axis).map_err(e)?;
        ds.add_var_attr_string(name, "standard_name", standard_name)
            .map_err(e)?;
    }
    ds.add_var_attr_string("z", "positive", "up").map_err(e)?;
    ds.add_var_attr_string("t", "calendar", "standard")
        .map_err(e)?;

    // A synthetic domain has no place on Earth: the frame is a tangent plane at an arbitrary
    // origin, which CF spells as an azimuthal equidistant projection centred on (0, 0).
    ds.add_var_i32(GRID_MAPPING, &[] as &[&str]).map_err(e)?;
    for (k, v) in [
        ("grid_mapping_name", "azimuthal_equidistant"),
        (
            "comment",
            "local Cartesian frame: x north, y east of the domain centre, m; the geographic \
             origin is arbitrary (synthetic domain)",
        ),
    ] {
        ds.add_var_attr_string(GRID_MAPPING, k, v).map_err(e)?;
    }
    for k in [
        "longitude_of_projection_origin",
        "latitude_of_projection_origin",
        "false_easting",
        "false_northing",
    ] {
        ds.add_var_attr_f64(GRID_MAPPING, k, vec![0.0]).map_err(e)?;
    }

    for (name, long_name, standard_name) in WIND_VARS {
        ds.add_var_f32(name, &["t", "z", "y", "x"]).map_err(e)?;
        ds.add_var_attr_string(name, "units", "m s-1").map_err(e)?;
        ds.add_var_attr_string(
            name,
            "long_name",
            format!("{long_name}, mean plus turbulence"),
        )
        .map_err(e)?;
        if !standard_name.is_empty() {
            ds.add_var_attr_string(name, "standard_name", standard_name)
                .map_err(e)?;
        }
        ds.add_var_attr_string(name, "grid_mapping", GRID_MAPPING)
            .map_err(e)?;
        if info.with_standard_error {
            let se = standard_error_name(name);
            ds.add_var_attr_string(name, "ancillary_variables", &se)
                .map_err(e)?;
            ds.add_var_f32(&se, &["t", "z", "y", "x"]).map_err(e)?;
            ds.add_var_attr_string(&se, "units", "m s-1").map_err(e)?;
            ds.add_var_attr_string(
                &se,
                "long_name",
                format!("{long_name}, standard error (posterior standard deviation)"),
            )
            .map_err(e)?;
            if !standard_name.is_empty() {
                ds.add_var_attr_string(
                    &se,
                    "standard_name",
                    format!("{standard_name} standard_error"),
                )
                .map_err(e)?;
            }
            ds.add_var_attr_string(&se, "grid_mapping", GRID_MAPPING)
                .map_err(e)?;
        }
        if info.with_mean {
            let mean_name = format!("{name}_mean");
            ds.add_var_f32(&mean_name, &["t", "z"]).map_err(e)?;
            ds.add_var_attr_string(&mean_name, "units", "m s-1")
                .map_err(e)?;
            ds.add_var_attr_string(
                &mean_name,
                "long_name",
                format!("{long_name}, mean part (turbulence-free)"),
            )
            .map_err(e)?;
        }
    }
    ds.add_var_attr_string(
        "U_D",
        "comment",
        "U_D = -upward_air_velocity; NED wind vector (U_N, U_E, U_D)",
    )
    .map_err(e)?;

    ds.add_global_attr_string("Conventions", "CF-1.8")
        .map_err(e)?;
    ds.add_global_attr_string("title", &info.title).map_err(e)?;
    ds.add_global_attr_string(
        "source",
        concat!("windswarm sim-host ", env!("CARGO_PKG_VERSION")),
    )
    .map_err(e)?;
    ds.add_global_attr_string("comment", &info.comment)
        .map_err(e)?;
    // No timestamp: the same seed must give the same bytes.
    ds.add_global_attr_string(
        "history",
        "written by windswarm sim-host (write_wind_netcdf)",
    )
    .map_err(e)?;
    ds.add_global_attr_string("mission_start", &info.mission_start)
        .map_err(e)?;
    for (k, v) in &info.text_attributes {
        ds.add_global_attr_string(k, v).map_err(e)?;
    }
    for (k, v) in &info.number_attributes {
        ds.add_global_attr_f64(k, vec![*v]).map_err(e)?;
    }
    if let Some(toml) = &info.config_toml {
        ds.add_global_attr_string("windswarm_config", toml)
            .map_err(e)?;
    }
    Ok(ds)
}

/// Writes gridded (U_N, U_E, U_D) fields on `coords` to `path` (NetCDF-3, 64-bit offset, CF-1.8):
/// the one writer of truth and reconstruction files. `fill(record, t, buffer)` fills one time
/// record at a time (so a long export never holds more than one record); the buffer arrives
/// sized, its mean profiles empty unless `info.with_mean`. The file is written under a temporary
/// name beside `path` and renamed when complete; on error nothing is left.
pub fn write_wind_netcdf(
    path: &Path,
    coords: &WindCoordinates,
    info: &WindFileInfo,
    mut fill: impl FnMut(usize, f64, &mut WindRecord) -> Result<(), String>,
) -> Result<(), AtmosphereError> {
    let err = |e: &dyn std::fmt::Debug| AtmosphereError::output(path, format!("{e:?}"));
    let ds = header(coords, info).map_err(|e| AtmosphereError::output(path, e))?;
    let file = AtomicFile::create(path).map_err(|e| AtmosphereError::output(path, e))?;
    let shared = SharedFile(Rc::new(RefCell::new(file)));
    let name = path.to_string_lossy();
    let mut w =
        FileWriter::open_seek_write(&name, Box::new(shared.clone())).map_err(|e| err(&e))?;
    w.set_def(&ds, Version::Offset64Bit, 0)
        .map_err(|e| err(&e))?;
    write_records(
        &mut w,
        coords,
        info.with_mean,
        info.with_standard_error,
        &mut fill,
    )
    .map_err(|e| AtmosphereError::output(path, e))?;
    w.close().map_err(|e| err(&e))?;
    // The NetCDF writer has dropped its handle: commit (flush, sync, rename) explicitly so
    // a failed write is reported, not lost in a destructor.
    let file = Rc::try_unwrap(shared.0).map_err(|_| err(&"file still shared"))?;
    file.into_inner()
        .commit()
        .map_err(|e| AtmosphereError::output(path, e))
}

fn write_records(
    w: &mut FileWriter<'_>,
    c: &WindCoordinates,
    with_mean: bool,
    with_se: bool,
    fill: &mut impl FnMut(usize, f64, &mut WindRecord) -> Result<(), String>,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Debug| format!("{e:?}");
    for (name, v) in [("x", &c.x), ("y", &c.y), ("z", &c.z), ("t", &c.t)] {
        w.write_var_f64(name, v).map_err(|e| err(&e))?;
    }
    w.write_var_i32(GRID_MAPPING, &[0]).map_err(|e| err(&e))?;
    let n_mean = if with_mean { c.z.len() } else { 0 };
    let n_se = if with_se { c.record_len() } else { 0 };
    let mut rec = WindRecord {
        wind: std::array::from_fn(|_| vec![0.0; c.record_len()]),
        mean: std::array::from_fn(|_| vec![0.0; n_mean]),
        standard_error: std::array::from_fn(|_| vec![0.0; n_se]),
    };
    for (i, &t) in c.t.iter().enumerate() {
        fill(i, t, &mut rec)?;
        for (k, (name, _, _)) in WIND_VARS.into_iter().enumerate() {
            if rec.wind[k].len() != c.record_len()
                || rec.mean[k].len() != n_mean
                || rec.standard_error[k].len() != n_se
            {
                return Err(format!(
                    "record {i} of {name} has {} values, {} mean values and {} standard errors: expected {}, {n_mean} and {n_se}",
                    rec.wind[k].len(),
                    rec.mean[k].len(),
                    rec.standard_error[k].len(),
                    c.record_len()
                ));
            }
            if with_se {
                w.write_record_f32(&standard_error_name(name), i, &rec.standard_error[k])
                    .map_err(|e| err(&e))?;
            }
            w.write_record_f32(name, i, &rec.wind[k])
                .map_err(|e| err(&e))?;
            if with_mean {
                w.write_record_f32(&format!("{name}_mean"), i, &rec.mean[k])
                    .map_err(|e| err(&e))?;
            }
        }
    }
    Ok(())
}

impl Atmosphere {
    /// The coordinates of this atmosphere's truth export: every `stride`-th grid point and the
    /// export's record times. A reconstruction is written on these (or read back from the truth).
    pub fn truth_coordinates(&self, export: &TruthExport) -> WindCoordinates {
        let g = self.geometry();
        let s = export.stride.max(1);
        WindCoordinates {
            x: (0..g.nx).step_by(s).map(|i| g.north(i)).collect(),
            y: (0..g.ny).step_by(s).map(|j| g.east(j)).collect(),
            z: (0..g.nz).step_by(s).map(|k| g.height(k)).collect(),
            t: export.times(),
        }
    }

    /// The global attributes of this atmosphere's truth file: the regime, seed, the main
    /// parameters and the full TOML config, so a file says how to rebuild its atmosphere.
    pub fn truth_info(&self) -> WindFileInfo {
        let cfg = self.config();
        let m = &cfg.mean;
        let mut text_attributes = Vec::new();
        if let Some(regime) = cfg.regime {
            text_attributes.push(("regime".to_string(), regime.name().to_string()));
        }
        if let Some(seed) = cfg.seed {
            text_attributes.push(("seed".to_string(), seed.to_string()));
        }
        text_attributes.push((
            "advection".to_string(),
            cfg.turbulence.advection.name().to_string(),
        ));
        let number_attributes = [
            ("u_ref", m.u_ref),
            ("z_ref", m.z_ref),
            ("shear_exponent", m.shear_exponent),
            ("direction_deg", m.direction_deg),
            ("veer_deg_per_100m", m.veer_deg_per_100m),
            ("gust_amplitude", m.gust_amplitude),
            ("gust_period", m.gust_period),
            ("length_scale", cfg.turbulence.length_scale),
            ("intensity_factor", cfg.turbulence.intensity_factor),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        WindFileInfo {
            title: "windswarm synthetic atmosphere: von Karman turbulence plus mean wind".into(),
            comment: format!(
                "Wind is NED (U_D positive down); x is north, y east, z height above ground. \
                 Turbulence is frozen, periodic in x and y, and advected {}.",
                cfg.turbulence.advection.describe()
            ),
            mission_start: cfg.mission_start.clone(),
            with_mean: true,
            with_standard_error: false,
            config_toml: Some(cfg.to_toml_string()),
            text_attributes,
            number_attributes,
        }
    }

    /// Writes the truth field to `path` (NetCDF-3, 64-bit offset) through [`write_wind_netcdf`]:
    /// the total wind sampled on the (strided) grid and the mean wind per height, per record.
    pub fn write_truth_netcdf(
        &self,
        path: &Path,
        export: &TruthExport,
    ) -> Result<(), AtmosphereError> {
        export.validate()?;
        let c = self.truth_coordinates(export);
        let mut points = vec![SamplePoint::default(); c.x.len()];
        let mut row = vec![super::WindNed::default(); c.x.len()];
        let plane = c.x.len() * c.y.len();
        write_wind_netcdf(path, &c, &self.truth_info(), |_, t, rec| {
            for (iz, &h) in c.z.iter().enumerate() {
                let m = self.mean_wind().at(h, t);
                for (k, v) in m.to_array().into_iter().enumerate() {
                    rec.mean[k][iz] = v as f32;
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
                        for (k, v) in w.to_array().into_iter().enumerate() {
                            rec.wind[k][base + ix] = v as f32;
                        }
                    }
                }
            }
            Ok(())
        })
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epoch_accepts_iso_utc_only() {
        assert_eq!(
            udunits_epoch("2026-01-01T00:00:00Z").as_deref(),
            Some("2026-01-01 00:00:00")
        );
        for bad in [
            "2026-01-01",
            "2026-13-01T00:00:00Z",
            "2026-01-01T00:00:00+01",
            "x",
        ] {
            assert_eq!(udunits_epoch(bad), None, "{bad}");
        }
    }
}

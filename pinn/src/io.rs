//! The reconstruction's touch points with files: the truth atmosphere a run is scored against
//! and the reconstructed field written as NetCDF.
//!
//! The file is written by sim-host's one wind-file writer; the truth atmosphere is rebuilt from
//! the config the truth file carries (exact, and cheaper than reading the whole grid).

use std::path::Path;

use anyhow::Context;
use netcdf3::FileReader;
use sim_host::atmosphere::{
    Atmosphere, Domain, Regime, WindConfig, WindCoordinates, WindFileInfo, WindNed,
    write_wind_netcdf,
};

/// The truth atmosphere: rebuilt from the `windswarm_config` a truth file carries, else drawn
/// from `regime` and `seed` as `windswarm run` does. Regenerating is exact (same config, same
/// seed, same field).
pub fn truth_atmosphere(
    truth: Option<&Path>,
    regime: Regime,
    seed: u64,
) -> anyhow::Result<Atmosphere> {
    let cfg = match truth {
        Some(p) => {
            let r = FileReader::open(p)
                .map_err(|e| anyhow::anyhow!("cannot read truth file {}: {e:?}", p.display()))?;
            let toml = r
                .data_set()
                .get_global_attr_as_string("windswarm_config")
                .with_context(|| {
                    format!(
                        "{}: no global attribute windswarm_config (expected a truth.nc written by windswarm)",
                        p.display()
                    )
                })?;
            WindConfig::from_toml_str(&toml)
                .map_err(|e| anyhow::anyhow!("{}: windswarm_config: {e}", p.display()))?
        }
        None => WindConfig::draw(regime, seed),
    };
    Ok(Atmosphere::new(&cfg)?)
}

/// The grid a reconstruction is written on.
pub struct ReconGrid {
    /// North coordinates, m.
    pub x: Vec<f64>,
    /// East coordinates, m.
    pub y: Vec<f64>,
    /// Heights, m.
    pub z: Vec<f64>,
    /// Times, s.
    pub t: Vec<f64>,
}

impl ReconGrid {
    /// Every `stride`-th node of the truth's grid inside `area` (the whole domain, or the
    /// scored part of a wider box), every `t_step` s from 0 to `t_end`.
    pub fn of_truth(
        atmo: &Atmosphere,
        area: &Domain,
        stride: usize,
        t_step: f64,
        t_end: f64,
    ) -> Self {
        let g = atmo.geometry();
        let s = stride.max(1);
        let nt = (t_end / t_step).floor().max(0.0) as usize;
        let inside = |[lo, hi]: [f64; 2]| move |v: &f64| (lo..=hi).contains(v);
        Self {
            x: (0..g.nx)
                .map(|i| g.north(i))
                .filter(inside(area.north))
                .step_by(s)
                .collect(),
            y: (0..g.ny)
                .map(|j| g.east(j))
                .filter(inside(area.east))
                .step_by(s)
                .collect(),
            z: (0..g.nz)
                .map(|k| g.height(k))
                .filter(inside(area.height))
                .step_by(s)
                .collect(),
            t: (0..=nt).map(|k| k as f64 * t_step).collect(),
        }
    }

    /// Points in (t, z, y, x) order, x fastest: the NetCDF layout.
    pub fn points(&self) -> Vec<[f64; 4]> {
        let mut p = Vec::with_capacity(self.t.len() * self.z.len() * self.y.len() * self.x.len());
        for &t in &self.t {
            for &z in &self.z {
                for &y in &self.y {
                    for &x in &self.x {
                        p.push([x, y, z, t]);
                    }
                }
            }
        }
        p
    }
}

/// Writes U_N, U_E, U_D (`winds`, in [`ReconGrid::points`] order) and, where the method gives
/// one, their posterior standard deviation (`std`, as CF `standard_error` ancillary
/// variables) through sim-host's one wind file writer (CF-1.8, the truth file's coordinates
/// and layout, no mean-wind variables), under a temporary name renamed when complete.
pub fn write_recon_netcdf(
    path: &Path,
    atmo: &Atmosphere,
    grid: &ReconGrid,
    winds: &[WindNed<f64>],
    std: Option<&[[f64; 3]]>,
    note: &str,
) -> anyhow::Result<()> {
    let coords = WindCoordinates {
        x: grid.x.clone(),
        y: grid.y.clone(),
        z: grid.z.clone(),
        t: grid.t.clone(),
    };
    let info = WindFileInfo {
        title: "windswarm reconstruction of the wind field".into(),
        comment: note.into(),
        mission_start: atmo.config().mission_start.clone(),
        with_mean: false,
        with_standard_error: std.is_some(),
        config_toml: None,
        text_attributes: Vec::new(),
        number_attributes: Vec::new(),
    };
    let per_record = coords.record_len();
    write_wind_netcdf(path, &coords, &info, |rec, _t, out| {
        let chunk = winds
            .get(rec * per_record..(rec + 1) * per_record)
            .ok_or_else(|| format!("record {rec}: fewer reconstructed values than grid points"))?;
        for (c, column) in out.wind.iter_mut().enumerate() {
            column.clear();
            column.extend(chunk.iter().map(|w| w.to_array()[c] as f32));
        }
        if let Some(sd) = std {
            let chunk = sd
                .get(rec * per_record..(rec + 1) * per_record)
                .ok_or_else(|| format!("record {rec}: fewer standard errors than grid points"))?;
            for (c, column) in out.standard_error.iter_mut().enumerate() {
                column.clear();
                column.extend(chunk.iter().map(|s| s[c] as f32));
            }
        }
        Ok(())
    })?;
    Ok(())
}

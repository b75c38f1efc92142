//! The truth-field NetCDF export: content, CF attributes, determinism, xarray, and the CLI.

use std::path::Path;
use std::process::Command;

use netcdf3::{DataSet, FileReader, FileWriter, Version};
use sim_host::atmosphere::{
    Atmosphere, Regime, SamplePoint, TruthExport, WindConfig, WindFileInfo, read_truth,
    write_wind_netcdf,
};

const SMALL: TruthExport = TruthExport {
    t_end: 20.0,
    t_step: 10.0,
    stride: 4,
};

fn write(seed: u64, path: &Path) -> Atmosphere {
    let atmo = Atmosphere::new(&WindConfig::draw(Regime::Moderate, seed)).expect("valid");
    atmo.write_truth_netcdf(path, &SMALL).expect("export");
    atmo
}

#[test]
fn export_holds_the_sampled_field_with_cf_metadata() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("truth.nc");
    let atmo = write(7, &path);
    let mut r = FileReader::open(&path).expect("readable NetCDF-3");
    let ds = r.data_set();
    assert_eq!(ds.dim_size("t"), Some(3));
    assert_eq!(ds.dim_size("z"), Some(32));
    assert_eq!(ds.dim_size("y"), Some(16));
    assert_eq!(ds.dim_size("x"), Some(16));
    assert_eq!(
        ds.get_var_attr_as_string("z", "positive").as_deref(),
        Some("up")
    );
    assert_eq!(
        ds.get_var_attr_as_string("U_N", "units").as_deref(),
        Some("m s-1")
    );
    assert_eq!(
        ds.get_var_attr_as_string("U_E", "standard_name").as_deref(),
        Some("eastward_wind")
    );
    assert!(ds.get_var_attr_as_string("U_D_mean", "long_name").is_some());
    // CF time: seconds since the mission start (the config's epoch); x, y a projected frame.
    assert_eq!(
        ds.get_var_attr_as_string("t", "units").as_deref(),
        Some("seconds since 2026-01-01 00:00:00")
    );
    assert_eq!(
        ds.get_var_attr_as_string("x", "standard_name").as_deref(),
        Some("projection_y_coordinate")
    );
    assert_eq!(
        ds.get_var_attr_as_string("U_N", "grid_mapping").as_deref(),
        Some("crs")
    );
    // The stored config rebuilds the same atmosphere.
    let stored = ds
        .get_global_attr_as_string("windswarm_config")
        .expect("config attribute");
    assert_eq!(
        &WindConfig::from_toml_str(&stored).expect("toml"),
        atmo.config()
    );

    let x = r.read_var_f64("x").expect("x");
    let y = r.read_var_f64("y").expect("y");
    let z = r.read_var_f64("z").expect("z");
    let t = r.read_var_f64("t").expect("t");
    assert_eq!(t, vec![0.0, 10.0, 20.0]);
    assert_eq!(x[0], -105.0);
    assert!((z[1] - 4.0 * 1010.0 / 127.0).abs() < 1e-9);
    let u_d = r.read_var_f32("U_D").expect("U_D");
    let u_n_mean = r.read_var_f32("U_N_mean").expect("U_N_mean");
    for (it, iz, iy, ix) in [
        (0usize, 0usize, 0usize, 0usize),
        (1, 7, 3, 11),
        (2, 31, 15, 15),
    ] {
        let p = SamplePoint {
            north: x[ix],
            east: y[iy],
            height: z[iz],
            t: t[it],
        };
        let i = ((it * z.len() + iz) * y.len() + iy) * x.len() + ix;
        assert_eq!(u_d[i], atmo.sample(p).d as f32);
        assert_eq!(
            u_n_mean[it * z.len() + iz],
            atmo.mean_wind().at(z[iz], t[it]).n as f32
        );
    }
}

#[test]
fn same_seed_gives_identical_bytes() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (a, b, c) = (
        dir.path().join("a.nc"),
        dir.path().join("b.nc"),
        dir.path().join("c.nc"),
    );
    write(7, &a);
    write(7, &b);
    write(8, &c);
    let (ba, bb, bc) = (
        std::fs::read(a).expect("a"),
        std::fs::read(b).expect("b"),
        std::fs::read(c).expect("c"),
    );
    assert_eq!(ba, bb);
    assert_ne!(ba, bc);
}

#[test]
fn failed_export_leaves_nothing_behind() {
    let dir = tempfile::tempdir().expect("tempdir");
    let atmo = Atmosphere::new(&WindConfig::draw(Regime::Low, 1)).expect("valid");
    let bad = dir.path().join("missing-dir").join("truth.nc");
    let err = atmo
        .write_truth_netcdf(&bad, &SMALL)
        .expect_err("no such directory");
    assert!(err.to_string().contains("truth.nc"), "{err}");
    let bad_step = TruthExport {
        t_step: 0.0,
        ..SMALL
    };
    let err = atmo
        .write_truth_netcdf(&dir.path().join("x.nc"), &bad_step)
        .expect_err("zero step");
    assert!(err.to_string().contains("t_step"), "{err}");
    assert_eq!(
        std::fs::read_dir(dir.path()).expect("list").count(),
        0,
        "partial files left behind"
    );
}

/// Opens the file with xarray, as a user would. Required when WINDSWARM_REQUIRE_XARRAY is set
/// (CI installs xarray); otherwise skipped when python3 or xarray is missing.
#[test]
fn xarray_opens_the_truth_field() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("truth.nc");
    write(7, &path);
    let script = r#"
import sys, xarray as xr, numpy as np
ds = xr.open_dataset(sys.argv[1])
assert ds.U_N.dims == ("t", "z", "y", "x"), ds.U_N.dims
assert ds.z.attrs["positive"] == "up" and ds.U_N.attrs["units"] == "m s-1"
assert ds.U_N_mean.dims == ("t", "z")
turb = (ds.U_E - ds.U_E_mean).isel(t=0)
assert np.isfinite(turb.values).all() and float(turb.std()) > 0.05
print("xarray ok", dict(ds.sizes))
"#;
    let required = std::env::var_os("WINDSWARM_REQUIRE_XARRAY").is_some();
    match Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(&path)
        .output()
    {
        Ok(out) if out.status.success() => {}
        Ok(out) => {
            let stderr = String::from_utf8_lossy(&out.stderr);
            let missing = stderr.contains("No module named");
            assert!(
                !required && missing,
                "xarray could not open the file:\n{stderr}"
            );
            eprintln!("skipped: xarray is not installed");
        }
        Err(e) => {
            assert!(!required, "python3 not runnable: {e}");
            eprintln!("skipped: python3 not found");
        }
    }
}

fn sim_host(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .args(args)
        .output()
        .expect("run sim-host")
}

#[test]
fn wind_command_prints_summary_and_writes_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("truth.nc");
    let cfg = dir.path().join("drawn.toml");
    let o = sim_host(&[
        "wind",
        "--regime",
        "moderate",
        "--seed",
        "7",
        "--out",
        out.to_str().expect("utf8"),
        "--t-end",
        "20",
        "--stride",
        "4",
        "--save-config",
        cfg.to_str().expect("utf8"),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("regime moderate, seed 7"), "{stdout}");
    for h in ["   10 m", "  100 m", "  500 m", " 1000 m"] {
        assert!(stdout.contains(h), "summary lacks height {h}:\n{stdout}");
    }
    assert!(out.exists());
    // The saved parameters reproduce the same atmosphere through --config.
    let again = dir.path().join("again.nc");
    let o = sim_host(&[
        "wind",
        "--config",
        cfg.to_str().expect("utf8"),
        "--out",
        again.to_str().expect("utf8"),
        "--t-end",
        "20",
        "--stride",
        "4",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(&out).expect("a"),
        std::fs::read(&again).expect("b")
    );

    // Bad input: a clear error naming the value, nonzero exit.
    let o = sim_host(&["wind", "--t-step", "0"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("t_step"));
    let o = sim_host(&["wind", "--regime", "stormy"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("stormy"));
}

/// The truth reads back as written, and a reconstruction written through the same writer on
/// the truth's coordinates (no mean wind) reads back too.
#[test]
fn truth_and_reconstruction_round_trip_through_the_reader() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("truth.nc");
    let atmo = write(11, &path);
    let truth = read_truth(&path).expect("read truth");
    assert_eq!(truth.coords, atmo.truth_coordinates(&SMALL));
    assert_eq!(&truth.config(&path).expect("config"), atmo.config());
    assert_eq!(truth.mission_start, "2026-01-01T00:00:00Z");
    let mut r = FileReader::open(&path).expect("open");
    for (k, name) in ["U_N", "U_E", "U_D"].into_iter().enumerate() {
        assert_eq!(truth.wind[k], r.read_var_f32(name).expect("raw"));
        let mean = truth.mean.as_ref().expect("truth has the mean wind");
        assert_eq!(
            mean[k],
            r.read_var_f32(&format!("{name}_mean")).expect("raw")
        );
    }
    let c = &truth.coords;
    let i = truth.index(2, 5, 3, 9);
    let p = SamplePoint {
        north: c.x[9],
        east: c.y[3],
        height: c.z[5],
        t: c.t[2],
    };
    assert_eq!(truth.wind[1][i], atmo.sample(p).e as f32);

    // A "reconstruction": the truth halved, on the truth's coordinates.
    let recon_path = dir.path().join("recon.nc");
    let info = WindFileInfo {
        title: "reconstruction".into(),
        comment: "test".into(),
        mission_start: truth.mission_start.clone(),
        with_mean: false,
        with_standard_error: false,
        config_toml: truth.config_toml.clone(),
        text_attributes: vec![],
        number_attributes: vec![("rmse".into(), 0.5)],
    };
    let n = c.record_len();
    write_wind_netcdf(&recon_path, c, &info, |it, _, rec| {
        for k in 0..3 {
            for (o, v) in rec.wind[k]
                .iter_mut()
                .zip(&truth.wind[k][it * n..(it + 1) * n])
            {
                *o = 0.5 * v;
            }
        }
        Ok(())
    })
    .expect("write recon");
    let recon = read_truth(&recon_path).expect("read recon");
    assert_eq!(recon.coords, truth.coords);
    assert!(recon.mean.is_none());
    for k in 0..3 {
        let half: Vec<f32> = truth.wind[k].iter().map(|v| 0.5 * v).collect();
        assert_eq!(recon.wind[k], half);
    }
}

/// A variable of a hand-made file: its name and dimensions.
type VarSpec<'a> = (&'a str, &'a [&'a str]);

/// Writes a NetCDF file with the given f32 variables on (t, z, y, x) of size 1 each.
fn write_partial(path: &Path, vars: &[VarSpec]) {
    let mut ds = DataSet::new();
    ds.set_unlimited_dim("t", 1).expect("t");
    for d in ["z", "y", "x"] {
        ds.add_fixed_dim(d, 1).expect("dim");
    }
    for d in ["x", "y", "z", "t"] {
        ds.add_var_f64(d, &[d]).expect("coord");
    }
    for (name, dims) in vars {
        ds.add_var_f32(name, dims).expect("var");
    }
    ds.add_global_attr_string("mission_start", "2026-01-01T00:00:00Z")
        .expect("attr");
    let mut w = FileWriter::open(path).expect("create");
    w.set_def(&ds, Version::Offset64Bit, 0).expect("def");
    for d in ["x", "y", "z", "t"] {
        w.write_var_f64(d, &[0.0]).expect("coord");
    }
    for (name, dims) in vars {
        if dims.first() == Some(&"t") {
            w.write_record_f32(name, 0, &[1.0]).expect("record");
        } else {
            w.write_var_f32(name, &[1.0]).expect("value");
        }
    }
    w.close().expect("close");
}

#[test]
fn reader_errors_name_the_file_and_the_variable() {
    let dir = tempfile::tempdir().expect("tempdir");
    let full: &[&str] = &["t", "z", "y", "x"];
    let cases: [(&str, Vec<VarSpec>, &str); 3] = [
        (
            "no_ue.nc",
            vec![("U_N", full), ("U_D", full)],
            "`U_E`: variable missing",
        ),
        (
            "bad_dims.nc",
            vec![("U_N", full), ("U_E", &["t", "z", "x", "y"]), ("U_D", full)],
            "`U_E`: dimensions",
        ),
        (
            "half_mean.nc",
            vec![
                ("U_N", full),
                ("U_E", full),
                ("U_D", full),
                ("U_N_mean", &["t", "z"]),
            ],
            "`U_E_mean`: variable missing",
        ),
    ];
    for (file, vars, expected) in cases {
        let path = dir.path().join(file);
        write_partial(&path, &vars);
        let err = read_truth(&path).expect_err(file).to_string();
        assert!(
            err.contains(file) && err.contains(expected),
            "{file}: {err}"
        );
    }
    let err = read_truth(&dir.path().join("absent.nc"))
        .expect_err("no file")
        .to_string();
    assert!(err.contains("absent.nc"), "{err}");
}

/// The IOOS compliance checker (what data centres run) finds no failed high-priority CF-1.8
/// check in a truth and a reconstruction file. Required when WINDSWARM_REQUIRE_CF is set (CI
/// installs compliance-checker); otherwise skipped when the checker is missing.
#[test]
fn compliance_checker_finds_no_high_priority_cf_failure() {
    let dir = tempfile::tempdir().expect("tempdir");
    let truth = dir.path().join("truth.nc");
    write(7, &truth);
    let grid = read_truth(&truth).expect("read");
    let recon = dir.path().join("recon.nc");
    let info = WindFileInfo {
        title: "reconstruction".into(),
        comment: "test".into(),
        mission_start: grid.mission_start.clone(),
        with_mean: false,
        with_standard_error: false,
        config_toml: None,
        text_attributes: vec![],
        number_attributes: vec![],
    };
    write_wind_netcdf(&recon, &grid.coords, &info, |_, _, _| Ok(())).expect("recon");
    let required = std::env::var_os("WINDSWARM_REQUIRE_CF").is_some();
    for file in [&truth, &recon] {
        let report = dir.path().join("report.json");
        let run = Command::new("compliance-checker")
            .args(["--test=cf:1.8", "--format=json", "-o"])
            .arg(&report)
            .arg(file)
            .output();
        if let Err(e) = &run {
            assert!(!required, "compliance-checker not runnable: {e}");
            eprintln!("skipped: compliance-checker not found");
            return;
        }
        let text = std::fs::read_to_string(&report).expect("checker wrote no report");
        let json: serde_json::Value = serde_json::from_str(&text).expect("report is JSON");
        let high = json["cf:1.8"]["high_priorities"]
            .as_array()
            .expect("high_priorities");
        let failed: Vec<String> = high
            .iter()
            .filter(|c| c["value"][0].as_f64() < c["value"][1].as_f64())
            .map(|c| format!("{}: {}", c["name"], c["msgs"]))
            .collect();
        let medium = json["cf:1.8"]["medium_priorities"]
            .as_array()
            .expect("medium_priorities");
        let warned: Vec<String> = medium
            .iter()
            .filter(|c| c["value"][0].as_f64() < c["value"][1].as_f64())
            .map(|c| c["name"].to_string())
            .collect();
        eprintln!(
            "{}: {} high-priority checks, {} failed; medium-priority warnings: {warned:?}",
            file.display(),
            high.len(),
            failed.len()
        );
        assert!(failed.is_empty(), "{}: {failed:#?}", file.display());
    }
}

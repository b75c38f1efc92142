//! The study's bookkeeping on tiny cases (coarse truth, 60 s mission, a few steps): shards
//! cover every case exactly once, completed cases are skipped on rerun, and merging shard
//! directories gives the unsharded summary; the figures are drawn.

use std::path::{Path, PathBuf};

use pinn::data::ObservationSource;
use pinn::loss::LossConfig;
use pinn::method::Method;
use pinn::model::PinnConfig;
use pinn::oi::OiConfig;
use pinn::reconstruct::{ReconstructConfig, ReconstructOutput};
use pinn::scores::GridSpec;
use pinn::study::case::{BoxKind, MissionKind};
use pinn::study::summary::write_summary;
use pinn::study::{Case, RunSpec, Shard, StudySpec, result_path, run_study};
use pinn::training::TrainConfig;
use sim_host::atmosphere::Regime;
use sim_host::flight::sensors::NoiseMode;

fn tiny() -> (StudySpec, RunSpec) {
    let spec = StudySpec {
        formations: vec![4, 5],
        seeds: 2,
        first_seed: 3,
        boxes: vec![BoxKind::Paper],
        missions: vec![MissionKind::Profile],
    };
    let train = TrainConfig::new(
        PinnConfig::new().with_width(16).with_depth(2),
        LossConfig::new(),
    )
    .with_steps(4)
    .with_data_batch(128)
    .with_colloc_batch(128);
    let run = RunSpec {
        regime: Regime::Moderate,
        noise: NoiseMode::None,
        observations: ObservationSource::Truth,
        weights: None,
        vehicle: None,
        reconstruct: ReconstructConfig {
            methods: vec![Method::Oi, Method::Pinn],
            oi: OiConfig::default(),
            train,
            grid: GridSpec {
                horizontal: 4,
                levels: 8,
                t_step: 20.0,
            },
        },
        output: ReconstructOutput {
            out: PathBuf::new(),
            stride: 4,
            t_step: 20.0,
            progress: false,
        },
        coarse_grid: Some((16, 24)),
        duration_s: Some(60.0),
        figures: false,
        ignore_mast: false,
    };
    (spec, run)
}

fn case_dirs(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().join("result.json").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn shards_skip_and_merge_agree_with_the_whole_study() {
    let root = std::env::temp_dir().join(format!("pinn-study-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let (spec, run) = tiny();
    let cases: Vec<Case> = spec.cases().unwrap();
    assert_eq!(cases.len(), 4);

    let whole = root.join("whole");
    assert_eq!(run_study(&whole, &cases, Shard::ALL, &run).unwrap(), (4, 0));
    let names: Vec<String> = {
        let mut v: Vec<String> = cases.iter().map(Case::name).collect();
        v.sort();
        v
    };
    assert_eq!(case_dirs(&whole), names);

    // Skip on rerun: nothing runs, and the results are untouched.
    let first = result_path(&whole, &cases[1]);
    let before = std::fs::read(&first).unwrap();
    let stamp = std::fs::metadata(&first).unwrap().modified().unwrap();
    assert_eq!(run_study(&whole, &cases, Shard::ALL, &run).unwrap(), (0, 4));
    assert_eq!(std::fs::read(&first).unwrap(), before);
    assert_eq!(
        std::fs::metadata(&first).unwrap().modified().unwrap(),
        stamp
    );
    // A rerun with settings the case names do not carry is refused, not skipped or overwritten.
    let (_, mut noisy) = tiny();
    noisy.noise = NoiseMode::Typical;
    let e = format!(
        "{:#}",
        run_study(&whole, &cases, Shard::ALL, &noisy).unwrap_err()
    );
    assert!(
        e.contains("other settings") && e.contains("noise none") && e.contains("typical"),
        "{e}"
    );
    assert_eq!(std::fs::read(&first).unwrap(), before);

    // Two shards: disjoint, together every case.
    let (a, b) = (root.join("shard1"), root.join("shard2"));
    let s1: Shard = "1/2".parse().unwrap();
    let s2: Shard = "2/2".parse().unwrap();
    // The shards also draw Figures 11-13 (which must not change any result).
    let (_, mut with_figures) = tiny();
    with_figures.figures = true;
    assert_eq!(run_study(&a, &cases, s1, &with_figures).unwrap(), (2, 0));
    assert_eq!(run_study(&b, &cases, s2, &with_figures).unwrap(), (2, 0));
    let fig_dir = a.join(cases[0].name());
    for f in [
        "slice_xy.png",
        "slice_xy_un.png",
        "slice_yz_ue.png",
        "slice_xz_ud.png",
        "series_un.png",
        "profile_speed.png",
        "profile_direction.png",
    ] {
        let bytes = std::fs::read(fig_dir.join(f)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "{f} is not a PNG");
    }
    let (da, db) = (case_dirs(&a), case_dirs(&b));
    assert!(da.iter().all(|n| !db.contains(n)));
    let mut both = [da, db].concat();
    both.sort();
    assert_eq!(both, names);

    // The merged summary is the unsharded one, byte for byte.
    let t_whole = write_summary(&[&whole], &whole).unwrap();
    let merged = root.join("merged");
    let t_merged = write_summary(&[&a, &b], &merged).unwrap();
    assert_eq!(t_merged, t_whole);
    for f in ["summary.csv", "summary.json", "turbulence.csv"] {
        let same = std::fs::read(merged.join(f)).unwrap() == std::fs::read(whole.join(f)).unwrap();
        assert!(
            same,
            "{f} of the merged shards differs from the whole study's"
        );
    }
    // Two seeds per cell, and the paper's row beside ours.
    assert!(t_whole.contains("seeds [3, 4]"), "{t_whole}");
    assert!(t_whole.contains("paper Table 1"), "{t_whole}");
    let csv = std::fs::read_to_string(whole.join("summary.csv")).unwrap();
    // Per cell: the interpolation (five scores and three calibrations), then six fields (its
    // mean part, the PINN, two baselines, the plane-mean reference and the mean branch's
    // least-squares fit alone) x five scores ((a), (b) over the grid, near and far, (c)).
    assert_eq!(csv.lines().count(), 1 + 2 * (8 + 6 * 5), "{csv}");
    assert!(csv.contains(",oi,calibration_near,"), "{csv}");
    assert!(csv.contains(",plane_mean_of_truth,c_mean_truth,"), "{csv}");
    assert!(
        csv.contains(",mean_fit_of_estimates,c_mean_truth,"),
        "{csv}"
    );
    // The turbulence the swarm measured: per cell its bands' sigma_u, sigma_v, sigma_w, then L
    // beside the truth's synthesis L.
    let turb = std::fs::read_to_string(whole.join("turbulence.csv")).unwrap();
    assert!(
        turb.starts_with(pinn::study::turbulence::CSV_HEADER),
        "{turb}"
    );
    assert_eq!(turb.matches(",length_scale,,,").count(), 2, "{turb}");
    for q in ["sigma_u", "sigma_v", "sigma_w"] {
        assert!(turb.contains(&format!(",{q},0,")), "{turb}");
    }
    assert!(
        turb.lines()
            .filter(|l| l.contains(",length_scale,"))
            .all(|l| l.split(',').nth(12) == Some("100.000000")),
        "{turb}"
    );

    // A result that disagrees with another directory's copy of the same case is refused.
    let p = result_path(&b, &cases[1]);
    let text = std::fs::read_to_string(&p).unwrap();
    let tampered = text.replacen("\"n_observations\": ", "\"n_observations\": 1", 1);
    std::fs::write(&p, tampered).unwrap();
    let e = write_summary(&[&whole, &b], &merged).unwrap_err();
    assert!(format!("{e:#}").contains(&cases[1].name()), "{e:#}");
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn the_calibrated_mission_conditions_on_its_mast_unless_told_to_ignore_it() {
    let root = std::env::temp_dir().join(format!("pinn-study-mast-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let (mut spec, run) = tiny();
    spec.formations = vec![5];
    spec.seeds = 1;
    spec.missions = vec![MissionKind::Calibrated];
    let cases = spec.cases().unwrap();
    let (with, without) = (root.join("mast"), root.join("ignored"));
    assert_eq!(run_study(&with, &cases, Shard::ALL, &run).unwrap(), (1, 0));
    let ignoring = RunSpec {
        ignore_mast: true,
        ..tiny().1
    };
    assert_eq!(
        run_study(&without, &cases, Shard::ALL, &ignoring).unwrap(),
        (1, 0)
    );
    assert!(with.join(cases[0].name()).join("mast.csv").is_file());
    assert!(!without.join(cases[0].name()).join("mast.csv").exists());
    let label = |dir: &Path| {
        write_summary(&[dir], dir).unwrap();
        let csv = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
        csv.lines()
            .nth(1)
            .unwrap()
            .split(',')
            .nth(5)
            .unwrap()
            .to_string()
    };
    assert_eq!(label(&with), "truth+mast");
    assert_eq!(label(&without), "truth");
    // A result with the mast is not kept for a run that ignores it.
    let e = format!(
        "{:#}",
        run_study(&with, &cases, Shard::ALL, &ignoring).unwrap_err()
    );
    assert!(e.contains("other settings"), "{e}");
    let _ = std::fs::remove_dir_all(&root);
}

//! `pinn`: physics-informed reconstruction of the wind field from a swarm flight.

use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};
use pinn::data::ObservationSource;
use pinn::method::Method;
use pinn::options::{OiArgs, TrainOptions};
use pinn::reconstruct::{
    ReconstructConfig, ReconstructInput, ReconstructOptions, ReconstructOutput, print_report,
    reconstruct,
};
use pinn::scores::GridSpec;
use pinn::study::case::{BoxKind, MissionKind};
use pinn::study::summary::write_summary;
use pinn::study::{RunSpec, Shard, StudySpec, run_study};
use sim_host::atmosphere::Regime;
use sim_host::blob_choice::{LogWeightsArgs, WeightsChoice};
use sim_host::estimator_setup::AirframeArgs;
use sim_host::flight::sensors::NoiseMode;
use sim_host::protocol::SeedSets;

#[derive(Parser)]
#[command(
    name = "pinn",
    about = "PINN reconstruction of the 4-D wind field from a swarm flight"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Train on one flight's observations, write the field, print the labelled scores.
    Reconstruct(Box<ReconstructArgs>),
    /// Fly, estimate and reconstruct every case of a study (or one shard of it), skip cases
    /// done before, and print the paper's Table 1 beside ours; `--merge` joins shard dirs.
    Study(Box<StudyArgs>),
}

#[derive(clap::Args)]
struct StudyArgs {
    /// Swarm sizes, each flown in its formation preset (4 square4, 5 cross5, 6 grid2x3, 7 hex7, 9 grid3x3, 12 grid3x4, 16 grid4x4).
    #[arg(long, value_delimiter = ',', default_value = "4,5,6,7,9,12")]
    formations: Vec<usize>,
    /// Truth regime.
    #[arg(long, default_value = "moderate")]
    regime: Regime,
    /// Seeds per cell.
    #[arg(long, default_value_t = 5, conflicts_with = "seed_set")]
    seeds: usize,
    /// The first seed (seed index i is seed first_seed + i).
    #[arg(long, default_value_t = 1, conflicts_with = "seed_set")]
    first_seed: u64,
    /// A set of seeds.toml by name (e.g. reconstruction-report): its first seed and count.
    #[arg(long)]
    seed_set: Option<String>,
    /// Output directory: <out>/<case>/result.json per case, summary.csv and summary.json
    /// (and turbulence.csv: the turbulence statistics, where the interpolation ran).
    #[arg(long)]
    out: PathBuf,
    /// Estimator weight blob for `--observations core` (as `trainer export` writes), or
    /// `physics` for the drag inversion alone; default: the shipped blob for --noise.
    #[arg(long)]
    weights: Option<WeightsChoice>,
    /// Sensor noise the vehicles' logged states carry: none (the paper's exact states; the
    /// shipped weights/default.bin) or typical (weights/typical.bin).
    #[arg(long, default_value = "none")]
    noise: NoiseMode,
    /// Run only cases with index % N == K - 1 (K/N, 1-based).
    #[arg(long, default_value = "1/1")]
    shard: Shard,
    /// Truth boxes, comma-separated: paper (210 m) and/or wide (840 m, scored in its central 210 m).
    #[arg(long = "box", value_delimiter = ',', default_value = "paper")]
    boxes: Vec<BoxKind>,
    /// Missions, comma-separated: profile (the paper's), staggered, updown, calibrated (the
    /// paper's climb after a 60 s hover beside a mast, each vehicle's constant error measured
    /// against it).
    #[arg(long = "mission", value_delimiter = ',', default_value = "profile")]
    missions: Vec<MissionKind>,
    /// Coarse truth for quick checks: NXY,NZ grid points (default: the box's own grid).
    #[arg(long, value_delimiter = ',', num_args = 2)]
    coarse_grid: Option<Vec<usize>>,
    /// Mission length override, s (default: the mission's own).
    #[arg(long)]
    duration: Option<f64>,
    /// Also draw Figures 11-13 into each case's directory.
    #[arg(long)]
    figures: bool,
    /// The calibrated mission flown without giving the reconstruction its mast (the control
    /// the mast is measured against).
    #[arg(long)]
    ignore_mast: bool,
    /// Join the result.json of these study (shard) directories into <out>'s summary; runs nothing.
    #[arg(long, num_args = 1..)]
    merge: Vec<PathBuf>,
    #[command(flatten)]
    train: TrainArgs,
    /// The vehicle every case flies and the core inverts (its `[airframe]`, controller and
    /// log rate); default: the paper's.
    #[command(flatten)]
    airframe: AirframeArgs,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Options every reconstruction shares: methods, observations, network, loss, training, outputs.
#[derive(clap::Args)]
struct TrainArgs {
    /// Reconstruction methods, comma-separated: oi (optimal interpolation, with its standard
    /// deviation) and/or pinn; the first is written to the output file.
    #[arg(long = "method", value_delimiter = ',', default_value = "oi")]
    methods: Vec<Method>,
    #[command(flatten)]
    oi: OiArgs,
    /// Observations: `core` (the estimator replayed over the log) or `truth` (the logged wind);
    /// for analysis, `core-less-common-bias` / `core-less-vehicle-bias` (the core's estimates
    /// less the swarm's common / each vehicle's constant error against the logged wind).
    #[arg(long, default_value = "core")]
    observations: ObservationSource,
    #[command(flatten)]
    options: TrainOptions,
    /// recon.nc: every n-th node of the truth grid.
    #[arg(long, default_value_t = 4)]
    stride: usize,
    /// recon.nc: time between records, s.
    #[arg(long, default_value_t = 20.0)]
    t_step: f64,
}

#[derive(clap::Args)]
struct ReconstructArgs {
    /// Flight log of the mission (flight.csv from `windswarm run` or `sim-host fly`).
    #[arg(long)]
    mission: PathBuf,
    /// Output NetCDF; <stem>.json (scores, scaling, config) and <stem>.loss.csv go beside it.
    #[arg(long)]
    out: PathBuf,
    /// Estimator weights for `--observations core` (ignored with `truth`).
    #[command(flatten)]
    weights: LogWeightsArgs,
    /// Truth file (truth.nc) whose stored configuration rebuilds the atmosphere.
    #[arg(long)]
    truth: Option<PathBuf>,
    /// Truth regime when no --truth is given.
    #[arg(long, default_value = "moderate")]
    regime: Regime,
    /// Truth seed when no --truth is given.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// A mast's wind record (`t,n,e,d,wind_n,wind_e,wind_d`, as `sim-host fly --mast-out`
    /// writes) the vehicles hovered beside (within 25 m, 5 m of its height; every vehicle at
    /// least 20 s): the optimal interpolation conditions on the mast's record over that time
    /// as an unbiased reference, which tells the swarm's shared constant error from the wind
    /// (the PINN does not read it).
    #[arg(long)]
    mast: Option<PathBuf>,
    #[command(flatten)]
    train: TrainArgs,
    /// For `--observations core`: the vehicle that flew (its `[airframe]` and log rate);
    /// default: the airframe the blob was trained for.
    #[command(flatten)]
    airframe: AirframeArgs,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

fn main() -> std::process::ExitCode {
    sim_host::cli_error::exit_code(try_main())
}

fn try_main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Reconstruct(a) => {
            // Truth observations run no estimator, so they need no weights (nor --noise).
            let weights = match a.train.observations.runs_core() {
                true => a.weights.resolve()?,
                false => None,
            };
            let opts = ReconstructOptions {
                input: ReconstructInput {
                    flight_log: a.mission,
                    observations: a.train.observations,
                    weights,
                    vehicle: a.airframe.load()?,
                    truth: a.truth,
                    regime: a.regime,
                    seed: a.seed,
                    mast: a.mast,
                },
                config: a.train.config(),
                output: a.train.output(a.out, a.quiet),
            };
            let report = reconstruct(&opts)?;
            print_report(&report);
            Ok(())
        }
        Command::Study(a) => study(*a),
    }
}

fn study(a: StudyArgs) -> anyhow::Result<()> {
    if !a.merge.is_empty() {
        let dirs: Vec<&Path> = a.merge.iter().map(PathBuf::as_path).collect();
        print!("{}", write_summary(&dirs, &a.out)?);
        println!(
            "wrote {}/summary.csv and summary.json (turbulence.csv where the interpolation ran)",
            a.out.display()
        );
        return Ok(());
    }
    let sets = SeedSets::shipped();
    let (first_seed, seeds) = match &a.seed_set {
        Some(name) => {
            let set = sets.set(name)?;
            (set.first, set.count as usize)
        }
        None => (a.first_seed, a.seeds),
    };
    let listed: Vec<u64> = (0..seeds as u64).map(|i| first_seed + i).collect();
    eprintln!(
        "seeds {first_seed} to {}: {}",
        first_seed + seeds.saturating_sub(1) as u64,
        sets.describe(&listed)
    );
    let spec = StudySpec {
        formations: a.formations.clone(),
        seeds,
        first_seed,
        boxes: a.boxes.clone(),
        missions: a.missions.clone(),
    };
    let cases = spec.cases().map_err(anyhow::Error::msg)?;
    let weights = match a.train.observations.runs_core() {
        true => a.weights.clone().unwrap_or_default().resolve(a.noise)?,
        false => None,
    };
    let run = RunSpec {
        regime: a.regime,
        noise: a.noise,
        observations: a.train.observations,
        weights,
        vehicle: a.airframe.load()?,
        reconstruct: a.train.config(),
        // The study names each case's recon.nc.
        output: a.train.output(PathBuf::new(), a.quiet),
        coarse_grid: a.coarse_grid.as_deref().map(|g| (g[0], g[1])),
        duration_s: a.duration,
        figures: a.figures,
        ignore_mast: a.ignore_mast,
    };
    let (ran, skipped) = run_study(&a.out, &cases, a.shard, &run)?;
    eprintln!(
        "shard {}/{}: {ran} cases run, {skipped} done before, of {} in the study",
        a.shard.part,
        a.shard.count,
        cases.len()
    );
    print!("{}", write_summary(&[a.out.as_path()], &a.out)?);
    println!(
        "wrote {}/summary.csv and summary.json (turbulence.csv where the interpolation ran)",
        a.out.display()
    );
    Ok(())
}

impl TrainArgs {
    /// How to reconstruct, from these options.
    fn config(&self) -> ReconstructConfig {
        ReconstructConfig {
            methods: self.methods.clone(),
            oi: self.oi.config(),
            train: self.options.config(),
            grid: GridSpec::default(),
        }
    }

    /// What to write: recon.nc at `out` (with its report and loss curve beside it).
    fn output(&self, out: PathBuf, quiet: bool) -> ReconstructOutput {
        ReconstructOutput {
            out,
            stride: self.stride,
            t_step: self.t_step,
            progress: !quiet,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pinn::oi::OiConfig;

    /// Every prior flag reaches the configuration (the OI's from `OiConfig::from_flags`).
    #[test]
    fn the_prior_flags_reach_the_configuration() {
        let cli = Cli::parse_from([
            "pinn",
            "reconstruct",
            "--mission",
            "m.csv",
            "--out",
            "r.nc",
            "--method",
            "oi,pinn",
            "--periodic",
            "--oi-vertical-mean",
            "zero",
            "--oi-gust",
            "--oi-layer-time-scale",
            "estimate",
            "--oi-layer-shape",
            "exponential",
        ]);
        let Command::Reconstruct(a) = cli.command else {
            panic!("not reconstruct");
        };
        let c = a.train.config();
        assert_eq!(c.methods, vec![Method::Oi, Method::Pinn]);
        assert!(c.oi.gust && c.oi.periodic.is_some());
        assert_eq!(c.oi.vertical_mean, pinn::oi::VerticalMean::Zero);
        assert_eq!(c.oi.layer_time_scale_s, None);
        assert_eq!(c.oi.layer_shape, pinn::oi::LayerShape::Exponential);
        let plain = Cli::parse_from(["pinn", "reconstruct", "--mission", "m", "--out", "r"]);
        let Command::Reconstruct(p) = plain.command else {
            panic!("not reconstruct");
        };
        let d = p.train.config().oi;
        assert_eq!(d, OiConfig::default());
    }
}

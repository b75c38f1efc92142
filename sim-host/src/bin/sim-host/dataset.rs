//! `sim-host dataset`: many realizations across regimes, flown in parallel, into a directory
//! of flight logs with a manifest and the wind histogram.

use indicatif::{ProgressBar, ProgressStyle};
use sim_host::atmosphere::Regime;
use sim_host::dataset::{
    AirframeRanges, AtmosphereSource, DatasetSpec, HISTOGRAM, MANIFEST, generate,
};
use sim_host::flight::options::PlanOptions;
use sim_host::protocol::SeedSets;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct DatasetArgs {
    /// Wind regimes, assigned round-robin: realization r gets regimes[r % count].
    #[arg(long, value_delimiter = ',', default_value = "low,moderate,high")]
    regimes: Vec<Regime>,
    /// Number of realizations (the paper's training set: 75).
    #[arg(long, default_value_t = 75, conflicts_with = "seed_set")]
    realizations: usize,
    /// Base seed: realization r uses seed + r.
    #[arg(long, required_unless_present = "seed_set")]
    seed: Option<u64>,
    /// A set of seeds.toml by name (e.g. estimator-report): its first seed and count.
    #[arg(long)]
    seed_set: Option<String>,
    #[command(flatten)]
    plan: PlanOptions,
    /// Domain randomisation: each realization flies its own vehicle, drag x0.7-1.3, mass
    /// x0.9-1.1, motor lag x1-2 and thrust scale x0.9-1.1 of the configuration's, drawn from
    /// its seed (recorded in the manifest); the estimator's airframe stays the configuration's.
    #[arg(long)]
    randomise_airframe: bool,
    /// Output directory (created if missing).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: DatasetArgs) -> anyhow::Result<()> {
    let plan = args.plan.plan()?;
    let sets = SeedSets::shipped();
    let (seed, realizations) = match &args.seed_set {
        Some(name) => {
            let set = sets.set(name)?;
            (set.first, set.count as usize)
        }
        None => (args.seed.unwrap_or_default(), args.realizations),
    };
    let seeds: Vec<u64> = (0..realizations as u64).map(|r| seed + r).collect();
    println!(
        "{realizations} realizations from seed {seed}: {}",
        sets.describe(&seeds)
    );
    let bar = ProgressBar::new(realizations as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} realizations, eta {eta}",
        )?
        .progress_chars("=> "),
    );
    let started = Instant::now();
    let (vehicles, duration) = (plan.formation.len(), plan.mission.duration_s);
    let spec = DatasetSpec {
        regimes: args.regimes,
        realizations,
        seed,
        plan,
        randomise: args
            .randomise_airframe
            .then_some(AirframeRanges::ROBUSTNESS),
        out_dir: args.out.clone(),
    };
    let manifest = generate(spec, &AtmosphereSource, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let rows: usize = manifest.flights.iter().map(|f| f.summary.rows).sum();
    println!(
        "wrote {} flights ({} vehicles x {} s, {rows} rows) to {} in {wall:.1} s on {} threads; manifest {}, histogram {}",
        manifest.flights.len(),
        vehicles,
        duration,
        args.out.display(),
        rayon::current_num_threads(),
        MANIFEST,
        HISTOGRAM
    );
    let off: Vec<String> = manifest
        .flights
        .iter()
        .filter(|f| !f.summary.report.domain_exits.is_empty())
        .map(|f| {
            format!(
                "{} ({} vehicles)",
                f.index,
                f.summary.report.domain_exits.len()
            )
        })
        .collect();
    if !off.is_empty() {
        println!(
            "  warning: in {} flights vehicles were blown off station out of the wind domain \
             (wind beyond what the vehicle can hold against): {}; see `domain_exits` in the manifest",
            off.len(),
            off.join(", ")
        );
    }
    let w = &manifest.wind;
    for line in w.lines() {
        println!("  {line}");
    }
    Ok(())
}

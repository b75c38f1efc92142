//! `sim-host robustness`: the mismatched-airframe study (perturbed vehicles replayed with the
//! true, the paper's and the identified airframe) into result files and tables.

use rayon::prelude::*;
use sim_host::blob_choice::WeightsBlob;
use sim_host::output::write_atomic;
use sim_host::protocol::SeedSets;
use sim_host::robustness::{
    CELLS, IDENTIFICATION_HEADER, calibration_markdown, check_cell, check_csv, check_markdown,
    identification_error, identification_row, identify_cell, run_cell, sensitivity_markdown,
    summary_markdown, write_csv,
};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct RobustnessArgs {
    /// The seed set (seeds.toml) the flights are drawn from.
    #[arg(long, default_value = "robustness-report")]
    seed_set: String,
    /// Use only the first N seeds of the set.
    #[arg(long)]
    seeds: Option<usize>,
    /// Folder for results.csv, identification.csv, check.csv and summary.md.
    #[arg(long)]
    out_dir: PathBuf,
    /// Another exact-state blob to score beside `default.bin` (e.g. one trained with the
    /// airframe randomised: `sim-host dataset --randomise-airframe`).
    #[arg(long)]
    extra_weights: Option<PathBuf>,
    /// Identification flights per vehicle, each in its own wind and noise draw, identified
    /// together (`sim-host identify --log a.csv --log b.csv ...`); the first is the same for
    /// any number.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=10))]
    identification_flights: u32,
}

pub fn run(args: RobustnessArgs) -> anyhow::Result<()> {
    let sets = SeedSets::shipped();
    let set = sets.set(&args.seed_set)?;
    let seeds: Vec<u64> = set.seeds().take(args.seeds.unwrap_or(usize::MAX)).collect();
    let jobs: Vec<(u64, usize)> = seeds
        .iter()
        .flat_map(|&s| (0..CELLS.len()).map(move |c| (s, c)))
        .collect();
    let extra = args
        .extra_weights
        .as_deref()
        .map(WeightsBlob::read)
        .transpose()?;
    let started = std::time::Instant::now();
    type CellResult = (
        String,
        sim_host::robustness::IdentificationError,
        Vec<sim_host::robustness::ResultRow>,
        Vec<sim_host::robustness::CheckRow>,
    );
    let results: Vec<CellResult> = jobs
        .par_iter()
        .map(|&(seed, c)| {
            let cell = &CELLS[c];
            let id = identify_cell(cell, seed, args.identification_flights as usize)
                .map_err(|e| anyhow::anyhow!("seed {seed}, {}: {e}", cell.name))?;
            let rows = run_cell(cell, seed, &id, extra.as_ref())
                .map_err(|e| anyhow::anyhow!("seed {seed}, {}: {e}", cell.name))?;
            let checks = check_cell(cell, seed, &id)
                .map_err(|e| anyhow::anyhow!("seed {seed}, {}: {e}", cell.name))?;
            Ok((
                identification_row(seed, cell, &id),
                identification_error(seed, cell, &id),
                rows,
                checks,
            ))
        })
        .collect::<anyhow::Result<_>>()?;
    std::fs::create_dir_all(&args.out_dir)?;
    let mut ident = format!("{IDENTIFICATION_HEADER}\n");
    let (mut errors, mut rows, mut checks) = (Vec::new(), Vec::new(), Vec::new());
    for (line, e, r, c) in results {
        ident.push_str(&line);
        ident.push('\n');
        errors.push(e);
        rows.extend(r);
        checks.extend(c);
    }
    let cells: Vec<&str> = CELLS.iter().map(|c| c.name).collect();
    let write = |name: &str, text: &str| {
        let path = args.out_dir.join(name);
        write_atomic(&path, text.as_bytes())
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))
    };
    write("results.csv", &write_csv(&rows))?;
    write("identification.csv", &ident)?;
    write("check.csv", &check_csv(&checks))?;
    let flights = match args.identification_flights {
        1 => String::new(),
        n => format!(
            "Each vehicle identified from {n} identification flights together, each its own wind and noise draw.\n\n"
        ),
    };
    let summary = flights
        + &summary_markdown(&rows, &cells)
        + &sensitivity_markdown(&rows, &errors)
        + &calibration_markdown(&errors)
        + &check_markdown(&checks, &cells);
    write("summary.md", &summary)?;
    println!(
        "robustness: {} cells x {} seeds ({}) in {:.0} s -> {}",
        CELLS.len(),
        seeds.len(),
        sets.describe(&seeds),
        started.elapsed().as_secs_f64(),
        args.out_dir.display()
    );
    print!("{summary}");
    Ok(())
}

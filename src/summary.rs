//! The summary table the job prints at its end: local estimation and reconstruction scores
//! beside the paper's, every row labelled with what it is scored against.

use pinn::scores::Scores;
use sim_host::eval::metrics::ComponentErrors;

use crate::pipeline::PipelineReport;

fn local_row(name: &str, e: &ComponentErrors) {
    let (r, p) = (e.rmse, e.relative_error_pct);
    println!(
        "  {name:<40} {:>7.3} {:>7.3} {:>7.3}  | {:>6.2} {:>6.2} {:>6.2}",
        r.n, r.e, r.d, p.n, p.e, p.d
    );
}

fn recon_row(name: &str, s: &Scores) {
    let r = s.rmse;
    println!(
        "  {name:<40} {:>7.3} {:>7.3} {:>7.3}  {:>8.3}",
        r.n, r.e, r.d, s.rms_over_components
    );
}

/// Prints the two tables and the stage times of `r`.
pub fn print_summary(r: &PipelineReport) {
    let s = &r.score;
    println!();
    println!(
        "== summary: {} ({} UAS), regime {}, seed {}, noise {}",
        r.formation,
        r.vehicles,
        r.wind
            .regime
            .map_or_else(|| "from file".to_string(), |g| g.to_string()),
        match (r.wind.seed, &r.seed_standing) {
            (Some(s), Some(standing)) => format!("{s} ({standing})"),
            (Some(s), None) => s.to_string(),
            (None, _) => "from file".to_string(),
        },
        r.noise
    );
    println!("local wind estimates: {}", r.estimator);
    println!(
        "  {} samples scored ({} network, {} drag inversion outside the training envelope, {} \
         drag inversion otherwise); not scored: {} warming up, {} held",
        s.vs_raw_truth.samples,
        s.from_network,
        s.outside_envelope,
        s.from_physics_other,
        s.warming_up,
        s.held
    );
    println!(
        "  {:<40} {:>7} {:>7} {:>7}  | {:>6} {:>6} {:>6}",
        "RMSE [m/s] | relative error [%]", "N", "E", "D", "N", "E", "D"
    );
    local_row("estimator vs labels (filtered truth)", &s.vs_filtered_truth);
    local_row("estimator vs raw truth", &s.vs_raw_truth);
    local_row("physics alone vs labels", &s.physics_vs_filtered_truth);
    local_row("physics alone vs raw truth", &s.physics_vs_raw_truth);
    match &r.paper_bilstm {
        Some(p) => {
            let e = ComponentErrors {
                rmse: p.rmse,
                relative_error_pct: p.relative_error_pct,
                ..ComponentErrors::default()
            };
            local_row(&format!("paper Bi-LSTM, {} (vs labels)", p.regime), &e);
        }
        None => println!("  paper Bi-LSTM: no regime (wind read from a file)"),
    }

    let c = &r.reconstruction.report;
    println!(
        "reconstruction ({} in recon.nc) from {} core estimates, PINN training {:.1} s; truth: {}",
        c.default, c.n_observations, c.train_s, c.truth
    );
    println!(
        "  {:<40} {:>7} {:>7} {:>7}  {:>8}",
        "RMSE [m/s]", "N", "E", "D", "RMS(NED)"
    );
    for (field, m) in c.fields() {
        recon_row(&format!("{field}, (a) at UAS samples"), &m.a_at_samples);
        recon_row(&format!("{field}, (b) vs full truth"), &m.b_full_truth);
        if let Some(near) = &m.b_near_tracks {
            recon_row(&format!("{field}, (b) near the tracks"), near);
        }
        recon_row(&format!("{field}, (c) vs mean truth"), &m.c_mean_truth);
    }
    println!(
        "  (plane mean of truth: the full truth's horizontal mean per height and time, a reference no swarm has;"
    );
    println!(
        "   mean-branch fit: the PINN's mean branch alone at its least-squares fit through the estimates, where training starts)"
    );
    if let Some(oi) = &c.oi {
        let k = &oi.calibration;
        println!(
            "  optimal interpolation: calibration (achieved / predicted std, N E D) grid {:.2} {:.2} {:.2}, near the tracks {:.2} {:.2} {:.2}; L {:.0} +- {:.0} m from the swarm",
            k.grid[0],
            k.grid[1],
            k.grid[2],
            k.near_tracks[0],
            k.near_tracks[1],
            k.near_tracks[2],
            oi.estimated.params.length_scale,
            oi.estimated.length_scale_sigma
        );
        println!(
            "  turbulence the swarm measured per height band, sigma_u sigma_v sigma_w (swarm +- 1-sigma | truth), m/s:"
        );
        for b in &oi.turbulence.bands {
            let cell = |k: usize| {
                format!(
                    "{:.2}+-{:.2}|{:.2}",
                    b.swarm[k], b.swarm_sigma[k], b.truth[k]
                )
            };
            println!(
                "    {:>4.0}-{:<4.0} m  {:<16} {:<16} {:<16}",
                b.height[0],
                b.height[1],
                cell(0),
                cell(1),
                cell(2)
            );
        }
    }
    match &r.reconstruction.paper_table1 {
        Some(p) => println!(
            "  {:<40} {:>7.3} {:>7.3} {:>7.3}  {:>8.3} (overall, as printed)",
            format!("paper Table 1, {} UAS (compare to (c))", p.vehicles),
            p.rmse.n,
            p.rmse.e,
            p.rmse.d,
            p.rmse_overall
        ),
        None => println!("  paper Table 1: no cell for {} UAS", r.vehicles),
    }
    let t = &r.stages;
    println!(
        "stages [s]: atmosphere {:.1}, truth.nc {:.1}, flight {:.1}, estimation {:.1}, reconstruction {:.1}, figures {:.1}; total {:.1}",
        t.atmosphere_s,
        t.truth_export_s,
        t.flight_s,
        t.estimation_s,
        t.reconstruction_s,
        t.figures_s,
        t.total_s
    );
}

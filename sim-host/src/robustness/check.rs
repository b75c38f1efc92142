//! The study's self-consistency column: a second flight of the identification pattern (its
//! own wind and noise), replayed by the drag inversion with each [`Model`], and
//! [`crate::consistency::check`] on it: the test a user can run on a real flight, where no
//! true wind exists, scored here where the right answer is known.

use super::{Cell, Model, StudyError, fly_identification_pattern, physics_replay};
use crate::consistency::{CheckOptions, ConsistencySample, check};
use crate::flight::sensors::NoiseMode;
use crate::formats::flight_log::FlightLog;
use crate::identify::Identification;
use std::collections::BTreeMap;
use std::fmt::Write;

/// Stream label of the check flight's seed: apart from the identification flight's and the
/// evaluated flight's.
const CHECK_FLIGHT: u64 = 0xc4ec;

/// One replay of a check flight.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckRow {
    pub seed: u64,
    pub cell: String,
    /// `true`, `paper` or `identified`.
    pub model: String,
    /// Isotropic gain of the estimated wind on the ground velocity, and its 1-sigma.
    pub gain: [f64; 2],
    /// Heading amplitude N and E, m/s (NaN where the yaw spans too little).
    pub heading: [f64; 2],
    /// True when the check names a dependence (gain or heading beyond 3 sigma and its floor:
    /// [`CheckOptions`]' defaults, as `sim-host consistency` uses them).
    pub flagged: bool,
}

/// The check flight of `cell` for `seed` (the identification pattern, moderate wind, typical
/// noise) replayed with each model.
pub fn check_cell(
    cell: &Cell,
    seed: u64,
    identified: &Identification,
) -> Result<Vec<CheckRow>, StudyError> {
    let config = cell.config(NoiseMode::Typical);
    let log = FlightLog {
        rows: fly_identification_pattern(cell, seed, CHECK_FLIGHT)?,
    };
    let mut out = Vec::new();
    for model in Model::ALL {
        let replayed = physics_replay(&log, &model.params(&config, identified));
        let c = check(
            &ConsistencySample::of_replay(&log, &replayed),
            &CheckOptions::default(),
        )
        .map_err(|e| StudyError::Check(format!("check flight of {}: {e}", cell.name)))?;
        let heading = c
            .heading_amplitude_m_s
            .map_or([f64::NAN; 2], |a| a.map(|m| m.value));
        out.push(CheckRow {
            seed,
            cell: cell.name.into(),
            model: model.name().into(),
            gain: [c.isotropic_gain.value, c.isotropic_gain.sigma],
            heading,
            flagged: !c.is_consistent(),
        });
    }
    Ok(out)
}

const HEADER: &str = "seed,cell,model,gain,gain_sigma,heading_n,heading_e,flagged";

/// The rows as CSV (header first).
pub fn check_csv(rows: &[CheckRow]) -> String {
    let mut s = format!("{HEADER}\n");
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{:.4},{:.4},{:.4},{:.4},{}",
            r.seed, r.cell, r.model, r.gain[0], r.gain[1], r.heading[0], r.heading[1], r.flagged
        );
    }
    s
}

/// The table: per vehicle, per model, the mean gain (mean 1-sigma) and how many of the
/// seeds' check flights the verdict flags; `cells` gives the row order.
pub fn check_markdown(rows: &[CheckRow], cells: &[&str]) -> String {
    let seeds: std::collections::BTreeSet<u64> = rows.iter().map(|r| r.seed).collect();
    let mut by: BTreeMap<(&str, &str), Vec<&CheckRow>> = BTreeMap::new();
    for r in rows {
        by.entry((r.cell.as_str(), r.model.as_str()))
            .or_default()
            .push(r);
    }
    let mut s = format!(
        "Self-consistency on a check flight (the identification pattern again, moderate wind, typical noise, its own seed), drag inversion: the gain of the estimated wind on the ground velocity, mean over {} seeds (mean 1-sigma), and the flights `sim-host consistency` flags (a gain beyond 3 sigma and {}, or a heading amplitude beyond 3 sigma and {} m/s).\n\n",
        seeds.len(),
        CheckOptions::default().gain_floor,
        CheckOptions::default().heading_floor_m_s
    );
    let models = Model::ALL.map(Model::name);
    let _ = writeln!(
        s,
        "| vehicle flown | {} |\n|---|{}",
        models.map(|m| format!("{m} airframe")).join(" | "),
        "---|".repeat(models.len())
    );
    for cell in cells {
        let mut line = format!("| {cell} |");
        for m in models {
            let r = by.get(&(*cell, m)).map(Vec::as_slice).unwrap_or_default();
            if r.is_empty() {
                line.push_str(" - |");
                continue;
            }
            let n = r.len() as f64;
            let gain = r.iter().map(|r| r.gain[0]).sum::<f64>() / n;
            let sigma = r.iter().map(|r| r.gain[1]).sum::<f64>() / n;
            let flagged = r.iter().filter(|r| r.flagged).count();
            let _ = write!(
                line,
                " {gain:+.3} ({sigma:.3}), flagged {flagged} of {} |",
                r.len()
            );
        }
        s.push_str(&line);
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_counts_the_flagged_flights_per_model() {
        let row = |seed, model: &str, gain, flagged| CheckRow {
            seed,
            cell: "drag x1.3".into(),
            model: model.into(),
            gain: [gain, 0.01],
            heading: [f64::NAN; 2],
            flagged,
        };
        let rows = [
            row(1, "paper", -0.14, true),
            row(2, "paper", -0.12, true),
            row(1, "true", 0.01, false),
            row(2, "true", -0.01, true),
        ];
        let t = check_markdown(&rows, &["drag x1.3"]);
        assert!(t.contains("| drag x1.3 | +0.000 (0.010), flagged 1 of 2 | -0.130 (0.010), flagged 2 of 2 | - |"), "{t}");
        assert!(
            check_csv(&rows)
                .lines()
                .nth(1)
                .unwrap()
                .ends_with(",NaN,NaN,true")
        );
    }
}

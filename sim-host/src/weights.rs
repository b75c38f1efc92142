//! Which estimator blob a command uses: the shipped blob that matches the flight's sensor
//! noise, a file the user names, or none (the drag inversion alone). Every command that takes
//! `--weights` resolves it here, so the shipped defaults live in one place.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use crate::flight::sensors::NoiseMode;

/// The `--weights` choice.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum WeightsChoice {
    /// The shipped blob for the flight's noise mode ([`shipped_weights`]); missing is an error.
    #[default]
    ForNoiseMode,
    /// No network: the drag inversion (physics) alone (`--weights physics`).
    Physics,
    /// This blob file.
    File(PathBuf),
}

impl FromStr for WeightsChoice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "" => Err("--weights: expected a blob path or \"physics\"".into()),
            "physics" => Ok(Self::Physics),
            path => Ok(Self::File(PathBuf::from(path))),
        }
    }
}

/// Why no blob could be chosen.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum WeightsError {
    /// The shipped blob of the noise mode is not on disk.
    #[error(
        "{path}: no shipped weights for noise mode {noise} (expected a blob written by \
         `trainer export`); pass --weights PATH, or --weights physics for the drag inversion alone"
    )]
    MissingShipped {
        /// The path looked for.
        path: String,
        /// The noise mode it serves.
        noise: NoiseMode,
    },
    /// A log-reading command was asked for the shipped blob without being told the log's noise.
    #[error(
        "--weights not given and the log's sensor noise not stated: pass --noise none (an \
         exact-state simulation; uses weights/default.bin) or --noise typical (a noisy \
         simulation or a real flight; uses weights/typical.bin), or --weights PATH, or \
         --weights physics for the drag inversion alone"
    )]
    NoiseUnstated,
}

/// The workspace's `weights/` folder (found from the source tree at build time, so it resolves
/// from any working directory of a clone).
pub fn weights_dir() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    here.parent().unwrap_or(here).join("weights")
}

/// The blob shipped for `noise`: `default.bin` for exact states, `typical.bin` for the
/// typical sensor noise (what a real flight carries).
pub fn shipped_weights(noise: NoiseMode) -> PathBuf {
    weights_dir().join(match noise {
        NoiseMode::None => "default.bin",
        NoiseMode::Typical => "typical.bin",
    })
}

impl WeightsChoice {
    /// The blob to load for a flight with `noise`, or `None` for the drag inversion alone. A
    /// missing shipped blob is an error naming its path: never a silent physics-only run.
    pub fn resolve(&self, noise: NoiseMode) -> Result<Option<PathBuf>, WeightsError> {
        match self {
            Self::Physics => Ok(None),
            Self::File(p) => Ok(Some(p.clone())),
            Self::ForNoiseMode => {
                let path = shipped_weights(noise);
                if path.is_file() {
                    Ok(Some(path))
                } else {
                    Err(WeightsError::MissingShipped {
                        path: path.display().to_string(),
                        noise,
                    })
                }
            }
        }
    }
}

/// `--weights` and `--noise` of the commands that read a flight log (`sim-host replay`,
/// `pinn reconstruct`): a log does not say which sensor noise it carries, so the shipped
/// default needs `--noise`; a blob path or `physics` needs nothing else.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct LogWeightsArgs {
    /// Estimator weight blob (as `trainer export` writes), or `physics` for the drag inversion
    /// alone; default: the shipped blob for --noise (weights/default.bin for none,
    /// weights/typical.bin for typical).
    #[arg(long)]
    pub weights: Option<WeightsChoice>,
    /// The log's sensor noise, which picks the shipped blob when --weights is not given: none
    /// (an exact-state simulation) or typical (a noisy simulation or a real flight).
    #[arg(long)]
    pub noise: Option<NoiseMode>,
}

impl LogWeightsArgs {
    /// The blob to load, or `None` for the drag inversion alone.
    pub fn resolve(&self) -> Result<Option<PathBuf>, WeightsError> {
        let choice = self.weights.clone().unwrap_or_default();
        match (&choice, self.noise) {
            (WeightsChoice::ForNoiseMode, None) => Err(WeightsError::NoiseUnstated),
            (_, noise) => choice.resolve(noise.unwrap_or_default()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn choice_parses_and_resolves_by_noise_mode() {
        assert_eq!("physics".parse(), Ok(WeightsChoice::Physics));
        assert_eq!(
            "w/x.bin".parse(),
            Ok(WeightsChoice::File(PathBuf::from("w/x.bin")))
        );
        assert!("".parse::<WeightsChoice>().is_err());
        assert_eq!(WeightsChoice::Physics.resolve(NoiseMode::None), Ok(None));
        let none = shipped_weights(NoiseMode::None);
        let typical = shipped_weights(NoiseMode::Typical);
        assert!(none.ends_with("weights/default.bin") && none.is_absolute());
        assert!(typical.ends_with("weights/typical.bin"));
        assert!(
            !none.starts_with(env!("CARGO_MANIFEST_DIR")),
            "the workspace's weights/, not sim-host's: {}",
            none.display()
        );
        // Present or not, the answer names the blob of the mode: the path, or an error with it.
        for (mode, path) in [(NoiseMode::None, none), (NoiseMode::Typical, typical)] {
            match WeightsChoice::ForNoiseMode.resolve(mode) {
                Ok(p) => assert_eq!(p, Some(path)),
                Err(e) => assert!(e.to_string().contains(&path.display().to_string()), "{e}"),
            }
        }
    }

    #[test]
    fn a_log_command_needs_the_noise_only_for_the_shipped_default() {
        let args = |weights: Option<&str>, noise| LogWeightsArgs {
            weights: weights.map(|w| w.parse().unwrap()),
            noise,
        };
        let e = args(None, None).resolve().unwrap_err();
        assert_eq!(e, WeightsError::NoiseUnstated);
        let msg = e.to_string();
        assert!(
            msg.contains("--noise none") && msg.contains("--noise typical"),
            "{msg}"
        );
        assert_eq!(args(Some("physics"), None).resolve(), Ok(None));
        assert_eq!(
            args(Some("a.bin"), Some(NoiseMode::Typical)).resolve(),
            Ok(Some(PathBuf::from("a.bin")))
        );
        let typical = shipped_weights(NoiseMode::Typical);
        match args(None, Some(NoiseMode::Typical)).resolve() {
            Ok(p) => assert_eq!(p, Some(typical)),
            Err(e) => assert!(
                e.to_string().contains(&typical.display().to_string()),
                "{e}"
            ),
        }
    }
}

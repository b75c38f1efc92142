//! Which estimator blob a run uses: the shipped blob that matches the sensor-noise mode, a file
//! the user names, or none (the drag inversion alone).

use std::path::{Path, PathBuf};
use std::str::FromStr;

use sim_host::flight::sensors::NoiseMode;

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

/// The blob shipped for `noise`, under the workspace's `weights/` folder (found from the
/// workspace root at build time, so it resolves from any working directory of a clone):
/// `default.bin` for exact states, `typical.bin` for the typical sensor noise.
pub fn shipped_weights(noise: NoiseMode) -> PathBuf {
    let name = match noise {
        NoiseMode::None => "default.bin",
        NoiseMode::Typical => "typical.bin",
    };
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("weights")
        .join(name)
}

impl WeightsChoice {
    /// The blob to load for a flight with `noise`, or `None` for the drag inversion alone. A
    /// missing shipped blob is an error naming its path: never a silent physics-only run.
    pub fn resolve(&self, noise: NoiseMode) -> anyhow::Result<Option<PathBuf>> {
        match self {
            Self::Physics => Ok(None),
            Self::File(p) => Ok(Some(p.clone())),
            Self::ForNoiseMode => {
                let p = shipped_weights(noise);
                anyhow::ensure!(
                    p.is_file(),
                    "{}: no shipped weights for noise mode {noise} (expected a blob written by \
                     `trainer export`); pass --weights PATH, or --weights physics for the drag \
                     inversion alone",
                    p.display()
                );
                Ok(Some(p))
            }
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
        assert_eq!(
            WeightsChoice::Physics.resolve(NoiseMode::None).ok(),
            Some(None)
        );
        let none = shipped_weights(NoiseMode::None);
        let typical = shipped_weights(NoiseMode::Typical);
        assert!(none.ends_with("weights/default.bin") && none.is_absolute());
        assert!(typical.ends_with("weights/typical.bin"));
        // Present or not, the answer names the blob of the mode: the path, or an error with it.
        for (mode, path) in [(NoiseMode::None, none), (NoiseMode::Typical, typical)] {
            match WeightsChoice::ForNoiseMode.resolve(mode) {
                Ok(p) => assert_eq!(p, Some(path)),
                Err(e) => assert!(e.to_string().contains(&path.display().to_string()), "{e}"),
            }
        }
    }
}

//! Which estimator blob a command uses: the shipped blob that matches the flight's sensor
//! noise, a file the user names, or none (the drag inversion alone). Every command that takes
//! `--weights` resolves it here, so the shipped defaults live in one place.

use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use estimator_core::Blob;

use crate::flight::sensors::NoiseMode;

/// The `--weights` choice.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum WeightsChoice {
    /// The shipped blob for the flight's noise mode ([`WeightsBlob::shipped`], built in).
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

/// Why no blob could be had.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum WeightsError {
    /// A blob file could not be read.
    #[error("cannot read weights {path}: {message}")]
    Unreadable {
        /// The path as given.
        path: String,
        /// What the system said.
        message: String,
    },
    /// A blob file is not a valid blob.
    #[error("weights {path}: {error}")]
    Invalid {
        /// The path as given.
        path: String,
        /// Why the core refused it.
        error: estimator_core::BlobError,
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

/// `weights/default.bin` and `weights/typical.bin`, built into every binary (47 kB each), so a
/// binary copied out of its clone, or installed by `cargo install`, still has them.
const SHIPPED_DEFAULT: &[u8] = include_bytes!("../../weights/default.bin");
const SHIPPED_TYPICAL: &[u8] = include_bytes!("../../weights/typical.bin");

/// A checked weight blob's bytes and the name it is reported by: the shipped blob's path in the
/// repository, or a file's path as the user gave it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WeightsBlob {
    name: String,
    bytes: Cow<'static, [u8]>,
}

impl WeightsBlob {
    /// The blob shipped for `noise` (built in): `weights/default.bin` for exact states,
    /// `weights/typical.bin` for the typical sensor noise (what a real flight carries).
    pub fn shipped(noise: NoiseMode) -> Self {
        let (name, bytes) = match noise {
            NoiseMode::None => ("weights/default.bin", SHIPPED_DEFAULT),
            NoiseMode::Typical => ("weights/typical.bin", SHIPPED_TYPICAL),
        };
        Self {
            name: name.into(),
            bytes: Cow::Borrowed(bytes),
        }
    }

    /// Reads and checks the blob at `path`; errors name the path as given.
    pub fn read(path: &Path) -> Result<Self, WeightsError> {
        let shown = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| WeightsError::Unreadable {
            path: shown.clone(),
            message: e.to_string(),
        })?;
        Self::from_bytes(&shown, Cow::Owned(bytes))
    }

    /// Checks `bytes` (a blob received over a link, or built in memory); `name` is what
    /// errors and reports call it. Every blob a host tool runs is checked here or in
    /// [`WeightsBlob::read`], which calls this.
    pub fn from_bytes(name: &str, bytes: Cow<'static, [u8]>) -> Result<Self, WeightsError> {
        Blob::new_checked(&bytes).map_err(|error| WeightsError::Invalid {
            path: name.into(),
            error,
        })?;
        Ok(Self {
            name: name.into(),
            bytes,
        })
    }

    /// The checked blob.
    pub fn blob(&self) -> Blob<'_> {
        // Checked when made; the bytes never change.
        match Blob::new_checked(&self.bytes) {
            Ok(b) => b,
            Err(e) => unreachable!("{}: checked when read: {e}", self.name),
        }
    }

    /// The raw bytes (what the link sends to a device).
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// The name it is reported by (a path as given, or the shipped blob's repository path).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Its identity ([`estimator_core::blob::identity`]).
    pub fn id(&self) -> u32 {
        estimator_core::blob::identity(&self.bytes)
    }

    /// `name (blob 0123abcd)`: what reports print, so that a report says which weights it
    /// scored.
    pub fn label(&self) -> String {
        format!("{} (blob {:08x})", self.name, self.id())
    }
}

impl WeightsChoice {
    /// The blob for a flight with `noise`, or `None` for the drag inversion alone.
    pub fn resolve(&self, noise: NoiseMode) -> Result<Option<WeightsBlob>, WeightsError> {
        match self {
            Self::Physics => Ok(None),
            Self::File(p) => WeightsBlob::read(p).map(Some),
            Self::ForNoiseMode => Ok(Some(WeightsBlob::shipped(noise))),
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
    pub fn resolve(&self) -> Result<Option<WeightsBlob>, WeightsError> {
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
        let none = WeightsChoice::ForNoiseMode
            .resolve(NoiseMode::None)
            .unwrap()
            .unwrap();
        let typical = WeightsChoice::ForNoiseMode
            .resolve(NoiseMode::Typical)
            .unwrap()
            .unwrap();
        assert_eq!(none.name(), "weights/default.bin");
        assert_eq!(typical.name(), "weights/typical.bin");
        // The built-in bytes are the repository's files.
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../weights");
        assert_eq!(
            none.bytes(),
            std::fs::read(dir.join("default.bin")).unwrap()
        );
        assert_eq!(
            typical.bytes(),
            std::fs::read(dir.join("typical.bin")).unwrap()
        );
        assert_ne!(none.id(), typical.id());
        assert!(
            none.label().starts_with("weights/default.bin (blob "),
            "{}",
            none.label()
        );
    }

    #[test]
    fn a_file_is_read_checked_and_named_as_given() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("none.bin");
        let e = WeightsChoice::File(missing.clone())
            .resolve(NoiseMode::None)
            .unwrap_err();
        assert!(
            e.to_string().contains(&missing.display().to_string()),
            "{e}"
        );
        let bad = dir.path().join("bad.bin");
        std::fs::write(&bad, b"not a blob").unwrap();
        let e = WeightsBlob::read(&bad).unwrap_err();
        assert!(matches!(e, WeightsError::Invalid { .. }), "{e}");
        let good = dir.path().join("good.bin");
        std::fs::write(&good, WeightsBlob::shipped(NoiseMode::None).bytes()).unwrap();
        let b = WeightsBlob::read(&good).unwrap();
        assert_eq!(b.name(), good.display().to_string());
        assert_eq!(b.id(), WeightsBlob::shipped(NoiseMode::None).id());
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
        let got = args(None, Some(NoiseMode::Typical))
            .resolve()
            .unwrap()
            .unwrap();
        assert_eq!(got, WeightsBlob::shipped(NoiseMode::Typical));
    }
}

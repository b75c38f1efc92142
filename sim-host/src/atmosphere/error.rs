//! Errors of the atmosphere: bad parameters, unreadable configs, failed exports.

use crate::validate::FieldError;
use std::path::PathBuf;

/// Everything that can go wrong building, configuring or exporting an atmosphere.
#[derive(Debug, thiserror::Error)]
pub enum AtmosphereError {
    /// A parameter is out of its valid range; names the field (dotted TOML path, e.g.
    /// `turbulence.length_scale`), the value and what was expected.
    #[error("invalid wind parameter {0}")]
    InvalidParameter(#[from] FieldError),
    /// The config file could not be read.
    #[error("cannot read wind config {}: {source}", path.display())]
    ConfigRead {
        /// The file.
        path: PathBuf,
        /// The I/O failure.
        source: std::io::Error,
    },
    /// The config file is not valid TOML for [`super::WindConfig`] (unknown key, wrong type...).
    #[error("invalid wind config {}: {message}", path.display())]
    ConfigParse {
        /// The file.
        path: PathBuf,
        /// The parser's message, which names the key and its line.
        message: String,
    },
    /// A parameter read from a config file failed validation.
    #[error("invalid wind config {}: {source}", path.display())]
    ConfigInvalid {
        /// The file.
        path: PathBuf,
        /// The failing parameter.
        source: Box<AtmosphereError>,
    },
    /// Writing an output file failed; nothing is left under the final name.
    #[error("cannot write {}: {message}", path.display())]
    Output {
        /// The file that was to be written.
        path: PathBuf,
        /// What failed.
        message: String,
    },
}

impl AtmosphereError {
    pub(crate) fn invalid(
        field: &'static str,
        value: impl ToString,
        expected: &'static str,
    ) -> Self {
        Self::InvalidParameter(FieldError::new(field, value.to_string(), expected))
    }

    pub(crate) fn output(path: &std::path::Path, message: impl ToString) -> Self {
        Self::Output {
            path: path.to_path_buf(),
            message: message.to_string(),
        }
    }
}

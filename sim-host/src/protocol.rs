//! The evaluation protocol: which seeds tuning may look at and which reports are made on,
//! declared once in the repository's `seeds.toml` (built in here) and read by every command.

use std::collections::BTreeMap;
use std::fmt;

use serde::Deserialize;

/// `seeds.toml`, built into every binary.
const SHIPPED: &str = include_str!("../../seeds.toml");

/// What a set of seeds may be used for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SeedUse {
    /// Training, validation, and anything looked at while choosing a recipe or a default.
    Tuning,
    /// Reported results only: nothing is chosen after looking at them.
    Report,
}

/// One named set: seeds `first .. first + count`.
#[derive(Clone, Debug, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedSet {
    /// What the set may be used for.
    #[serde(rename = "use")]
    pub usage: SeedUse,
    /// Its first seed.
    pub first: u64,
    /// Number of seeds.
    pub count: u64,
    /// What it is for, in a sentence.
    pub what: String,
}

impl SeedSet {
    /// True when `seed` is in the set.
    pub fn contains(&self, seed: u64) -> bool {
        seed >= self.first && seed - self.first < self.count
    }

    /// The seeds, in order.
    pub fn seeds(&self) -> impl Iterator<Item = u64> + '_ {
        self.first..self.first + self.count
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    sets: BTreeMap<String, SeedSet>,
}

/// Why a seeds file was refused.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum ProtocolError {
    /// Not the expected TOML.
    #[error("{source_name}: {message}")]
    Parse {
        /// The file.
        source_name: String,
        /// What the parser said.
        message: String,
    },
    /// A tuning set and a reporting set share seeds.
    #[error("{source_name}: sets {tuning} (tuning) and {report} (report) share seed {seed}")]
    Overlap {
        /// The file.
        source_name: String,
        /// The tuning set.
        tuning: String,
        /// The reporting set.
        report: String,
        /// A seed in both.
        seed: u64,
    },
    /// A set with no seeds.
    #[error("{source_name}: set {set} has count 0")]
    Empty {
        /// The file.
        source_name: String,
        /// The set.
        set: String,
    },
    /// A set asked for by name is not declared.
    #[error("no seed set {name:?} in seeds.toml; declared: {declared}")]
    UnknownSet {
        /// The name asked for.
        name: String,
        /// The declared names, comma-separated.
        declared: String,
    },
}

/// The declared seed sets.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SeedSets {
    sets: BTreeMap<String, SeedSet>,
}

/// Where a seed stands in the protocol.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeedStanding<'a> {
    /// In a tuning set (named).
    Tuning(&'a str),
    /// In a reporting set (named).
    Report(&'a str),
    /// In no declared set (tests, experiments).
    Unlisted,
}

impl fmt::Display for SeedStanding<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Tuning(s) => write!(f, "TUNING seed (set {s}): not a test result"),
            Self::Report(s) => write!(f, "reporting seed (set {s})"),
            Self::Unlisted => f.write_str("seed in no set of seeds.toml"),
        }
    }
}

impl SeedSets {
    /// The repository's `seeds.toml`, as built in.
    pub fn shipped() -> Self {
        match Self::parse(SHIPPED, "seeds.toml") {
            Ok(s) => s,
            // A test parses the shipped file, so a bad one never builds into a release.
            Err(e) => unreachable!("the built-in seeds.toml: {e}"),
        }
    }

    /// Parses and checks a seeds file (`source_name` names it in errors).
    pub fn parse(text: &str, source_name: &str) -> Result<Self, ProtocolError> {
        let file: File = toml::from_str(text).map_err(|e| ProtocolError::Parse {
            source_name: source_name.into(),
            message: e.to_string(),
        })?;
        for (name, set) in &file.sets {
            if set.count == 0 {
                return Err(ProtocolError::Empty {
                    source_name: source_name.into(),
                    set: name.clone(),
                });
            }
        }
        let of = |u| file.sets.iter().filter(move |(_, s)| s.usage == u);
        for (tn, t) in of(SeedUse::Tuning) {
            for (rn, r) in of(SeedUse::Report) {
                let lo = t.first.max(r.first);
                if t.contains(lo) && r.contains(lo) {
                    return Err(ProtocolError::Overlap {
                        source_name: source_name.into(),
                        tuning: tn.clone(),
                        report: rn.clone(),
                        seed: lo,
                    });
                }
            }
        }
        Ok(Self { sets: file.sets })
    }

    /// The set called `name`.
    pub fn set(&self, name: &str) -> Result<&SeedSet, ProtocolError> {
        self.sets
            .get(name)
            .ok_or_else(|| ProtocolError::UnknownSet {
                name: name.into(),
                declared: self.sets.keys().cloned().collect::<Vec<_>>().join(", "),
            })
    }

    /// Where `seed` stands (a tuning set wins, though the file forbids overlaps).
    pub fn standing(&self, seed: u64) -> SeedStanding<'_> {
        let find = |u| {
            self.sets
                .iter()
                .find(|(_, s)| s.usage == u && s.contains(seed))
                .map(|(n, _)| n.as_str())
        };
        match (find(SeedUse::Tuning), find(SeedUse::Report)) {
            (Some(n), _) => SeedStanding::Tuning(n),
            (None, Some(n)) => SeedStanding::Report(n),
            (None, None) => SeedStanding::Unlisted,
        }
    }

    /// One line on a group of seeds, for a report: the reporting set they all belong to, or
    /// which of them are tuning seeds.
    pub fn describe(&self, seeds: &[u64]) -> String {
        let tuning: Vec<u64> = seeds
            .iter()
            .copied()
            .filter(|&s| matches!(self.standing(s), SeedStanding::Tuning(_)))
            .collect();
        if !tuning.is_empty() {
            let mut names: Vec<&str> = Vec::new();
            for &s in seeds {
                if let SeedStanding::Tuning(n) = self.standing(s)
                    && !names.contains(&n)
                {
                    names.push(n);
                }
            }
            return format!(
                "TUNING seeds, not a test result: {} of {} in set {}",
                tuning.len(),
                seeds.len(),
                names.join(", ")
            );
        }
        let sets: Vec<&str> = seeds
            .iter()
            .filter_map(|&s| match self.standing(s) {
                SeedStanding::Report(n) => Some(n),
                _ => None,
            })
            .fold(Vec::new(), |mut v, n| {
                if !v.contains(&n) {
                    v.push(n);
                }
                v
            });
        let unlisted = seeds
            .iter()
            .filter(|&&s| self.standing(s) == SeedStanding::Unlisted)
            .count();
        match (sets.as_slice(), unlisted) {
            ([], _) => "seeds in no set of seeds.toml".into(),
            (s, 0) => format!("reporting seeds (set {})", s.join(", ")),
            (s, n) => format!(
                "reporting seeds (set {}) and {n} seeds in no set",
                s.join(", ")
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_file_parses_and_classifies() {
        let s = SeedSets::shipped();
        assert_eq!(
            s.standing(1000),
            SeedStanding::Tuning("estimator-train-exact")
        );
        assert_eq!(s.standing(7), SeedStanding::Tuning("reconstruction-tuning"));
        assert_eq!(
            s.standing(9105),
            SeedStanding::Tuning("estimator-test-2025b")
        );
        let report = s.set("estimator-report").unwrap();
        assert_eq!(report.usage, SeedUse::Report);
        assert!(report.count >= 15);
        assert_eq!(
            s.describe(&[5000, 5001, 1]),
            "TUNING seeds, not a test result: 3 of 3 in set estimator-validation, reconstruction-tuning"
        );
        for seed in report.seeds() {
            assert_eq!(s.standing(seed), SeedStanding::Report("estimator-report"));
        }
        assert_eq!(s.standing(123_456_789), SeedStanding::Unlisted);
        assert!(s.describe(&[1000, 20000]).starts_with("TUNING"));
        assert_eq!(
            s.describe(&[20000, 20001]),
            "reporting seeds (set estimator-report)"
        );
        let e = s.set("nope").unwrap_err().to_string();
        assert!(e.contains("nope") && e.contains("estimator-report"), "{e}");
    }

    #[test]
    fn overlapping_or_empty_sets_are_refused() {
        let text = "[sets.a]\nuse = \"tuning\"\nfirst = 10\ncount = 5\nwhat = \"\"\n\
                    [sets.b]\nuse = \"report\"\nfirst = 14\ncount = 3\nwhat = \"\"\n";
        let e = SeedSets::parse(text, "x.toml").unwrap_err();
        assert_eq!(
            e,
            ProtocolError::Overlap {
                source_name: "x.toml".into(),
                tuning: "a".into(),
                report: "b".into(),
                seed: 14
            }
        );
        let text = "[sets.b]\nuse = \"report\"\nfirst = 15\ncount = 0\nwhat = \"\"\n";
        assert!(matches!(
            SeedSets::parse(text, "x.toml"),
            Err(ProtocolError::Empty { .. })
        ));
        let text = "[sets.b]\nuse = \"later\"\nfirst = 15\ncount = 1\nwhat = \"\"\n";
        let e = SeedSets::parse(text, "x.toml").unwrap_err().to_string();
        assert!(e.starts_with("x.toml:"), "{e}");
    }
}

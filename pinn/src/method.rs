//! The reconstruction methods: the paper's PINN and the optimal interpolation it is held against.

use std::str::FromStr;

/// A reconstruction method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// Bayesian optimal interpolation ([`crate::oi`]): posterior mean and standard deviation.
    Oi,
    /// The physics-informed network of the paper ([`crate::training`]).
    Pinn,
}

impl FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "oi" => Ok(Self::Oi),
            "pinn" => Ok(Self::Pinn),
            other => Err(format!(
                "--method: unknown method {other:?}, expected \"oi\" or \"pinn\""
            )),
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Oi => "oi",
            Self::Pinn => "pinn",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        for m in [Method::Oi, Method::Pinn] {
            assert_eq!(m.to_string().parse::<Method>(), Ok(m));
        }
        assert!("kriging".parse::<Method>().unwrap_err().contains("kriging"));
    }
}

//! Evaluation of onboard estimates: the paper's labels ([`labels`]), its error measures
//! ([`metrics`]), the replay of a flight log through the estimator core ([`replay`]) and the
//! one alignment in time of what the core answers ([`align`]).

pub mod align;
pub mod labels;
pub mod metrics;
pub mod replay;

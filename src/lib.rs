//! windswarm: the end-to-end pipeline from a synthetic atmosphere to swarm wind estimates.
//!
//! [`pipeline::run`] draws an atmosphere, flies a swarm through it, replays every vehicle's
//! log through the estimator core that flies, and scores the estimates against the truth.

pub mod pipeline;

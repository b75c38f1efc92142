//! windswarm: the end-to-end pipeline from a synthetic atmosphere to the reconstructed 4-D wind
//! field.
//!
//! [`pipeline::run`] draws an atmosphere, flies a swarm through it, replays every vehicle's
//! log through the estimator core that flies, reconstructs the field with pinn's PINN from the
//! estimates, scores both stages against the truth, and draws the figures. [`results`] makes
//! the README's result tables from the committed result files.

pub mod figures;
pub mod pipeline;
pub mod reconstruction;
pub mod results;
pub mod summary;

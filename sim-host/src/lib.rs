//! Host-side simulation for windswarm, in folders that follow the data: the synthetic
//! [`atmosphere`] the swarm flies through, the [`flight`] (mission, controller, vehicle, swarm,
//! sensors), the [`formats`] every stage reads and writes, the [`dataset`] of many flights and
//! the [`eval`]uation of onboard estimates against the truth, the [`blob_choice`] of estimator
//! weights a command uses, and the [`protocol`]'s tuning and reporting seeds.
//!
//! Coordinates: vehicles live in NED (north, east, down); the atmosphere is indexed by height
//! above ground (positive up). The conversion `height = -down` is written in exactly one
//! place, [`ned`].

pub mod atmosphere;
pub mod blob_choice;
pub mod blob_upgrade;
pub mod cli_error;
pub mod consistency;
pub mod dataset;
pub mod estimator_setup;
pub mod eval;
pub mod figure;
pub mod flight;
pub mod formats;
pub mod hil;
pub mod identify;
pub mod ned;
pub mod output;
pub mod protocol;
pub mod px4;
pub mod robustness;
pub mod seed;
pub mod validate;

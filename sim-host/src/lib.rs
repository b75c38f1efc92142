//! Host-side simulation for windswarm, in folders that follow the data: the synthetic
//! [`atmosphere`] the swarm flies through, the [`flight`] (mission, controller, vehicle, swarm,
//! sensors), the [`formats`] every stage reads and writes, the [`dataset`] of many flights and
//! the [`eval`]uation of onboard estimates against the truth, which shipped estimator
//! [`weights`] a command uses, and the [`protocol`]'s tuning and reporting seeds.
//!
//! Frames: vehicles live in NED (north, east, down); the atmosphere is indexed by height
//! above ground (positive up). The conversion `height = -down` is written in exactly one
//! place, [`frame`].

pub mod atmosphere;
pub mod dataset;
pub mod eval;
pub mod figure;
pub mod flight;
pub mod formats;
pub mod frame;
pub mod hil;
pub mod output;
pub mod protocol;
pub mod px4;
pub mod seed;
pub mod validate;
pub mod weights;

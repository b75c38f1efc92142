//! Physics-informed reconstruction of the 4-D wind field u(x, y, z, t) from the swarm's local
//! estimates (paper Section 6), its height-profile baselines and its labelled evaluation against
//! the truth field (DESIGN.md's protocol).

pub mod baseline;
pub mod calibration;
pub mod case_run;
pub mod data;
pub mod figures;
pub mod io;
pub mod loss;
pub mod method;
pub mod model;
pub mod oi;
pub mod options;
pub mod power_law;
pub mod reconstruct;
pub mod scores;
pub mod study;
pub mod training;

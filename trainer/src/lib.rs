//! Training of the paper's Bi-LSTM local wind estimator with burn, export of its weights to
//! the `estimator-core` blob, and its evaluation through the core.

pub mod augment;
pub mod data;
pub mod export;
pub mod figures;
pub mod model;
pub mod options;
pub mod reference;
pub mod report;
pub mod training;

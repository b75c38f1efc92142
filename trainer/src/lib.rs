//! Training of the paper's Bi-LSTM local wind estimator with burn, and export of its weights
//! to the `estimator-core` blob format. Filled by the trainer issue; the crate exists now so
//! the workspace has its final shape.

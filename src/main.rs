//! windswarm: the end-to-end pipeline.
fn main() {}

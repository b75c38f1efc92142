//! Physics-informed reconstruction of the 4-D wind field u(x, y, z, t) from the swarm's local
//! estimates, its baselines and its evaluation against the truth field. Filled by the PINN
//! issue; the crate exists now so the workspace has its final shape.

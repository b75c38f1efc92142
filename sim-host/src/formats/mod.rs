//! Every file format windswarm reads or writes besides NetCDF, reader and writer side by side:
//! the flight log ([`flight_log`]), the replay output `estimates.csv` ([`estimates`]), the
//! dataset manifest ([`manifest`]) and the paper's reference tables ([`reference`](mod@reference)), on the
//! shared CSV layer ([`csv`]); the TOML configuration files share one reader ([`toml_file`]). The trainer, the PINN and the replay use these; none parses a
//! file of its own.

pub mod csv;
pub mod estimates;
pub mod flight_log;
pub mod manifest;
pub mod mast;
pub mod reference;
pub mod toml_file;

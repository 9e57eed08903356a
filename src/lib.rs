//! hcr-explorer: mesh stiffness and coupled gearbox dynamics of standard and high contact ratio
//! (HCR) spur gear pairs.
//!
//! - [`sim`]: the pure numerical core (SI units, no I/O).
//! - [`io`]: configuration files, reports and the command line.
//! - [`units`]: the one place where engineering units meet SI.

#[cfg(feature = "gui")]
pub mod app;
pub mod io;
#[cfg(feature = "gui")]
pub mod render;
pub mod runner;
#[cfg(feature = "gui")]
pub mod scene;
pub mod sim;
pub mod units;

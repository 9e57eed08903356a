//! hcr-explorer: mesh stiffness and coupled gearbox dynamics of standard and high contact ratio
//! (HCR) spur gear pairs.
//!
//! The layers, each using only those below it:
//!
//! - [`units`]: the one place where engineering units meet SI.
//! - [`sim`]: the pure numerical core (SI, no I/O): geometry, mesh stiffness, the gearbox model,
//!   its steady states, sweeps and stability.
//! - [`study`]: the headless study layer: the study file and its validation, the designs and
//!   their roles against the paper, the paper's reference values, prepared designs.
//! - [`output`]: writing files whole or not at all, PNG encoding, line plots.
//! - [`cli`]: the command line's commands and their reports (tables, JSON, CSV, plots).
//! - [`runner`]: the background simulation thread of the explorer and its channels.
//! - [`scene`]: plain draw data for the 3D view, built from the runner's frames.
//! - [`render`]: wgpu pipelines that draw scene data.
//! - [`app`]: the explorer: its state, egui panels, the window and the headless screenshot.

#[cfg(feature = "gui")]
pub mod app;
pub mod cli;
pub mod output;
#[cfg(feature = "gui")]
pub mod render;
pub mod runner;
#[cfg(feature = "gui")]
pub mod scene;
pub mod sim;
pub mod study;
pub mod units;

//! The headless edges: configuration files, reports (table, JSON, CSV) and the command line.

pub mod cli;
pub mod config;
pub mod dynamics_report;
pub mod gearbox_config;
pub mod plot;
pub mod report;
pub mod stability_report;
pub mod write;

//! The headless edges: configuration files, reports (table, JSON, CSV) and the command line.

pub mod cli;
pub mod config;
pub mod gearbox_config;
pub mod report;
pub mod write;

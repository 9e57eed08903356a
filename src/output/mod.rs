//! Files the program writes: each whole or not at all ([`write`]), PNG images and line plots
//! ([`plot`]).

pub mod figures;
pub mod heatmap;
pub mod plot;
pub mod write;

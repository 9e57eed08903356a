//! Files the program writes: each whole or not at all ([`write`]), PNG images and line plots
//! ([`plot`]), and polylines with the points that draw nothing left out ([`simplify`]).

pub mod figures;
pub mod heatmap;
pub mod plot;
pub mod simplify;
pub mod write;

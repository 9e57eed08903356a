//! Tests of the numerical core, one module per part of the physics.

mod sim {
    pub mod common;
    mod dynamics;
    mod geometry;
    mod iso6336;
    mod properties;
    mod stiffness;
    mod tvms;
}

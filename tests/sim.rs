//! Tests of the numerical core, one module per part of the physics.

mod sim {
    pub mod common;
    mod dynamics;
    mod floquet;
    mod geometry;
    mod iso6336;
    mod nonlinear;
    mod periodic;
    mod properties;
    mod relief_dynamics;
    mod ste;
    mod stiffness;
    mod tvms;
}

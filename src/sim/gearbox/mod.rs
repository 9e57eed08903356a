//! The coupled gear–shaft–bearing finite element model of the gearbox and its dynamics.
//!
//! - [`spec`]: the description (SI), with the reference gearbox of `docs/gearbox.md`;
//! - [`beam`]: the Timoshenko beam element;
//! - [`grid`]: the time grid of a mesh period, with a node at every stiffness jump;
//! - [`model`]: the DOF map and the sparse global matrices, the mesh element, the loads;
//! - [`modes`]: natural frequencies, energy labels, critical speeds;
//! - [`newmark`]: Newmark-β with one factorization and a rank-one mesh update;
//! - [`response`]: static state and steady-state response at one speed (Newmark);
//! - [`reduced`]: the reduced-order model (kept modes + residual flexibility);
//! - [`periodic`]: the periodic steady state by shooting, and the Floquet multipliers;
//! - [`nonlinear`]: the mesh with backlash (contact loss): events, nonlinear periodic orbits;
//! - [`sweep`]: the speed sweep, parallel over speeds;
//! - [`continuation`]: the nonlinear mesh's orbits followed over speed, up and down;
//! - [`stability`]: the stability chart over speed and mesh damping.

pub mod arclength;
pub mod beam;
pub mod continuation;
pub mod grid;
pub mod model;
pub mod modes;
pub mod newmark;
pub mod nonlinear;
pub mod periodic;
pub mod reduced;
pub mod response;
pub mod spec;
pub mod stability;
pub mod sweep;

pub use grid::PeriodGrid;
pub use model::{
    check_structure, Axis, Channel, Dof, DofMap, GearboxModel, LinearSystem, ModelError, NodeId,
    ShaftId,
};
pub use modes::{CriticalSpeed, Mode, Modes};
pub use newmark::{Newmark, NewmarkParams, SimError, State};
pub use periodic::{floquet, periodic_steady_state, periodic_steady_state_on, FloquetResult};
pub use reduced::ReducedModel;
pub use response::{
    steady_state, Amplitude, ContactSummary, FloquetMargin, History, RunSettings, RunStatus,
    StaticState, SteadyMethod, SteadyState,
};
pub use spec::{
    BearingSpec, ContactLaw, GearboxSpec, Housing, MeasurementPointSpec, PointOn, SegmentSpec,
    ShaftSpec,
};
pub use sweep::{
    speed_grid, sweep, sweep_parts, Branches, DesignSweep, PreparedDesign, ReducedModels,
    SweepObserver, SweepParts,
};

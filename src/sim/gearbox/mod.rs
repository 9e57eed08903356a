//! The coupled gear–shaft–bearing finite element model of the gearbox and its dynamics.
//!
//! - [`spec`]: the description (SI), with the reference gearbox of `shared/model/gearbox.md`;
//! - [`beam`]: the Timoshenko beam element;
//! - [`model`]: the DOF map and the sparse global matrices, the mesh element, the loads;
//! - [`modes`]: natural frequencies, energy labels, critical speeds;
//! - [`newmark`]: Newmark-β with one factorization and a rank-one mesh update;
//! - [`response`]: static state and steady-state response at one speed;
//! - [`sweep`]: the speed sweep, parallel over speeds.

pub mod beam;
pub mod model;
pub mod modes;
pub mod newmark;
pub mod response;
pub mod spec;
pub mod sweep;

pub use model::{Dof, DofMap, GearboxModel, ModelError, NodeId, ShaftId};
pub use modes::{CriticalSpeed, Mode, Modes};
pub use newmark::{LinearSystem, Newmark, NewmarkParams, SimError, State};
pub use response::{
    steady_state, Amplitude, History, RunSettings, RunStatus, StaticState, SteadyState,
};
pub use spec::{BearingSpec, ContactLaw, GearboxSpec, Housing, SegmentSpec, ShaftSpec};
pub use sweep::{speed_grid, sweep, DesignSweep, PreparedDesign};

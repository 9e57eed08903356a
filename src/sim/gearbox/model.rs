//! Assembly of the gearbox: one DOF map, sparse global M, K and C (faer), the mesh element, the
//! load vector and the output channels.
//!
//! Global axes (`docs/gearbox.md`): z along both shafts from the motor end, x along the
//! line of centres from the pinion to the gear, y up. The pinion drives counter-clockwise seen
//! from +z; the line of action is the tangent to both base circles through
//! T₁ = r_b1 (cos α_w, −sin α_w), direction n = (sin α_w, cos α_w). The mesh deflection is
//! δ = (x₁ − x₂) sin α_w + (y₁ − y₂) cos α_w + r_b1 θz₁ + r_b2 θz₂ = vᵀ u, and the mesh adds
//! k(θ) v vᵀ to the stiffness and c_m v vᵀ to the damping; both stay out of the assembled K and
//! C, since they are applied as a rank-one term.

use std::collections::BTreeMap;

use faer::sparse::{SparseColMat, Triplet};
use nalgebra::DMatrix;

use super::beam::{self, BeamSection};
use super::spec::{ContactLaw, GearboxSpec, Housing, PointOn};
use crate::sim::geometry::GearPair;
use crate::sim::tvms::MeshStiffnessLookup;

/// DOFs of a shaft node, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Dof {
    /// Translation along x.
    X = 0,
    /// Translation along y.
    Y = 1,
    /// Translation along z (axial).
    Z = 2,
    /// Rotation about x.
    Rx = 3,
    /// Rotation about y.
    Ry = 4,
    /// Rotation about z (torsion).
    Rz = 5,
}

/// Which shaft: 0 input (pinion), 1 output (gear).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub struct ShaftId(pub usize);

/// A node of a shaft.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub struct NodeId {
    /// The shaft.
    pub shaft: ShaftId,
    /// Index along the shaft from its start.
    pub index: usize,
}

/// What kind of motion a global DOF is, for labelling modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum DofKind {
    /// Lateral (x, y, θx, θy) of a shaft.
    Lateral(ShaftId),
    /// Axial (z) of a shaft.
    Axial(ShaftId),
    /// Torsional (θz) of a shaft.
    Torsional(ShaftId),
    /// A pedestal (housing) translation.
    Housing,
}

/// The one map from (node, DOF) to global equation numbers.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DofMap {
    /// Node positions along each shaft, m.
    pub node_positions: [Vec<f64>; 2],
    first_node: [usize; 2],
    pedestal_start: usize,
    pedestals: usize,
    len: usize,
}

impl DofMap {
    /// Global index of `dof` at `node`.
    pub fn shaft(&self, node: NodeId, dof: Dof) -> usize {
        6 * (self.first_node[node.shaft.0] + node.index) + dof as usize
    }

    /// Global index of translation `axis` (0 x, 1 y, 2 z) of pedestal `k`.
    pub fn pedestal(&self, k: usize, axis: usize) -> usize {
        self.pedestal_start + 3 * k + axis
    }

    /// Number of pedestals.
    pub fn pedestals(&self) -> usize {
        self.pedestals
    }

    /// Number of global DOFs.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True for a model without DOFs (never built).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Nodes of a shaft.
    pub fn nodes(&self, shaft: ShaftId) -> usize {
        self.node_positions[shaft.0].len()
    }

    /// The kind of global DOF `i`.
    pub fn kind(&self, i: usize) -> DofKind {
        if i >= self.pedestal_start {
            return DofKind::Housing;
        }
        let node = i / 6;
        let shaft = ShaftId(usize::from(node >= self.first_node[1]));
        match i % 6 {
            2 => DofKind::Axial(shaft),
            5 => DofKind::Torsional(shaft),
            _ => DofKind::Lateral(shaft),
        }
    }
}

/// Why a gearbox model cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A part sits between nodes.
    #[error(
        "the {what} of shaft {shaft} at {position_mm} mm is not at a node; nodes are at \
         {nodes_mm:?} mm"
    )]
    NotAtNode {
        /// Which shaft (1 input, 2 output).
        shaft: usize,
        /// What: gear, bearing, motor, load.
        what: &'static str,
        /// Its position, mm.
        position_mm: f64,
        /// The node positions, mm.
        nodes_mm: Vec<f64>,
    },
    /// A measurement point on a pedestal where the shaft has no bearing.
    #[error(
        "measurement point {point} is on the pedestal of a bearing of shaft {shaft} at \
         {position_mm} mm, but that shaft's bearings are at {bearings_mm:?} mm"
    )]
    NoBearingAt {
        /// The point's name.
        point: String,
        /// Which shaft (1 input, 2 output).
        shaft: usize,
        /// Its position, mm.
        position_mm: f64,
        /// The bearing positions, mm.
        bearings_mm: Vec<f64>,
    },
    /// Two measurement points with one name.
    #[error("two measurement points are named {0}")]
    DuplicatePoint(String),
    /// The load cannot be balanced.
    #[error("the model has no bearings on shaft {shaft}: it cannot carry the mesh force")]
    NoBearings {
        /// Which shaft (1 or 2).
        shaft: usize,
    },
}

/// A direction of a measurement point's acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// Horizontal, along the line of centres.
    X,
    /// Vertical, up.
    Y,
}

impl Axis {
    /// "x" or "y".
    pub fn name(self) -> &'static str {
        match self {
            Axis::X => "x",
            Axis::Y => "y",
        }
    }
}

/// One output channel: the acceleration of a measurement point in one direction, m/s².
#[derive(Debug, Clone, PartialEq, Eq, Hash, serde::Serialize)]
pub struct Channel {
    /// The measurement point's name, "M1".
    pub point: String,
    /// The direction.
    pub axis: Axis,
    /// The global DOF whose acceleration it is.
    pub dof: usize,
}

impl Channel {
    /// "M1 x".
    pub fn label(&self) -> String {
        format!("{} {}", self.point, self.axis.name())
    }

    /// "m1_x": the stem of its CSV column names and JSON keys.
    pub fn key(&self) -> String {
        format!("{}_{}", self.point.to_lowercase(), self.axis.name())
    }

    /// Unit of its values.
    pub const UNIT: &'static str = "m/s²";
}

/// A rigid gear body on a shaft node.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct GearBody {
    /// Mass, kg.
    pub mass: f64,
    /// Polar inertia, kg·m².
    pub polar_inertia: f64,
    /// Diametral inertia, kg·m².
    pub diametral_inertia: f64,
}

/// The linear system Newmark integrates: M ü + (C₀ + c_m v vᵀ) u̇ + (K₀ + k(Ωt) v vᵀ) u = f,
/// borrowed from a model (the gearbox, or a test's own small system).
#[derive(Debug, Clone, Copy)]
pub struct LinearSystem<'a> {
    /// M.
    pub mass: &'a SparseColMat<usize, f64>,
    /// K₀ (without the mesh).
    pub stiffness: &'a SparseColMat<usize, f64>,
    /// C₀ (without the mesh).
    pub damping: &'a SparseColMat<usize, f64>,
    /// The rank-one mesh term.
    pub mesh: &'a MeshElement,
    /// The constant load f.
    pub force: &'a [f64],
    /// Contact law of the mesh.
    pub contact: ContactLaw,
}

/// The mesh element: the rank-one coupling of the two gear nodes along the line of action.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshElement {
    /// The 12 global DOFs (pinion node then gear node) it acts on.
    pub dofs: [usize; 12],
    /// δ = Σ v_i u_{dofs[i]}.
    pub v: [f64; 12],
    /// k(θ), N/m.
    pub stiffness: MeshStiffnessLookup,
    /// Mean mesh stiffness k̄, N/m.
    pub mean_stiffness: f64,
    /// Mesh damping c_m = 2 ζ_m √(k̄ m_eq), N·s/m.
    pub damping: f64,
    /// Equivalent mass m_eq = I₁ I₂ / (I₁ r_b2² + I₂ r_b1²), kg.
    pub equivalent_mass: f64,
    /// Total normal backlash b along the line of action, m (the nonlinear law's free flight
    /// is −b ≤ δ ≤ 0).
    pub backlash: f64,
}

impl MeshElement {
    /// δ = vᵀ u, m.
    #[inline]
    pub fn deflection(&self, u: &[f64]) -> f64 {
        self.dofs.iter().zip(&self.v).map(|(&i, v)| v * u[i]).sum()
    }

    /// The full-length vector v.
    pub fn dense_v(&self, n: usize) -> Vec<f64> {
        let mut out = vec![0.0; n];
        for (&i, v) in self.dofs.iter().zip(&self.v) {
            out[i] += v;
        }
        out
    }
}

/// The assembled gearbox, immutable once built.
#[derive(Debug, Clone)]
pub struct GearboxModel {
    /// The description it was built from.
    pub spec: GearboxSpec,
    /// The DOF map.
    pub dofs: DofMap,
    /// Global mass matrix M.
    pub mass: SparseColMat<usize, f64>,
    /// Global stiffness without the mesh K₀.
    pub stiffness: SparseColMat<usize, f64>,
    /// Global damping without the mesh C₀ (Rayleigh on shafts, bearings, pedestals).
    pub damping: SparseColMat<usize, f64>,
    /// The mesh element.
    pub mesh: MeshElement,
    /// The constant load vector (input and load torques).
    pub force: Vec<f64>,
    /// Gear nodes on each shaft.
    pub gear_nodes: [NodeId; 2],
    /// Gear bodies (pinion, gear).
    pub gear_bodies: [GearBody; 2],
    /// The output channels: the x and y accelerations of every measurement point, in order.
    pub channels: Vec<Channel>,
    /// Base radii r_b1, r_b2, m.
    pub base_radii: [f64; 2],
    /// Working pressure angle α_w, rad.
    pub working_pressure_angle: f64,
    /// Centre distance a_w, m.
    pub center_distance: f64,
    /// Teeth z₁, z₂.
    pub teeth: [u32; 2],
    /// Rayleigh coefficients (α, β) of the shaft elements.
    pub rayleigh: (f64, f64),
}

/// Adds symmetric entries, summing duplicates.
#[derive(Debug, Default)]
struct Assembler {
    entries: BTreeMap<(usize, usize), f64>,
}

impl Assembler {
    fn add(&mut self, i: usize, j: usize, v: f64) {
        if v != 0.0 {
            *self.entries.entry((j, i)).or_insert(0.0) += v;
        }
    }

    /// k between DOF a and DOF b (or ground when b is None).
    fn spring(&mut self, a: usize, b: Option<usize>, k: f64) {
        self.add(a, a, k);
        if let Some(b) = b {
            self.add(b, b, k);
            self.add(a, b, -k);
            self.add(b, a, -k);
        }
    }

    fn finish(self, n: usize) -> SparseColMat<usize, f64> {
        let triplets: Vec<Triplet<usize, usize, f64>> = self
            .entries
            .into_iter()
            .map(|((col, row), val)| Triplet::new(row, col, val))
            .collect();
        match SparseColMat::try_new_from_triplets(n, n, &triplets) {
            Ok(m) => m,
            // Indices come from the DOF map and are unique after summing: cannot fail.
            Err(e) => unreachable!("sparse assembly: {e:?}"),
        }
    }
}

/// The node of `shaft` at `position`, if any (within 1 µm).
fn node_at(positions: &[f64], position: f64) -> Option<usize> {
    positions.iter().position(|p| (p - position).abs() < 1e-6)
}

/// Step 1 of the assembly: the nodes of each shaft, the DOF map, and the node of every part.
#[derive(Debug, Clone)]
struct Layout {
    dofs: DofMap,
    gear: [usize; 2],
    /// The motor (input) and load (output) inertia nodes.
    inertia: [usize; 2],
    /// The bearings of each shaft in order of position: (node, the bearing's index in the spec).
    bearings: [Vec<(usize, usize)>; 2],
}

impl Layout {
    fn new(spec: &GearboxSpec) -> Result<Self, ModelError> {
        let mut node_positions: [Vec<f64>; 2] = [vec![0.0], vec![0.0]];
        for (s, shaft) in spec.shafts.iter().enumerate() {
            if shaft.bearings.is_empty() {
                return Err(ModelError::NoBearings { shaft: s + 1 });
            }
            let mut z = 0.0;
            for seg in &shaft.segments {
                for e in 1..=seg.elements {
                    node_positions[s].push(z + seg.length * e as f64 / seg.elements as f64);
                }
                z += seg.length;
            }
        }
        let locate = |s: usize, what: &'static str, pos: f64| {
            node_at(&node_positions[s], pos).ok_or_else(|| ModelError::NotAtNode {
                shaft: s + 1,
                what,
                position_mm: crate::units::m_to_mm(pos),
                nodes_mm: node_positions[s]
                    .iter()
                    .map(|p| crate::units::m_to_mm(*p))
                    .collect(),
            })
        };
        let mut gear = [0; 2];
        let mut inertia = [0; 2];
        let mut bearings: [Vec<(usize, usize)>; 2] = [Vec::new(), Vec::new()];
        for (s, shaft) in spec.shafts.iter().enumerate() {
            gear[s] = locate(s, "gear", shaft.gear_position)?;
            inertia[s] = locate(s, ["motor", "load"][s], shaft.inertia_position)?;
            let mut order: Vec<usize> = (0..shaft.bearings.len()).collect();
            order.sort_by(|&a, &b| {
                shaft.bearings[a]
                    .position
                    .total_cmp(&shaft.bearings[b].position)
            });
            for b in order {
                bearings[s].push((locate(s, "bearing", shaft.bearings[b].position)?, b));
            }
        }
        let n_nodes = [node_positions[0].len(), node_positions[1].len()];
        let pedestal_start = 6 * (n_nodes[0] + n_nodes[1]);
        let pedestals = match spec.housing {
            Housing::Pedestals { .. } => bearings[0].len() + bearings[1].len(),
            Housing::Rigid => 0,
        };
        let dofs = DofMap {
            node_positions,
            first_node: [0, n_nodes[0]],
            pedestal_start,
            pedestals,
            len: pedestal_start + 3 * pedestals,
        };
        Ok(Self {
            dofs,
            gear,
            inertia,
            bearings,
        })
    }

    fn node(&self, shaft: usize, index: usize) -> NodeId {
        NodeId {
            shaft: ShaftId(shaft),
            index,
        }
    }

    /// The pedestal number of bearing `k` (in order of position) of `shaft`.
    fn pedestal_of(&self, shaft: usize, k: usize) -> usize {
        if shaft == 0 {
            k
        } else {
            self.bearings[0].len() + k
        }
    }

    /// Step 4: the x and y channels of every measurement point.
    fn channels(&self, spec: &GearboxSpec) -> Result<Vec<Channel>, ModelError> {
        let mut out = Vec::with_capacity(2 * spec.measurement_points.len());
        for (i, p) in spec.measurement_points.iter().enumerate() {
            if spec.measurement_points[..i]
                .iter()
                .any(|q| q.name.eq_ignore_ascii_case(&p.name))
            {
                return Err(ModelError::DuplicatePoint(p.name.clone()));
            }
            let s = p.shaft.min(1);
            let positions = &self.dofs.node_positions[s];
            let [x, y] = match p.on {
                PointOn::Shaft => {
                    let j =
                        node_at(positions, p.position).ok_or_else(|| ModelError::NotAtNode {
                            shaft: s + 1,
                            what: "measurement point",
                            position_mm: crate::units::m_to_mm(p.position),
                            nodes_mm: positions
                                .iter()
                                .map(|q| crate::units::m_to_mm(*q))
                                .collect(),
                        })?;
                    let node = self.node(s, j);
                    [self.dofs.shaft(node, Dof::X), self.dofs.shaft(node, Dof::Y)]
                }
                PointOn::Pedestal => {
                    let k = self.bearings[s]
                        .iter()
                        .position(|&(j, _)| (positions[j] - p.position).abs() < 1e-6)
                        .ok_or_else(|| ModelError::NoBearingAt {
                            point: p.name.clone(),
                            shaft: s + 1,
                            position_mm: crate::units::m_to_mm(p.position),
                            bearings_mm: self.bearings[s]
                                .iter()
                                .map(|&(j, _)| crate::units::m_to_mm(positions[j]))
                                .collect(),
                        })?;
                    match spec.housing {
                        Housing::Pedestals { .. } => {
                            let ped = self.pedestal_of(s, k);
                            [self.dofs.pedestal(ped, 0), self.dofs.pedestal(ped, 1)]
                        }
                        Housing::Rigid => {
                            let node = self.node(s, self.bearings[s][k].0);
                            [self.dofs.shaft(node, Dof::X), self.dofs.shaft(node, Dof::Y)]
                        }
                    }
                }
            };
            for (axis, dof) in [(Axis::X, x), (Axis::Y, y)] {
                out.push(Channel {
                    point: p.name.clone(),
                    axis,
                    dof,
                });
            }
        }
        Ok(out)
    }
}

/// Checks that every part of `spec` sits on a node, that each shaft has a bearing and that the
/// measurement points exist: the structural errors a model of `spec` can have (its ranges are
/// checked where the spec is read).
pub fn check_structure(spec: &GearboxSpec) -> Result<(), ModelError> {
    Layout::new(spec)?.channels(spec).map(|_| ())
}

const ALL_DOFS: [Dof; 6] = [Dof::X, Dof::Y, Dof::Z, Dof::Rx, Dof::Ry, Dof::Rz];

impl GearboxModel {
    /// Builds the model of `spec` carrying the pair `pair` with mesh stiffness `k`, in five
    /// steps: (1) the nodes and DOFs, (2) the shaft elements, gear bodies and the motor and load
    /// inertias, (3) the bearings and pedestals, (4) the measurement channels, (5) the mesh
    /// element and the loads. `spec` is taken as validated (its ranges are the study file's
    /// business); only structural errors are returned.
    pub fn new(
        spec: &GearboxSpec,
        pair: &GearPair,
        k: MeshStiffnessLookup,
    ) -> Result<Self, ModelError> {
        // 1. Nodes and DOFs.
        let layout = Layout::new(spec)?;
        let dofs = layout.dofs.clone();
        let n = dofs.len();
        let mut m_asm = Assembler::default();
        let mut k_asm = Assembler::default();
        let mut c_asm = Assembler::default();

        // 2. Shaft elements (Rayleigh damping ζ at ω₁ and ω₂), gear bodies, motor and load.
        let two_pi = 2.0 * std::f64::consts::PI;
        let [f1, f2] = spec.rayleigh_frequencies_hz;
        let (w1, w2) = (two_pi * f1, two_pi * f2);
        let zeta = spec.rayleigh_damping_ratio;
        let alpha = 2.0 * zeta * w1 * w2 / (w1 + w2);
        let beta = 2.0 * zeta / (w1 + w2);
        for (s, shaft) in spec.shafts.iter().enumerate() {
            let mut node = 0;
            for seg in &shaft.segments {
                let sec = BeamSection {
                    outer_diameter: seg.outer_diameter,
                    inner_diameter: seg.inner_diameter,
                    youngs_modulus: spec.youngs_modulus,
                    poisson_ratio: spec.poisson_ratio,
                    density: spec.density,
                };
                let len = seg.length / seg.elements as f64;
                let ke = beam::stiffness(&sec, len);
                let me = beam::mass(&sec, len);
                for _ in 0..seg.elements {
                    let base = 6 * (layout.dofs.first_node[s] + node);
                    for i in 0..12 {
                        for j in 0..12 {
                            m_asm.add(base + i, base + j, me[(i, j)]);
                            k_asm.add(base + i, base + j, ke[(i, j)]);
                            c_asm.add(base + i, base + j, alpha * me[(i, j)] + beta * ke[(i, j)]);
                        }
                    }
                    node += 1;
                }
            }
        }
        // Gear bodies: solid disks of the reference diameter, width b, bore = shaft diameter.
        let b = pair.spec.face_width;
        let gear_nodes = [0, 1].map(|s| layout.node(s, layout.gear[s]));
        let gear_bodies = [0, 1].map(|s| {
            let d_o = 2.0 * pair.gears[s].reference_radius;
            let d_i = 2.0 * pair.gears[s].bore_radius;
            let mass = spec.density * std::f64::consts::PI * b * (d_o * d_o - d_i * d_i) / 4.0;
            let ip = mass * (d_o * d_o + d_i * d_i) / 8.0;
            GearBody {
                mass,
                polar_inertia: ip,
                diametral_inertia: ip / 2.0 + mass * b * b / 12.0,
            }
        });
        for (s, body) in gear_bodies.iter().enumerate() {
            let inertias = [
                body.mass,
                body.mass,
                body.mass,
                body.diametral_inertia,
                body.diametral_inertia,
                body.polar_inertia,
            ];
            for (dof, v) in ALL_DOFS.into_iter().zip(inertias) {
                let i = dofs.shaft(gear_nodes[s], dof);
                m_asm.add(i, i, v);
            }
            // Motor (input) or load (output) polar inertia.
            let extra = spec.shafts[s].inertia;
            if extra > 0.0 {
                let i = dofs.shaft(layout.node(s, layout.inertia[s]), Dof::Rz);
                m_asm.add(i, i, extra);
            }
        }

        // 3. Bearings, to their pedestals (on springs and dampers to ground) or to ground.
        for s in 0..2 {
            for (k, &(j, b)) in layout.bearings[s].iter().enumerate() {
                let bearing = &spec.shafts[s].bearings[b];
                let node = layout.node(s, j);
                let pedestal = layout.pedestal_of(s, k);
                for (d, dof) in ALL_DOFS.into_iter().enumerate() {
                    let i = dofs.shaft(node, dof);
                    let other = match (&spec.housing, d < 3) {
                        (Housing::Pedestals { .. }, true) => Some(dofs.pedestal(pedestal, d)),
                        _ => None,
                    };
                    k_asm.spring(i, other, bearing.stiffness[d]);
                    c_asm.spring(i, other, bearing.damping[d]);
                }
                if let Housing::Pedestals {
                    mass,
                    stiffness,
                    damping,
                } = spec.housing
                {
                    for axis in 0..3 {
                        let i = dofs.pedestal(pedestal, axis);
                        m_asm.add(i, i, mass);
                        k_asm.spring(i, None, stiffness);
                        c_asm.spring(i, None, damping);
                    }
                }
            }
        }

        // 4. The measurement channels.
        let channels = layout.channels(spec)?;

        // 5. The mesh element: δ = vᵀu along the line of action; the loads.
        let aw = pair.working_pressure_angle;
        let rb = [pair.gears[0].base_radius, pair.gears[1].base_radius];
        let (sa, ca) = aw.sin_cos();
        let mut mesh_dofs = [0; 12];
        for (k, dof) in ALL_DOFS.into_iter().enumerate() {
            mesh_dofs[k] = dofs.shaft(gear_nodes[0], dof);
            mesh_dofs[6 + k] = dofs.shaft(gear_nodes[1], dof);
        }
        let mut v = [0.0; 12];
        (v[0], v[1], v[5]) = (sa, ca, rb[0]);
        (v[6], v[7], v[11]) = (-sa, -ca, rb[1]);
        let [i1, i2] = [gear_bodies[0].polar_inertia, gear_bodies[1].polar_inertia];
        let m_eq = i1 * i2 / (i1 * rb[1] * rb[1] + i2 * rb[0] * rb[0]);
        let k_mean = k.mean();
        let c_m = 2.0 * spec.mesh_damping_ratio * (k_mean * m_eq).sqrt();
        // Input torque at the motor node, the balancing load torque at the load node.
        let mut force = vec![0.0; n];
        let z = [f64::from(pair.spec.teeth[0]), f64::from(pair.spec.teeth[1])];
        force[dofs.shaft(layout.node(0, layout.inertia[0]), Dof::Rz)] += spec.input_torque;
        force[dofs.shaft(layout.node(1, layout.inertia[1]), Dof::Rz)] +=
            spec.input_torque * z[1] / z[0];

        Ok(Self {
            spec: spec.clone(),
            mass: m_asm.finish(n),
            stiffness: k_asm.finish(n),
            damping: c_asm.finish(n),
            dofs,
            mesh: MeshElement {
                dofs: mesh_dofs,
                v,
                stiffness: k,
                mean_stiffness: k_mean,
                damping: c_m,
                equivalent_mass: m_eq,
                backlash: pair.backlash,
            },
            force,
            gear_nodes,
            gear_bodies,
            channels,
            base_radii: rb,
            working_pressure_angle: aw,
            center_distance: pair.center_distance,
            teeth: pair.spec.teeth,
            rayleigh: (alpha, beta),
        })
    }

    /// The linear system for time integration.
    pub fn system(&self) -> LinearSystem<'_> {
        LinearSystem {
            mass: &self.mass,
            stiffness: &self.stiffness,
            damping: &self.damping,
            mesh: &self.mesh,
            force: &self.force,
            contact: self.spec.contact,
        }
    }

    /// Number of DOFs.
    pub fn len(&self) -> usize {
        self.dofs.len()
    }

    /// True when the model has no DOFs (never, once built).
    pub fn is_empty(&self) -> bool {
        self.dofs.is_empty()
    }

    /// Mesh period at pinion speed `omega` (rad/s), s.
    pub fn mesh_period(&self, omega: f64) -> f64 {
        2.0 * std::f64::consts::PI / (omega * f64::from(self.teeth[0]))
    }

    /// Dense M.
    pub fn dense_mass(&self) -> DMatrix<f64> {
        to_dense(&self.mass)
    }

    /// Dense K at mesh stiffness `k_mesh` (K₀ + k v vᵀ).
    pub fn dense_stiffness(&self, k_mesh: f64) -> DMatrix<f64> {
        let mut k = to_dense(&self.stiffness);
        self.add_mesh(&mut k, k_mesh);
        k
    }

    /// Dense C (C₀ + c_m v vᵀ).
    pub fn dense_damping(&self) -> DMatrix<f64> {
        let mut c = to_dense(&self.damping);
        self.add_mesh(&mut c, self.mesh.damping);
        c
    }

    fn add_mesh(&self, m: &mut DMatrix<f64>, coefficient: f64) {
        for (a, &i) in self.mesh.dofs.iter().enumerate() {
            for (b, &j) in self.mesh.dofs.iter().enumerate() {
                m[(i, j)] += coefficient * self.mesh.v[a] * self.mesh.v[b];
            }
        }
    }

    /// The static mesh force T_in / r_b1, N.
    pub fn static_mesh_force(&self) -> f64 {
        self.spec.input_torque / self.base_radii[0]
    }
}

/// A sparse matrix as a dense one.
pub fn to_dense(a: &SparseColMat<usize, f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let mut out = DMatrix::zeros(n, a.ncols());
    let r = a.as_ref();
    let (cp, ri, vals) = (r.col_ptr(), r.row_idx(), r.val());
    for j in 0..a.ncols() {
        for k in cp[j]..cp[j + 1] {
            out[(ri[k], j)] += vals[k];
        }
    }
    out
}

/// y += s · A x for a sparse A (column storage).
#[inline]
pub fn spmv_add(a: &SparseColMat<usize, f64>, x: &[f64], s: f64, y: &mut [f64]) {
    let r = a.as_ref();
    let (cp, ri, vals) = (r.col_ptr(), r.row_idx(), r.val());
    for j in 0..x.len() {
        let xj = s * x[j];
        if xj == 0.0 {
            continue;
        }
        for k in cp[j]..cp[j + 1] {
            y[ri[k]] += vals[k] * xj;
        }
    }
}

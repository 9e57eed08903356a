//! Assembly of the gearbox: one DOF map, sparse global M, K and C (faer), the mesh element and
//! the load vector.
//!
//! Global axes (`shared/model/gearbox.md`): z along both shafts from the motor end, x along the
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
use super::spec::{GearboxSpec, Housing};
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
    /// A value outside its allowed range.
    #[error("{field} = {value} is outside the allowed range [{min}, {max}]")]
    OutOfRange {
        /// Field name.
        field: String,
        /// Value.
        value: f64,
        /// Smallest allowed.
        min: f64,
        /// Largest allowed.
        max: f64,
    },
    /// The load cannot be balanced.
    #[error("the model has no bearings on shaft {shaft}: it cannot carry the mesh force")]
    NoBearings {
        /// Which shaft (1 or 2).
        shaft: usize,
    },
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
    /// Measurement points M1…M4: the global (x, y) DOFs.
    pub measurement_dofs: [[usize; 2]; 4],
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

fn check(field: &str, value: f64, min: f64, max: f64) -> Result<(), ModelError> {
    if value.is_finite() && value >= min && value <= max {
        Ok(())
    } else {
        Err(ModelError::OutOfRange {
            field: field.to_string(),
            value,
            min,
            max,
        })
    }
}

/// The node of `shaft` at `position`, if any (within 1 µm).
fn node_at(positions: &[f64], position: f64) -> Option<usize> {
    positions.iter().position(|p| (p - position).abs() < 1e-6)
}

impl GearboxModel {
    /// Builds the model of `spec` carrying the pair `pair` with mesh stiffness `k`.
    pub fn new(
        spec: &GearboxSpec,
        pair: &GearPair,
        k: MeshStiffnessLookup,
    ) -> Result<Self, ModelError> {
        check("youngs_modulus", spec.youngs_modulus, 1e9, 1e13)?;
        check("poisson_ratio", spec.poisson_ratio, 0.0, 0.49)?;
        check("density", spec.density, 100.0, 1e5)?;
        check("mesh_damping_ratio", spec.mesh_damping_ratio, 0.0, 1.0)?;
        check(
            "rayleigh_damping_ratio",
            spec.rayleigh_damping_ratio,
            0.0,
            1.0,
        )?;
        check("input_torque", spec.input_torque, 0.0, 1e7)?;
        let [f1, f2] = spec.rayleigh_frequencies_hz;
        check("rayleigh_frequencies_hz[0]", f1, 1e-3, 1e6)?;
        check("rayleigh_frequencies_hz[1]", f2, f1 * 1.0001, 1e6)?;

        // Nodes.
        let mut node_positions: [Vec<f64>; 2] = [vec![0.0], vec![0.0]];
        for (s, shaft) in spec.shafts.iter().enumerate() {
            if shaft.bearings.is_empty() {
                return Err(ModelError::NoBearings { shaft: s + 1 });
            }
            let mut z = 0.0;
            for (i, seg) in shaft.segments.iter().enumerate() {
                let f = |n: &str| format!("shaft[{s}].segment[{i}].{n}");
                check(&f("length"), seg.length, 1e-4, 100.0)?;
                check(&f("outer_diameter"), seg.outer_diameter, 1e-4, 10.0)?;
                check(
                    &f("inner_diameter"),
                    seg.inner_diameter,
                    0.0,
                    seg.outer_diameter * 0.99,
                )?;
                check(&f("elements"), seg.elements as f64, 1.0, 1000.0)?;
                for e in 1..=seg.elements {
                    node_positions[s].push(z + seg.length * e as f64 / seg.elements as f64);
                }
                z += seg.length;
            }
        }
        let n_nodes = [node_positions[0].len(), node_positions[1].len()];
        let first_node = [0, n_nodes[0]];
        let pedestal_start = 6 * (n_nodes[0] + n_nodes[1]);
        let n_bearings: usize = spec.shafts.iter().map(|s| s.bearings.len()).sum();
        let pedestals = match spec.housing {
            Housing::Pedestals { .. } => n_bearings,
            Housing::Rigid => 0,
        };
        let dofs = DofMap {
            node_positions: node_positions.clone(),
            first_node,
            pedestal_start,
            pedestals,
            len: pedestal_start + 3 * pedestals,
        };
        let n = dofs.len();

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

        // Rayleigh coefficients: ζ at ω₁ and ω₂.
        let (w1, w2) = (
            2.0 * std::f64::consts::PI * f1,
            2.0 * std::f64::consts::PI * f2,
        );
        let zeta = spec.rayleigh_damping_ratio;
        let alpha = 2.0 * zeta * w1 * w2 / (w1 + w2);
        let beta = 2.0 * zeta / (w1 + w2);

        let mut m_asm = Assembler::default();
        let mut k_asm = Assembler::default();
        let mut c_asm = Assembler::default();

        // Shaft elements.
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
                    let base = 6 * (first_node[s] + node);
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
        let mut gear_nodes = [NodeId {
            shaft: ShaftId(0),
            index: 0,
        }; 2];
        let mut gear_bodies = [GearBody {
            mass: 0.0,
            polar_inertia: 0.0,
            diametral_inertia: 0.0,
        }; 2];
        for s in 0..2 {
            let shaft = &spec.shafts[s];
            let idx = locate(s, "gear", shaft.gear_position)?;
            gear_nodes[s] = NodeId {
                shaft: ShaftId(s),
                index: idx,
            };
            let d_o = 2.0 * pair.gears[s].reference_radius;
            let d_i = 2.0 * pair.gears[s].bore_radius;
            let mass = spec.density * std::f64::consts::PI * b * (d_o * d_o - d_i * d_i) / 4.0;
            let ip = mass * (d_o * d_o + d_i * d_i) / 8.0;
            let id = ip / 2.0 + mass * b * b / 12.0;
            gear_bodies[s] = GearBody {
                mass,
                polar_inertia: ip,
                diametral_inertia: id,
            };
            let node = gear_nodes[s];
            for (dof, v) in [
                (Dof::X, mass),
                (Dof::Y, mass),
                (Dof::Z, mass),
                (Dof::Rx, id),
                (Dof::Ry, id),
                (Dof::Rz, ip),
            ] {
                let i = dofs.shaft(node, dof);
                m_asm.add(i, i, v);
            }
            // Motor (input) or load (output) polar inertia.
            if shaft.inertia > 0.0 {
                let what = if s == 0 { "motor" } else { "load" };
                let j = locate(s, what, shaft.inertia_position)?;
                let i = dofs.shaft(
                    NodeId {
                        shaft: ShaftId(s),
                        index: j,
                    },
                    Dof::Rz,
                );
                m_asm.add(i, i, shaft.inertia);
            }
        }

        // Bearings and pedestals; measurement points in bearing order.
        let mut measurement = Vec::with_capacity(4);
        let mut pedestal = 0;
        for s in 0..2 {
            let mut bearings: Vec<_> = spec.shafts[s].bearings.iter().collect();
            bearings.sort_by(|a, b| a.position.total_cmp(&b.position));
            for bearing in bearings {
                for (d, (&kv, &cv)) in bearing.stiffness.iter().zip(&bearing.damping).enumerate() {
                    check(&format!("bearing stiffness[{d}]"), kv, 0.0, 1e14)?;
                    check(&format!("bearing damping[{d}]"), cv, 0.0, 1e10)?;
                }
                let j = locate(s, "bearing", bearing.position)?;
                let node = NodeId {
                    shaft: ShaftId(s),
                    index: j,
                };
                let dof_list = [Dof::X, Dof::Y, Dof::Z, Dof::Rx, Dof::Ry, Dof::Rz];
                for (d, dof) in dof_list.into_iter().enumerate() {
                    let i = dofs.shaft(node, dof);
                    let other = match (&spec.housing, d < 3) {
                        (Housing::Pedestals { .. }, true) => Some(dofs.pedestal(pedestal, d)),
                        _ => None,
                    };
                    k_asm.spring(i, other, bearing.stiffness[d]);
                    c_asm.spring(i, other, bearing.damping[d]);
                }
                match spec.housing {
                    Housing::Pedestals {
                        mass,
                        stiffness,
                        damping,
                    } => {
                        for axis in 0..3 {
                            let i = dofs.pedestal(pedestal, axis);
                            m_asm.add(i, i, mass);
                            k_asm.spring(i, None, stiffness);
                            c_asm.spring(i, None, damping);
                        }
                        measurement.push([dofs.pedestal(pedestal, 0), dofs.pedestal(pedestal, 1)]);
                        pedestal += 1;
                    }
                    Housing::Rigid => {
                        measurement.push([dofs.shaft(node, Dof::X), dofs.shaft(node, Dof::Y)]);
                    }
                }
            }
        }
        if let Housing::Pedestals {
            mass,
            stiffness,
            damping,
        } = spec.housing
        {
            check("pedestal mass", mass, 1e-3, 1e6)?;
            check("pedestal stiffness", stiffness, 1.0, 1e14)?;
            check("pedestal damping", damping, 0.0, 1e10)?;
        }
        // M1…M4: the first two bearings of each shaft (by position); fewer are repeated.
        let pick = |s: usize, k: usize| {
            let before: usize = spec.shafts[..s].iter().map(|x| x.bearings.len()).sum();
            let count = spec.shafts[s].bearings.len();
            measurement[before + k.min(count - 1)]
        };
        let measurement_dofs = [pick(0, 0), pick(0, 1), pick(1, 0), pick(1, 1)];

        // Mesh element.
        let aw = pair.working_pressure_angle;
        let rb = [pair.gears[0].base_radius, pair.gears[1].base_radius];
        let (sa, ca) = aw.sin_cos();
        let mut mesh_dofs = [0; 12];
        let mut v = [0.0; 12];
        let dof_list = [Dof::X, Dof::Y, Dof::Z, Dof::Rx, Dof::Ry, Dof::Rz];
        for (k, dof) in dof_list.into_iter().enumerate() {
            mesh_dofs[k] = dofs.shaft(gear_nodes[0], dof);
            mesh_dofs[6 + k] = dofs.shaft(gear_nodes[1], dof);
        }
        v[0] = sa;
        v[1] = ca;
        v[5] = rb[0];
        v[6] = -sa;
        v[7] = -ca;
        v[11] = rb[1];
        let [i1, i2] = [gear_bodies[0].polar_inertia, gear_bodies[1].polar_inertia];
        let m_eq = i1 * i2 / (i1 * rb[1] * rb[1] + i2 * rb[0] * rb[0]);
        let k_mean = k.mean();
        let c_m = 2.0 * spec.mesh_damping_ratio * (k_mean * m_eq).sqrt();

        // Loads: input torque at the motor node, the balancing load torque at the load node.
        let mut force = vec![0.0; n];
        let z = [f64::from(pair.spec.teeth[0]), f64::from(pair.spec.teeth[1])];
        let torque_node = |s: usize| -> Result<usize, ModelError> {
            let what = if s == 0 { "motor" } else { "load" };
            let j = locate(s, what, spec.shafts[s].inertia_position)?;
            Ok(dofs.shaft(
                NodeId {
                    shaft: ShaftId(s),
                    index: j,
                },
                Dof::Rz,
            ))
        };
        force[torque_node(0)?] += spec.input_torque;
        force[torque_node(1)?] += spec.input_torque * z[1] / z[0];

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
            },
            force,
            gear_nodes,
            gear_bodies,
            measurement_dofs,
            base_radii: rb,
            working_pressure_angle: aw,
            center_distance: pair.center_distance,
            teeth: pair.spec.teeth,
            rayleigh: (alpha, beta),
        })
    }

    /// The linear system for time integration.
    pub fn system(&self) -> super::newmark::LinearSystem<'_> {
        super::newmark::LinearSystem {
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

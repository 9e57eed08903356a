//! Plain draw data for the 3D view, built from the simulation state by pure functions.
//!
//! World frame (metres, f32): the gearbox's global axes (x along the line of centres, y up, z
//! along the shafts). Triangles carry a normal and a colour; lines a colour. The renderer draws
//! these and knows nothing of gears.

use glam::{Vec3, Vec4};

use crate::runner::{Frame, ModelLayout};
use crate::sim::geometry::GearPair;
use crate::sim::profile::ToothProfile;
use crate::sim::ste::LoadedContact;

/// A vertex of the lit-triangle and line pipelines. Mirrors `Vertex` in `shaders/common.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// Position, m.
    pub position: [f32; 3],
    /// Unit normal (unused by lines).
    pub normal: [f32; 3],
    /// Linear RGBA colour.
    pub color: [f32; 4],
}

/// Triangles (lit) and lines (unlit) of one frame.
#[derive(Debug, Clone, Default)]
pub struct SceneData {
    /// Triangle list.
    pub triangles: Vec<Vertex>,
    /// Line list (pairs of vertices).
    pub lines: Vec<Vertex>,
    /// The mesh view: the pitch point at the gears' front face, and the distance to it that
    /// keeps the camera between that face and the bearings in front of it (they would hide
    /// the mesh), m.
    pub mesh_view: (Vec3, f32),
    /// A bounding sphere (centre, radius) of the whole gearbox, m.
    pub bounds: (Vec3, f32),
}

impl SceneData {
    fn tri(&mut self, a: Vec3, b: Vec3, c: Vec3, color: Vec4) {
        let n = (b - a).cross(c - a).normalize_or_zero();
        for p in [a, b, c] {
            self.triangles.push(Vertex {
                position: p.to_array(),
                normal: n.to_array(),
                color: color.to_array(),
            });
        }
    }

    fn quad(&mut self, a: Vec3, b: Vec3, c: Vec3, d: Vec3, color: Vec4) {
        self.tri(a, b, c, color);
        self.tri(a, c, d, color);
    }

    fn line(&mut self, a: Vec3, b: Vec3, color: Vec4) {
        for p in [a, b] {
            self.lines.push(Vertex {
                position: p.to_array(),
                normal: [0.0, 0.0, 1.0],
                color: color.to_array(),
            });
        }
    }

    /// An axis-aligned box.
    fn cuboid(&mut self, centre: Vec3, half: Vec3, color: Vec4) {
        let c = |sx: f32, sy: f32, sz: f32| centre + half * Vec3::new(sx, sy, sz);
        let faces = [
            [
                c(1., -1., -1.),
                c(1., 1., -1.),
                c(1., 1., 1.),
                c(1., -1., 1.),
            ],
            [
                c(-1., -1., 1.),
                c(-1., 1., 1.),
                c(-1., 1., -1.),
                c(-1., -1., -1.),
            ],
            [
                c(-1., 1., -1.),
                c(-1., 1., 1.),
                c(1., 1., 1.),
                c(1., 1., -1.),
            ],
            [
                c(-1., -1., 1.),
                c(-1., -1., -1.),
                c(1., -1., -1.),
                c(1., -1., 1.),
            ],
            [
                c(-1., -1., 1.),
                c(1., -1., 1.),
                c(1., 1., 1.),
                c(-1., 1., 1.),
            ],
            [
                c(1., -1., -1.),
                c(-1., -1., -1.),
                c(-1., 1., -1.),
                c(1., 1., -1.),
            ],
        ];
        for [a, b, cc, d] in faces {
            self.quad(a, b, cc, d, color);
        }
    }
}

/// Colours of the view.
pub mod colors {
    use glam::Vec4;
    /// Pinion.
    pub const PINION: Vec4 = Vec4::new(0.80, 0.55, 0.25, 1.0);
    /// Gear.
    pub const GEAR: Vec4 = Vec4::new(0.45, 0.60, 0.80, 1.0);
    /// Shafts.
    pub const SHAFT: Vec4 = Vec4::new(0.62, 0.62, 0.66, 1.0);
    /// Bearings.
    pub const BEARING: Vec4 = Vec4::new(0.25, 0.25, 0.28, 1.0);
    /// Pedestals.
    pub const PEDESTAL: Vec4 = Vec4::new(0.42, 0.36, 0.30, 1.0);
    /// Line of action.
    pub const LOA: Vec4 = Vec4::new(0.1, 0.1, 0.1, 1.0);
    /// Tip relief zones on the path of contact.
    pub const RELIEF: Vec4 = Vec4::new(0.95, 0.55, 0.05, 1.0);
}

/// Points per flank of the gears in the 3D view ([`gear_outline`]'s `teeth_detail`): enough for
/// a smooth involute when zoomed onto the mesh, few enough for a software rasteriser.
pub const GEAR_DETAIL: usize = 8;

/// The gear outline (closed polygon, counter-clockwise) of gear `g` in its own frame, rotated
/// by `angle`, m. `teeth_detail` points per flank.
pub fn gear_outline(
    pair: &GearPair,
    member: usize,
    angle: f64,
    teeth_detail: usize,
) -> Vec<[f64; 2]> {
    let g = &pair.gears[member];
    let prof = ToothProfile::new(pair, g);
    let flank = prof.flank_outline(teeth_detail / 2, teeth_detail);
    let z = g.teeth as usize;
    let pitch = 2.0 * std::f64::consts::PI / z as f64;
    let mut pts = Vec::with_capacity(z * flank.len() * 2);
    for k in 0..z {
        // Tooth k's centreline at polar angle π/2 − k·pitch + angle (tooth frame +y).
        let c = std::f64::consts::FRAC_PI_2 + k as f64 * pitch + angle;
        // Left flank (mirror, h < 0) from tip to root, then right flank from root to tip, going
        // clockwise around the tooth; reversed at the end for a CCW polygon.
        let to_world = |h: f64, y: f64| {
            let (s, co) = (c - std::f64::consts::FRAC_PI_2).sin_cos();
            [h * co - y * s, h * s + y * co]
        };
        for p in flank.iter() {
            pts.push(to_world(p[0], p[1]));
        }
        for p in flank.iter().rev() {
            pts.push(to_world(-p[0], p[1]));
        }
    }
    pts
}

/// The rotation of each gear's outline ([`gear_outline`]'s `angle`) at pinion angle
/// `pinion_angle` (rad) with the gears' elastic `twist` (rad), the pinion centred at the origin
/// and the gear at (a_w, 0): at θ = 0 a pair touches at s_A on the line of action, on the
/// pinion's leading (left, larger polar angle) flank and the gear's left flank, so each tooth's
/// centreline sits at the contact point's polar angle minus the half tooth angle there; then the
/// pinion turns counter-clockwise by θ and the gear clockwise by θ z₁/z₂.
pub fn gear_angles(pair: &GearPair, pinion_angle: f64, twist: [f64; 2]) -> [f64; 2] {
    let (sa0, ca0) = pair.working_pressure_angle.sin_cos();
    let rb1 = pair.gears[0].base_radius;
    let contact = [
        rb1 * ca0 + pair.path_start * sa0,
        -rb1 * sa0 + pair.path_start * ca0,
    ];
    let centres_x = [0.0, pair.center_distance];
    let mut centreline = [0.0f64; 2];
    for (member, cl) in centreline.iter_mut().enumerate() {
        let prof = ToothProfile::new(pair, &pair.gears[member]);
        let rel = [contact[0] - centres_x[member], contact[1]];
        let r = rel[0].hypot(rel[1]);
        *cl = rel[1].atan2(rel[0]) - prof.involute_half_angle_at_radius(r);
    }
    let ratio = f64::from(pair.spec.teeth[0]) / f64::from(pair.spec.teeth[1]);
    [
        centreline[0] + pinion_angle + twist[0] - std::f64::consts::FRAC_PI_2,
        centreline[1] - pinion_angle * ratio + twist[1] - std::f64::consts::FRAC_PI_2,
    ]
}

/// Builds the 3D scene of one frame: shafts deformed by `amplification` × the displacements,
/// the two gears at their angles, bearings and pedestals, the line of action with the contact
/// points coloured and sized by the share of the load each carries. With `loaded` (the pair's
/// loaded tooth contact with its tip relief) the shares are that contact's at the frame's mesh
/// position, and the relief zones are drawn on the path of contact. `camera_distance` (m, None:
/// the whole gearbox's) sizes the contact markers: large enough to see from afar, small enough
/// not to hide the teeth close up.
pub fn build(
    pair: &GearPair,
    frame: &Frame,
    layout: &ModelLayout,
    amplification: f64,
    loaded: Option<&LoadedContact>,
    camera_distance: Option<f32>,
) -> SceneData {
    let marker = camera_distance.map_or(1.0, |d| (d / MARKER_FULL_SIZE_AT).sqrt().clamp(0.2, 1.0));
    let mut s = SceneData::default();
    let aw = pair.center_distance as f32;
    let centres = [Vec3::ZERO, Vec3::new(aw, 0.0, 0.0)];
    let b = pair.spec.face_width as f32;
    let amp = amplification as f32;
    // Shafts as tubes through the deformed nodes.
    let radii = [
        pair.gears[0].bore_radius as f32,
        pair.gears[1].bore_radius as f32,
    ];
    let mut gear_z = [0.0f32; 2];
    for sh in 0..2 {
        let nodes = &frame.node_z[sh];
        if nodes.is_empty() {
            continue;
        }
        let ring = 16;
        let at = |i: usize, k: usize| {
            let xy = frame.shaft_xy[sh].get(i).copied().unwrap_or([0.0, 0.0]);
            let a = k as f32 / ring as f32 * std::f32::consts::TAU;
            let off = Vec3::new(xy[0] as f32 * amp, xy[1] as f32 * amp, 0.0);
            (
                centres[sh]
                    + off
                    + Vec3::new(radii[sh] * a.cos(), radii[sh] * a.sin(), nodes[i] as f32),
                Vec3::new(a.cos(), a.sin(), 0.0),
            )
        };
        for i in 0..nodes.len() - 1 {
            for k in 0..ring {
                let (p00, _) = at(i, k);
                let (p01, _) = at(i, k + 1);
                let (p10, _) = at(i + 1, k);
                let (p11, _) = at(i + 1, k + 1);
                s.quad(p00, p01, p11, p10, colors::SHAFT);
            }
        }
        // End caps, so that the tube is a closed solid (only outsides are drawn).
        for (i, outward_z) in [(0, false), (nodes.len() - 1, true)] {
            let centre = (0..ring).map(|k| at(i, k).0).sum::<Vec3>() / ring as f32;
            for k in 0..ring {
                let (a, b) = (at(i, k).0, at(i, k + 1).0);
                if outward_z {
                    s.tri(centre, a, b, colors::SHAFT);
                } else {
                    s.tri(centre, b, a, colors::SHAFT);
                }
            }
        }
        // The gear at its node, the bearings at theirs, pedestals where the housing has them.
        gear_z[sh] = nodes.get(layout.gear_node[sh]).copied().unwrap_or(0.0) as f32;
        for &zb in &layout.bearings[sh] {
            let i = nodes
                .iter()
                .position(|z| (z - zb).abs() < 1e-6)
                .unwrap_or(0);
            let xy = frame.shaft_xy[sh].get(i).copied().unwrap_or([0.0, 0.0]);
            let c = centres[sh] + Vec3::new(xy[0] as f32 * amp, xy[1] as f32 * amp, zb as f32);
            // Slim bearings and pedestals, so that the mesh stays visible from the front.
            let r = radii[sh] * 1.3;
            s.cuboid(c, Vec3::new(r, r, BEARING_HALF_WIDTH), colors::BEARING);
            if layout.pedestals {
                let ped = centres[sh] + Vec3::new(0.0, -r - 0.025, zb as f32);
                s.cuboid(ped, Vec3::new(r * 0.8, 0.025, 0.012), colors::PEDESTAL);
            }
        }
    }
    // Gears. At θ = 0 a pair touches at s_A on the line of action, on the pinion's leading
    // (left, larger polar angle) flank and the gear's left flank: each tooth's centreline sits
    // at the contact point's polar angle minus the half tooth angle there. Then the pinion
    // turns counter-clockwise by θ and the gear clockwise by θ z₁/z₂, plus their elastic twist.
    let theta = gear_angles(pair, frame.pinion_angle, frame.gear_twist);
    for member in 0..2 {
        let outline = gear_outline(pair, member, theta[member], GEAR_DETAIL);
        let xy = frame.shaft_xy[member]
            .get(layout.gear_node[member])
            .copied()
            .unwrap_or([0.0, 0.0]);
        let c = centres[member] + Vec3::new(xy[0] as f32 * amp, xy[1] as f32 * amp, 0.0);
        let color = if member == 0 {
            colors::PINION
        } else {
            colors::GEAR
        };
        let face = Vec4::new(color.x * 0.92, color.y * 0.92, color.z * 0.92, 1.0);
        let z0 = gear_z[member] - b / 2.0;
        let z1f = gear_z[member] + b / 2.0;
        let n = outline.len();
        let p =
            |i: usize, z: f32| c + Vec3::new(outline[i % n][0] as f32, outline[i % n][1] as f32, z);
        for i in 0..n {
            // Side wall (outward: the outline runs counter-clockwise).
            s.quad(p(i, z0), p(i + 1, z0), p(i + 1, z1f), p(i, z1f), color);
        }
        // Faces: each tooth fanned from a point on its centreline inside the root circle, the
        // root gaps and the inner polygon of those points fanned from the centre. Short
        // triangles, no slivers from the centre to every outline point: a tiled (software)
        // rasteriser visits each block of pixels a few times instead of dozens.
        let teeth = pair.gears[member].teeth as usize;
        let per = n / teeth.max(1);
        let r_in = 0.85 * pair.gears[member].root_radius as f32;
        let inner: Vec<Vec3> = (0..teeth)
            .map(|k| {
                let (first, last) = (outline[k * per], outline[k * per + per - 1]);
                let mid = glam::Vec2::new((first[0] + last[0]) as f32, (first[1] + last[1]) as f32);
                c + (mid.normalize_or_zero() * r_in).extend(0.0)
            })
            .collect();
        for (z, front) in [(z1f, true), (z0, false)] {
            let at = Vec3::Z * z;
            let mut tri = |a: Vec3, b: Vec3, cc: Vec3| {
                if front {
                    s.tri(a, b, cc, face);
                } else {
                    s.tri(a, cc, b, face);
                }
            };
            for k in 0..teeth {
                let (ck, ck1) = (inner[k] + at, inner[(k + 1) % teeth] + at);
                for i in k * per..k * per + per - 1 {
                    tri(ck, p(i, z), p(i + 1, z));
                }
                let (last, next) = (p(k * per + per - 1, z), p((k + 1) * per, z));
                tri(ck, last, next);
                tri(ck, next, ck1);
                tri(c + at, ck, ck1);
            }
        }
    }
    // Line of action at the gear plane: T₁ = r_b1 (cos α_w, −sin α_w), n = (sin α_w, cos α_w).
    let (sa, ca) = (
        pair.working_pressure_angle.sin() as f32,
        pair.working_pressure_angle.cos() as f32,
    );
    let rb1 = pair.gears[0].base_radius as f32;
    let t1 = Vec3::new(rb1 * ca, -rb1 * sa, 0.0);
    let n = Vec3::new(sa, ca, 0.0);
    let front = Vec3::Z * (gear_z[0] + b / 2.0 + 0.002);
    let len = pair.line_of_action_length as f32;
    s.line(t1 + front, t1 + n * len + front, colors::LOA);
    // The line as a dark ribbon 0.8 mm wide in the gear plane, visible at any zoom.
    let side = Vec3::new(-ca, sa, 0.0) * 0.0004;
    s.quad(
        t1 + front - side,
        t1 + n * len + front - side,
        t1 + n * len + front + side,
        t1 + front + side,
        colors::LOA,
    );
    // The path of contact, thicker: from s_A to s_E.
    let (sa_p, se_p) = (pair.path_start as f32, pair.path_end as f32);
    for k in 0..3 {
        let o = Vec3::new(-ca, sa, 0.0) * (k as f32 - 1.0) * 0.0004;
        s.line(
            t1 + n * sa_p + front + o,
            t1 + n * se_p + front + o,
            Vec4::new(0.2, 0.2, 0.2, 1.0),
        );
    }
    // The relief zones, orange, beside the path: the gear's tip relief from s_A, the pinion's
    // up to s_E.
    if let Some(l) = loaded {
        let zones = [
            (
                pair.path_start,
                pair.path_start + l.relief.gear.length,
                l.relief.gear.amount,
            ),
            (
                pair.path_end - l.relief.pinion.length,
                pair.path_end,
                l.relief.pinion.amount,
            ),
        ];
        for (a, b, amount) in zones {
            if b - a > 0.0 && amount > 0.0 {
                let o = Vec3::new(-ca, sa, 0.0) * 0.0016;
                let (a, b) = (a as f32, b as f32);
                s.quad(
                    t1 + n * a + front + o * 0.5,
                    t1 + n * b + front + o * 0.5,
                    t1 + n * b + front + o * 1.5,
                    t1 + n * a + front + o * 1.5,
                    colors::RELIEF,
                );
            }
        }
    }
    use crate::sim::gearbox::nonlinear::Contact;
    let shares = match loaded {
        Some(l) => {
            let rb1 = pair.gears[0].base_radius;
            l.shares_at(rb1 * frame.pinion_angle)
        }
        None => frame.contacts.clone(),
    };
    for &(pos, share) in &shares {
        let p = t1 + n * pos as f32 + front;
        // Drive flanks: coloured by the load share. Teeth apart (free flight): small grey
        // markers where the pairs would touch. Back flanks: violet.
        let (color, r) = match frame.contact {
            Contact::Drive => (load_color(share as f32), 0.0015 + 0.003 * share as f32),
            Contact::Free => (Vec4::new(0.6, 0.6, 0.6, 1.0), 0.0008),
            Contact::Back => (
                Vec4::new(0.55, 0.2, 0.8, 1.0),
                0.0015 + 0.003 * share as f32,
            ),
        };
        let r = r * marker;
        s.cuboid(
            p + Vec3::Z * 0.001 * marker,
            Vec3::new(r, r, 0.0015 * marker),
            color,
        );
    }
    // Frame the mesh: the pitch point at the gears' front face, seen from between that face
    // and the nearest bearing in front of it.
    let rw1 = (pair.center_distance * pair.gears[0].base_radius
        / (pair.gears[0].base_radius + pair.gears[1].base_radius)) as f32;
    let face = gear_z[0] + b / 2.0;
    let front_bearing = layout
        .bearings
        .iter()
        .flatten()
        .map(|&z| z as f32 - BEARING_HALF_WIDTH)
        .filter(|&z| z > face)
        .fold(f32::INFINITY, f32::min);
    // From the face out to 85 % of the gap (the camera looks a little from the side and from
    // above), at most 4 path lengths of contact: the meshing teeth fill the view.
    let gap = 0.85 * (front_bearing - face) / (MESH_YAW.cos() * MESH_PITCH.cos());
    let near = (4.0 * pair.line_of_action_length as f32).max(0.02);
    s.mesh_view = (Vec3::new(rw1, 0.0, face), near.min(gap).max(0.01));
    // The whole gearbox: both shafts' length and the centre distance.
    let z_all = frame.node_z.iter().flatten().map(|&z| z as f32);
    let (z_lo, z_hi) = z_all.fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), z| {
        (a.min(z), b.max(z))
    });
    let (z_lo, z_hi) = if z_lo <= z_hi {
        (z_lo, z_hi)
    } else {
        (0.0, 0.3)
    };
    // Across: from the pinion's tip to the gear's, up and down the larger tip and the
    // pedestals under the bearings.
    let tips = [0, 1].map(|m| pair.gears[m].tip_radius as f32);
    let (x_lo, x_hi) = (-tips[0], aw + tips[1]);
    let y = tips[0].max(tips[1]).max(radii[1] * 1.3 + 0.05);
    let half = 0.5 * Vec3::new(x_hi - x_lo, 2.0 * y, z_hi - z_lo);
    s.bounds = (
        Vec3::new(0.5 * (x_lo + x_hi), 0.0, 0.5 * (z_lo + z_hi)),
        half.length().max(0.05),
    );
    s
}

/// Camera distance from which the contact markers are drawn at full size, m (about the whole
/// gearbox's); closer, they shrink with the square root of the distance.
const MARKER_FULL_SIZE_AT: f32 = 0.384;

/// Half the axial width of a drawn bearing, m.
const BEARING_HALF_WIDTH: f32 = 0.006;

/// Azimuth of the mesh view about +y, rad.
pub const MESH_YAW: f32 = 0.28;

/// Elevation of the mesh view, rad.
pub const MESH_PITCH: f32 = 0.2;

/// Colour of a contact by its share of the mesh force: blue (little) through green to red (all).
pub fn load_color(share: f32) -> Vec4 {
    let t = share.clamp(0.0, 1.0);
    if t < 0.5 {
        let u = t / 0.5;
        Vec4::new(0.1, 0.3 + 0.5 * u, 0.9 - 0.6 * u, 1.0)
    } else {
        let u = (t - 0.5) / 0.5;
        Vec4::new(0.1 + 0.85 * u, 0.8 - 0.6 * u, 0.3 - 0.2 * u, 1.0)
    }
}

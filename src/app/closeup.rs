//! The mesh close-up: the meshing zone in 2D, large enough for the back of a classroom.
//!
//! The real tooth outlines of both gears at the pinion's angle (the 3D view's, from
//! [`crate::scene::gear_outline`] and [`crate::scene::gear_angles`]), the base circles, the
//! line of action from T₁ to T₂, the path of contact A–E with its zones of one, two and three
//! pairs in contact, each loaded contact as a disc sized and coloured by its share of the load,
//! and the number of pairs in contact in large type.

use egui::{Color32, FontId, Pos2, Rect, Stroke};

use crate::sim::geometry::GearPair;

/// "1 pair", "2 pairs".
pub fn pair_count(n: usize) -> String {
    if n == 1 {
        "1 pair".into()
    } else {
        format!("{n} pairs")
    }
}

/// Colour of a zone of the path of contact with `pairs` pairs in contact.
pub fn zone_color(pairs: usize) -> Color32 {
    match pairs {
        0 | 1 => Color32::from_rgb(205, 55, 40),
        2 => Color32::from_rgb(225, 150, 20),
        _ => Color32::from_rgb(40, 150, 60),
    }
}

/// The zones of the path of contact [s_A, s_E] (m from T₁): (from, to, pairs in contact while
/// one pair is there). A contact at s has companions at s ± k p_b, so the count changes at
/// s_A + k p_b and s_E − k p_b.
pub fn path_zones(path_start: f64, path_end: f64, base_pitch: f64) -> Vec<(f64, f64, usize)> {
    if !(path_end > path_start && base_pitch > 0.0) {
        return Vec::new();
    }
    let mut cuts = vec![path_start, path_end];
    let mut k = 1.0;
    while path_start + k * base_pitch < path_end {
        cuts.push(path_start + k * base_pitch);
        cuts.push(path_end - k * base_pitch);
        k += 1.0;
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    cuts.windows(2)
        .map(|w| {
            let mid = 0.5 * (w[0] + w[1]);
            let below = ((mid - path_start) / base_pitch).floor() as i64;
            let above = ((path_end - mid) / base_pitch).floor() as i64;
            (w[0], w[1], (below + above + 1).max(0) as usize)
        })
        .collect()
}

/// What one close-up shows.
#[derive(Debug, Clone)]
pub struct Closeup<'a> {
    /// The design's name.
    pub name: &'a str,
    /// Its geometry.
    pub pair: &'a GearPair,
    /// Pinion angle, rad (the gear follows).
    pub pinion_angle: f64,
    /// Elastic twist of the gears, rad.
    pub twist: [f64; 2],
    /// The pairs in contact: position on the line of action (m from T₁) and share of the load.
    pub contacts: Vec<(f64, f64)>,
    /// Whether the teeth touch at all (free flight across the backlash: none do).
    pub apart: bool,
}

/// The pairs in contact at pinion angle `theta` from the kinematics alone (no load model): the
/// positions s_A + (r_b1 θ mod p_b) + k p_b on the path, sharing the load equally.
pub fn kinematic_contacts(pair: &GearPair, theta: f64) -> Vec<(f64, f64)> {
    let pb = pair.base_pitch;
    let first = pair.path_start + (pair.gears[0].base_radius * theta).rem_euclid(pb);
    let mut s: Vec<f64> = Vec::new();
    let mut x = first;
    while x <= pair.path_end + 1e-12 {
        s.push(x);
        x += pb;
    }
    let mut x = first - pb;
    while x >= pair.path_start - 1e-12 {
        s.push(x);
        x -= pb;
    }
    let n = s.len().max(1) as f64;
    s.into_iter().map(|p| (p, 1.0 / n)).collect()
}

/// Points per flank of the close-up's outlines (the 3D view uses fewer): 14 keep a tooth of
/// 100 points smooth; each point is two triangles a software renderer pays about 2 µs for.
const CLOSEUP_DETAIL: usize = 14;

/// The tooth outlines of both gears of `pair` at angle 0 ([`crate::scene::gear_outline`]),
/// kept for the last few pairs drawn: the profiles take longer than a frame's drawing.
fn outlines_of(pair: &GearPair) -> std::sync::Arc<[Vec<[f64; 2]>; 2]> {
    type Cache = Vec<(
        crate::sim::geometry::GearPairSpec,
        std::sync::Arc<[Vec<[f64; 2]>; 2]>,
    )>;
    static CACHE: std::sync::Mutex<Cache> = std::sync::Mutex::new(Vec::new());
    let mut cache = CACHE
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some((_, o)) = cache.iter().find(|(spec, _)| *spec == pair.spec) {
        return o.clone();
    }
    let o = std::sync::Arc::new(
        [0, 1].map(|m| crate::scene::gear_outline(pair, m, 0.0, CLOSEUP_DETAIL)),
    );
    if cache.len() >= 4 {
        cache.remove(0);
    }
    cache.push((pair.spec.clone(), o.clone()));
    o
}

/// Draws `c` into `rect` of `painter`.
pub fn draw(painter: &egui::Painter, rect: Rect, c: &Closeup<'_>) {
    let pair = c.pair;
    let (sa, ca) = pair.working_pressure_angle.sin_cos();
    let rb1 = pair.gears[0].base_radius;
    let t1 = [rb1 * ca, -rb1 * sa];
    let n = [sa, ca];
    let on_line = |s: f64| [t1[0] + n[0] * s, t1[1] + n[1] * s];
    let length = pair.line_of_action_length;
    // As a textbook draws it: the line of centres upright (the pinion below, the gear above),
    // the line of action T₁T₂ across at the working pressure angle, framed with a margin and
    // the pitch point in the middle.
    let centre = on_line(0.5 * length);
    let (wide, high) = (length * ca, length * sa);
    let scale =
        (rect.width() as f64 / (1.12 * wide)).min(rect.height() as f64 / (high + 0.5 * length));
    let mid = rect.center() + egui::vec2(0.0, 12.0);
    let to_screen = |p: [f64; 2]| {
        // World x (towards the gear) is up on the screen, world y to the left.
        Pos2::new(
            mid.x - ((p[1] - centre[1]) * scale) as f32,
            mid.y - ((p[0] - centre[0]) * scale) as f32,
        )
    };
    // No background fill: the window is cleared to the panel colour, and on a software
    // renderer a fill of the whole close-up costs as much as drawing all of it again.
    let painter = painter.with_clip_rect(rect);
    // Only what is in view is drawn: each outline in the runs of its points inside the view
    // (a software renderer pays for every segment it tessellates, seen or not).
    let inside = rect.expand(30.0);
    let draw_in_view = |pts: &[Pos2], stroke: Stroke| {
        let mut run: Vec<Pos2> = Vec::new();
        for p in pts {
            if inside.contains(*p) {
                run.push(*p);
            } else if !run.is_empty() {
                run.push(*p);
                painter.add(egui::Shape::line(std::mem::take(&mut run), stroke));
            }
        }
        if run.len() > 1 {
            painter.add(egui::Shape::line(run, stroke));
        }
    };
    // Base circles, thin and grey.
    let centres = [[0.0, 0.0], [pair.center_distance, 0.0]];
    for (member, centre_m) in centres.iter().enumerate() {
        let r = pair.gears[member].base_radius;
        // 240 points: a circle up to a thousand points in radius on screen departs from its
        // 1.5° chords by under 0.1 point (and each segment costs a software renderer).
        let pts: Vec<Pos2> = (0..=240)
            .map(|k| {
                let a = k as f64 / 240.0 * std::f64::consts::TAU;
                to_screen([centre_m[0] + r * a.cos(), centre_m[1] + r * a.sin()])
            })
            .collect();
        draw_in_view(&pts, Stroke::new(1.0, Color32::from_gray(150)));
    }
    // The tooth outlines at the run's angle.
    let theta = crate::scene::gear_angles(pair, c.pinion_angle, c.twist);
    let colors = [
        Color32::from_rgb(190, 120, 40),
        Color32::from_rgb(60, 110, 180),
    ];
    let outlines = outlines_of(pair);
    for member in 0..2 {
        // The outline at angle 0, turned by the gear's angle.
        let (sn, cs) = theta[member].sin_cos();
        let mut pts: Vec<Pos2> = outlines[member]
            .iter()
            .map(|p| {
                let q = [p[0] * cs - p[1] * sn, p[0] * sn + p[1] * cs];
                to_screen([centres[member][0] + q[0], centres[member][1] + q[1]])
            })
            .collect();
        if let Some(first) = pts.first().copied() {
            pts.push(first);
        }
        draw_in_view(&pts, Stroke::new(2.0, colors[member]));
    }
    // Line of action T₁T₂, then the path of contact A–E over it in its zones.
    let (p_t1, p_t2) = (to_screen(on_line(0.0)), to_screen(on_line(length)));
    painter.line_segment([p_t1, p_t2], Stroke::new(2.0, Color32::from_gray(30)));
    for (a, b, pairs) in path_zones(pair.path_start, pair.path_end, pair.base_pitch) {
        painter.line_segment(
            [to_screen(on_line(a)), to_screen(on_line(b))],
            Stroke::new(9.0, zone_color(pairs)),
        );
    }
    // The loaded contacts: a disc per pair, its size and colour its share of the load.
    for &(s, share) in &c.contacts {
        let p = to_screen(on_line(s));
        let (fill, r) = if c.apart {
            (Color32::from_gray(170), 6.0)
        } else {
            let v = crate::scene::load_color(share as f32);
            let to8 = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
            (
                Color32::from_rgb(to8(v.x), to8(v.y), to8(v.z)),
                7.0 + 13.0 * share.clamp(0.0, 1.0) as f32,
            )
        };
        painter.circle(p, r, fill, Stroke::new(1.5, Color32::BLACK));
    }
    // The points' names after the discs and beside the line, below it by more than the
    // largest disc's radius (20 points): a contact at A or E no longer hides its letter.
    let along = (p_t2 - p_t1).normalized();
    let below = if along.x >= 0.0 {
        egui::vec2(-along.y, along.x)
    } else {
        egui::vec2(along.y, -along.x)
    };
    let label = |p: Pos2, text: &str| {
        painter.text(
            p + 24.0 * below,
            egui::Align2::CENTER_CENTER,
            text,
            FontId::proportional(18.0),
            Color32::from_gray(20),
        );
    };
    label(p_t1, "T₁");
    label(p_t2, "T₂");
    label(to_screen(on_line(pair.path_start)), "A");
    label(to_screen(on_line(pair.path_end)), "E");
    // The count in large type, then the design and its contact ratio.
    let count = c.contacts.len();
    let headline = if c.apart {
        "teeth apart".to_string()
    } else {
        format!("{} in contact", pair_count(count))
    };
    let top = rect.left_top() + egui::vec2(10.0, 6.0);
    painter.text(
        top,
        egui::Align2::LEFT_TOP,
        headline,
        FontId::proportional(34.0),
        zone_color(count),
    );
    painter.text(
        top + egui::vec2(0.0, 40.0),
        egui::Align2::LEFT_TOP,
        format!("{} · ε = {:.3}", c.name, pair.contact_ratio),
        FontId::proportional(20.0),
        Color32::from_gray(30),
    );
    // The legend, wrapped to the close-up's width.
    let legend = painter.layout(
        "path A–E: red 1 pair · amber 2 · green 3 in contact · discs: load share".into(),
        FontId::proportional(14.0),
        Color32::from_gray(60),
        rect.width() - 20.0,
    );
    let at = rect.left_bottom() + egui::vec2(10.0, -6.0 - legend.size().y);
    painter.galley(at, legend, Color32::from_gray(60));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zones_of_a_contact_ratio_between_one_and_two_are_double_single_double() {
        // ε = 1.5: A–B double (0.5 p_b), B–D single (0.5 p_b), D–E double (0.5 p_b).
        let z = path_zones(0.0, 1.5, 1.0);
        assert_eq!(z, vec![(0.0, 0.5, 2), (0.5, 1.0, 1), (1.0, 1.5, 2)]);
    }

    #[test]
    fn zones_of_a_contact_ratio_between_two_and_three_are_triple_double_triple() {
        // ε = 2.4: triple for 0.4 p_b at each end, double in between.
        let z = path_zones(0.0, 2.4, 1.0);
        let pairs: Vec<usize> = z.iter().map(|x| x.2).collect();
        assert_eq!(pairs, vec![3, 2, 3, 2, 3]);
        // The share of the cycle in triple contact is ε − 2, as the stiffness regions have it.
        let triple: f64 = z.iter().filter(|x| x.2 == 3).map(|x| x.1 - x.0).sum();
        assert!((triple / 3.0 - 0.4).abs() < 1e-12, "{triple}");
    }
}

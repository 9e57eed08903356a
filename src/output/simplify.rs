//! Polylines with fewer points that draw the same: the points that lie within a fraction of a
//! pixel of the line through their neighbours are left out (Ramer–Douglas–Peucker).
//!
//! A software rasteriser pays for every triangle: a line segment is two, and a smooth curve
//! (a mesh stiffness cycle, an STE curve) or one sampled several times a pixel paints the same
//! pixels many times over. The explorer's plots draw their curves through this first, with the
//! tolerance a quarter of a pixel at the plot's scale.

/// The points of `points` to draw, in order: the first and the last, and every point farther
/// than `tolerance` from the chord between the points kept on either side of it, distances
/// measured after scaling x by `scale[0]` and y by `scale[1]` (pixels per data unit). Every
/// point left out lies within `tolerance` of the segment between the kept points around it.
///
/// A point with a non-finite coordinate is kept, and the runs between such points are
/// simplified each on its own. A scale that is not finite and positive leaves the points as
/// they are.
pub fn simplify(points: &[[f64; 2]], scale: [f64; 2], tolerance: f64) -> Vec<[f64; 2]> {
    let usable = scale.iter().all(|s| s.is_finite() && *s > 0.0) && tolerance >= 0.0;
    if !usable || points.len() <= 2 {
        return points.to_vec();
    }
    let finite = |p: &[f64; 2]| p[0].is_finite() && p[1].is_finite();
    let mut keep = vec![false; points.len()];
    let mut start = 0;
    while start < points.len() {
        if !finite(&points[start]) {
            keep[start] = true;
            start += 1;
            continue;
        }
        let end = (start..points.len())
            .find(|&i| !finite(&points[i]))
            .unwrap_or(points.len());
        mark(&points[start..end], scale, tolerance, &mut keep[start..end]);
        start = end;
    }
    points
        .iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(p, _)| *p)
        .collect()
}

/// Marks in `keep` the points of the finite run `points` that [`simplify`] keeps.
fn mark(points: &[[f64; 2]], scale: [f64; 2], tolerance: f64, keep: &mut [bool]) {
    let n = points.len();
    keep[0] = true;
    keep[n - 1] = true;
    let at = |i: usize| [points[i][0] * scale[0], points[i][1] * scale[1]];
    // Chords still to split, as (first, last) indices; a stack instead of recursion.
    let mut stack = vec![(0, n - 1)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (pa, pb) = (at(a), at(b));
        let far = (a + 1..b)
            .map(|i| (i, distance_to_segment(at(i), pa, pb)))
            .max_by(|x, y| x.1.total_cmp(&y.1));
        if let Some((i, d)) = far {
            // A distance that is not a number (coordinates too large to scale) keeps the point.
            if d.is_nan() || d > tolerance {
                keep[i] = true;
                stack.push((a, i));
                stack.push((i, b));
            }
        }
    }
}

/// The distance from `p` to the segment from `a` to `b`.
fn distance_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (ex, ey) = (p[0] - a[0] - t * dx, p[1] - a[1] - t * dy);
    (ex * ex + ey * ey).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The largest distance from a point of `points` to the simplified line's segment that
    /// spans it (scaled), and whether the kept points are a subsequence with both ends.
    fn worst(points: &[[f64; 2]], kept: &[[f64; 2]], scale: [f64; 2]) -> (f64, bool) {
        let s = |p: [f64; 2]| [p[0] * scale[0], p[1] * scale[1]];
        let mut idx = Vec::new();
        let mut j = 0;
        for (i, p) in points.iter().enumerate() {
            if j < kept.len() && *p == kept[j] {
                idx.push(i);
                j += 1;
            }
        }
        let ends =
            j == kept.len() && idx.first() == Some(&0) && idx.last() == Some(&(points.len() - 1));
        let mut d: f64 = 0.0;
        for w in idx.windows(2) {
            for p in &points[w[0]..=w[1]] {
                d = d.max(distance_to_segment(s(*p), s(points[w[0]]), s(points[w[1]])));
            }
        }
        (d, ends)
    }

    #[test]
    fn a_straight_line_keeps_its_ends_and_a_step_its_corners() {
        let line: Vec<[f64; 2]> = (0..1000).map(|i| [i as f64, 3.0 * i as f64]).collect();
        assert_eq!(simplify(&line, [1.0, 1.0], 0.25), vec![line[0], line[999]]);
        // A mesh-stiffness-like step: flat, a jump over one sample, flat.
        let step: Vec<[f64; 2]> = (0..200)
            .map(|i| [i as f64 * 0.05, if i < 100 { 800.0 } else { 600.0 }])
            .collect();
        let kept = simplify(&step, [25.0, 0.2], 0.25);
        assert_eq!(kept, vec![step[0], step[99], step[100], step[199]]);
    }

    #[test]
    fn a_sampled_sine_keeps_fewer_points_within_the_tolerance() {
        // 2,000 samples of 20 periods drawn 250 pixels wide and 80 tall.
        let pts: Vec<[f64; 2]> = (0..2000)
            .map(|i| {
                let t = i as f64 * 1e-3;
                [t, (t * 20.0 * std::f64::consts::TAU).sin()]
            })
            .collect();
        let scale = [250.0 / 2.0, 40.0];
        let kept = simplify(&pts, scale, 0.25);
        let (d, ends) = worst(&pts, &kept, scale);
        assert!(ends && d <= 0.25, "{d}");
        // About a dozen points a period at this size, not a hundred.
        assert!(kept.len() < 400, "{}", kept.len());
    }

    #[test]
    fn non_finite_points_split_the_line_and_stay() {
        let mut pts: Vec<[f64; 2]> = (0..10).map(|i| [i as f64, 0.0]).collect();
        pts[5][1] = f64::NAN;
        let kept = simplify(&pts, [1.0, 1.0], 0.25);
        assert_eq!(kept.len(), 5);
        assert_eq!(kept[0], pts[0]);
        assert_eq!(kept[1], pts[4]);
        assert!(kept[2][1].is_nan());
        assert_eq!(&kept[3..], &[pts[6], pts[9]]);
        // Coordinates whose scaled distances overflow keep their points (nothing is dropped
        // on a distance that is not a number).
        let huge = [[0.0, 0.0], [1e300, 1e300], [2e300, 0.0]];
        assert_eq!(simplify(&huge, [1e10, 1e10], 0.25), huge.to_vec());
        // An unusable scale changes nothing.
        assert_eq!(
            simplify(&pts[..5], [f64::NAN, 1.0], 0.25),
            pts[..5].to_vec()
        );
    }

    proptest! {
        #[test]
        fn every_point_left_out_is_within_the_tolerance(
            ys in proptest::collection::vec(-100.0f64..100.0, 3..300),
            sx in 0.1f64..10.0,
            sy in 0.01f64..10.0,
            tol in 0.05f64..2.0,
        ) {
            // A random walk, sometimes doubling back in x.
            let pts: Vec<[f64; 2]> = ys
                .iter()
                .enumerate()
                .map(|(i, y)| [i as f64 + (y * 0.013).sin() * 2.0, *y])
                .collect();
            let kept = simplify(&pts, [sx, sy], tol);
            let (d, ends) = worst(&pts, &kept, [sx, sy]);
            prop_assert!(ends);
            prop_assert!(d <= tol * (1.0 + 1e-12), "{} > {}", d, tol);
        }
    }
}

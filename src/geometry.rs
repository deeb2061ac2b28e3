//! Small 2D geometry helpers: polygons and segments.

/// Even-odd point-in-polygon test. Points on an edge count as inside for edges whose
/// interior lies to the left or below (half-open rule), so a lattice never double-counts.
pub fn point_in_polygon(p: [f64; 2], poly: &[[f64; 2]]) -> bool {
    let mut inside = false;
    let n = poly.len();
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Signed area (positive for counter-clockwise vertices).
pub fn polygon_area(poly: &[[f64; 2]]) -> f64 {
    let n = poly.len();
    let mut s = 0.0;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        s += a[0] * b[1] - b[0] * a[1];
    }
    0.5 * s
}

fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

fn segments_cross(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (o1, o2) = (orient(a, b, c), orient(a, b, d));
    let (o3, o4) = (orient(c, d, a), orient(c, d, b));
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return true;
    }
    let on = |p: [f64; 2], q: [f64; 2], r: [f64; 2], o: f64| {
        o == 0.0
            && r[0] >= p[0].min(q[0])
            && r[0] <= p[0].max(q[0])
            && r[1] >= p[1].min(q[1])
            && r[1] <= p[1].max(q[1])
    };
    on(a, b, c, o1) || on(a, b, d, o2) || on(c, d, a, o3) || on(c, d, b, o4)
}

/// The first pair (lowest i, then j) of non-adjacent edges that cross or touch, if any.
/// Edges are swept in order of their smallest x, and only pairs whose boxes overlap are
/// tested: a 3 000-vertex polygon made 4.5 million tests of every pair.
pub fn polygon_self_intersects(poly: &[[f64; 2]]) -> Option<(usize, usize)> {
    let n = poly.len();
    let edge = |i: usize| (poly[i], poly[(i + 1) % n]);
    let mut order: Vec<usize> = (0..n).collect();
    let xmin = |i: usize| edge(i).0[0].min(edge(i).1[0]);
    order.sort_by(|&a, &b| xmin(a).total_cmp(&xmin(b)));
    let mut first: Option<(usize, usize)> = None;
    for (k, &a) in order.iter().enumerate() {
        let (p, q) = edge(a);
        let (ax1, ay0, ay1) = (p[0].max(q[0]), p[1].min(q[1]), p[1].max(q[1]));
        for &b in &order[k + 1..] {
            if xmin(b) > ax1 {
                break;
            }
            let (i, j) = (a.min(b), a.max(b));
            if j == i + 1 || (i == 0 && j == n - 1) {
                continue;
            }
            let (c, d) = edge(b);
            if c[1].max(d[1]) < ay0 || c[1].min(d[1]) > ay1 {
                continue;
            }
            if segments_cross(p, q, c, d) && first.is_none_or(|f| (i, j) < f) {
                first = Some((i, j));
            }
        }
    }
    first
}

/// The x of every point where the polygon's outline meets the line y = level (edges lying
/// on the line left out; a vertex on it counts for both its edges).
pub fn crossings_at_level(poly: &[[f64; 2]], level: f64) -> impl Iterator<Item = f64> + '_ {
    let n = poly.len();
    (0..n).filter_map(move |i| {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let meets = (a[1] - level) * (b[1] - level) <= 0.0 && a[1] != b[1];
        meets.then(|| a[0] + (b[0] - a[0]) * (level - a[1]) / (b[1] - a[1]))
    })
}

/// Distance from p to the segment ab.
pub fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (vx, vy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = vx * vx + vy * vy;
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * vx + (p[1] - a[1]) * vy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (dx, dy) = (p[0] - a[0] - t * vx, p[1] - a[1] - t * vy);
    (dx * dx + dy * dy).sqrt()
}

/// The open rectangle [x0, y0, x1, y1] shrunk by a millionth of its size on each side, so
/// that the tests below ignore what only touches its boundary.
fn shrunk([x0, y0, x1, y1]: [f64; 4]) -> [[f64; 2]; 4] {
    let (ex, ey) = (1e-6 * (x1 - x0), 1e-6 * (y1 - y0));
    let (a, b, c, d) = (x0 + ex, y0 + ey, x1 - ex, y1 - ey);
    [[a, b], [c, b], [c, d], [a, d]]
}

/// Whether a polygon's edges cross the rectangle's interior or a vertex lies in it.
fn edges_meet_rect(poly: &[[f64; 2]], rect: [f64; 4]) -> bool {
    let r = shrunk(rect);
    let n = poly.len();
    let inside = |p: [f64; 2]| p[0] > r[0][0] && p[0] < r[1][0] && p[1] > r[0][1] && p[1] < r[2][1];
    poly.iter().any(|&p| inside(p))
        || (0..n).any(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            (0..4).any(|k| segments_cross(a, b, r[k], r[(k + 1) % 4]))
        })
}

/// Whether the rectangle [x0, y0, x1, y1] lies in the polygon (its boundary may touch it).
pub fn rect_in_polygon(rect: [f64; 4], poly: &[[f64; 2]]) -> bool {
    shrunk(rect).iter().all(|&c| point_in_polygon(c, poly)) && !edges_meet_rect(poly, rect)
}

/// Whether the polygon and the rectangle's interior overlap.
pub fn polygon_meets_rect(poly: &[[f64; 2]], rect: [f64; 4]) -> bool {
    shrunk(rect).iter().any(|&c| point_in_polygon(c, poly)) || edges_meet_rect(poly, rect)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_contains_and_area() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert!(point_in_polygon([0.5, 0.5], &sq));
        assert!(!point_in_polygon([1.5, 0.5], &sq));
        assert_eq!(polygon_area(&sq), 1.0);
        assert!(polygon_self_intersects(&sq).is_none());
        let mut x: Vec<f64> = crossings_at_level(&sq, 0.25).collect();
        x.sort_by(f64::total_cmp);
        assert_eq!(x, [0.0, 1.0]);
        // the bottom edge lies on the line: only its two vertical neighbours meet it
        assert_eq!(crossings_at_level(&sq, 0.0).count(), 2);
    }

    #[test]
    fn bow_tie_is_self_intersecting() {
        let bow = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        assert!(polygon_self_intersects(&bow).is_some());
    }

    #[test]
    fn rectangles_against_polygons() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        // inside, touching the boundary, and reaching out
        assert!(rect_in_polygon([0.2, 0.2, 0.4, 0.4], &sq));
        assert!(rect_in_polygon([0.0, 0.2, 0.4, 1.0], &sq));
        assert!(!rect_in_polygon([0.8, 0.2, 1.2, 0.4], &sq));
        // a notch cut into the square reaching into the rectangle: corners all inside
        let notched = [
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 0.3],
            [0.3, 0.3],
            [0.3, 0.32],
            [1.0, 0.32],
            [1.0, 1.0],
            [0.0, 1.0],
        ];
        assert!(!rect_in_polygon([0.2, 0.2, 0.4, 0.4], &notched));
        // a thin lens across the rectangle, one inside it, one beside it, one on its edge
        let lens = [[0.0, 0.3], [1.0, 0.3], [1.0, 0.32], [0.0, 0.32]];
        assert!(polygon_meets_rect(&lens, [0.2, 0.2, 0.4, 0.4]));
        let dot = [[0.25, 0.25], [0.26, 0.25], [0.26, 0.26]];
        assert!(polygon_meets_rect(&dot, [0.2, 0.2, 0.4, 0.4]));
        let beside = [[0.5, 0.0], [1.0, 0.0], [1.0, 1.0], [0.5, 1.0]];
        assert!(!polygon_meets_rect(&beside, [0.2, 0.2, 0.4, 0.4]));
        let touching = [[0.4, 0.0], [1.0, 0.0], [1.0, 1.0], [0.4, 1.0]];
        assert!(!polygon_meets_rect(&touching, [0.2, 0.2, 0.4, 0.4]));
        // the rectangle inside a polygon that covers it
        assert!(polygon_meets_rect(&sq, [0.2, 0.2, 0.4, 0.4]));
    }

    /// The swept self-intersection test finds the same first pair as testing every pair,
    /// on polygons that cross and polygons that do not (a star, a bow tie, a subdivided
    /// square, a spiral of slightly perturbed points).
    #[test]
    fn swept_self_intersection_equals_every_pair() {
        fn brute(poly: &[[f64; 2]]) -> Option<(usize, usize)> {
            let n = poly.len();
            for i in 0..n {
                for j in i + 1..n {
                    if j == i + 1 || (i == 0 && j == n - 1) {
                        continue;
                    }
                    let (a, b) = (poly[i], poly[(i + 1) % n]);
                    let (c, d) = (poly[j], poly[(j + 1) % n]);
                    if segments_cross(a, b, c, d) {
                        return Some((i, j));
                    }
                }
            }
            None
        }
        let mut polys: Vec<Vec<[f64; 2]>> = vec![
            vec![[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]],
            (0..200)
                .map(|k| {
                    let t = k as f64 / 200.0 * std::f64::consts::TAU;
                    let r = if k % 2 == 0 { 1.0 } else { 0.4 };
                    [r * t.cos(), r * t.sin()]
                })
                .collect(),
            (0..400)
                .map(|k| {
                    let s = (k % 100) as f64 / 100.0;
                    match k / 100 {
                        0 => [s, 0.0],
                        1 => [1.0, s],
                        2 => [1.0 - s, 1.0],
                        _ => [0.0, 1.0 - s],
                    }
                })
                .collect(),
        ];
        // a star traced twice round (it crosses itself many times)
        polys.push(
            (0..50)
                .map(|k| {
                    let t = k as f64 * 2.0 * std::f64::consts::TAU / 50.0 * 1.01;
                    [t.cos() * (1.0 + 0.3 * (k % 3) as f64), t.sin()]
                })
                .collect(),
        );
        for (k, p) in polys.iter().enumerate() {
            assert_eq!(polygon_self_intersects(p), brute(p), "polygon {k}");
        }
        assert!(polygon_self_intersects(&polys[0]).is_some());
        assert!(polygon_self_intersects(&polys[2]).is_none());
        assert!(polygon_self_intersects(&polys[3]).is_some());
    }
}

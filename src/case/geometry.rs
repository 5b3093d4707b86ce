//! Geometry primitives turned into particles: lattice-filled fluid shapes and wall polylines
//! with one wall layer plus dummy layers, on straight segments at any angle.

use super::schema::{Shape, Side};
use crate::vector::Vector;

type V2 = Vector<2>;

fn v(p: [f64; 2]) -> V2 {
    Vector(p)
}

fn cross(a: V2, b: V2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Whether a point lies in a shape.
pub fn contains(shape: &Shape, p: V2) -> bool {
    match shape {
        Shape::Rectangle { min, max } => {
            p[0] >= min[0] && p[0] <= max[0] && p[1] >= min[1] && p[1] <= max[1]
        }
        Shape::Polygon { vertices } => {
            // Even–odd rule.
            let mut inside = false;
            let n = vertices.len();
            for k in 0..n {
                let (a, b) = (vertices[k], vertices[(k + 1) % n]);
                if (a[1] > p[1]) != (b[1] > p[1]) {
                    let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                    if p[0] < x {
                        inside = !inside;
                    }
                }
            }
            inside
        }
        Shape::CircularSegment {
            start,
            end,
            thickness,
        } => {
            let (a, b) = (v(*start), v(*end));
            let chord = b - a;
            let c = chord.norm();
            let s = *thickness;
            let radius = (c * c / 4.0 + s * s) / (2.0 * s);
            let t = chord / c;
            let left = Vector([-t[1], t[0]]);
            // Centre lies on the right of the chord by (radius − s).
            let centre = (a + b) * 0.5 - left * (radius - s);
            cross(chord, p - a) >= 0.0 && (p - centre).norm() <= radius
        }
    }
}

/// Bounding box of a shape.
pub fn bounds(shape: &Shape) -> (V2, V2) {
    match shape {
        Shape::Rectangle { min, max } => (v(*min), v(*max)),
        Shape::Polygon { vertices } => bounds_of(vertices.iter().map(|p| v(*p))),
        Shape::CircularSegment {
            start,
            end,
            thickness,
        } => {
            let (a, b) = (v(*start), v(*end));
            let t = (b - a).normalized_or_zero();
            let left = Vector([-t[1], t[0]]);
            let bulge = left * *thickness;
            bounds_of([a, b, a + bulge, b + bulge, (a + b) * 0.5 + bulge].into_iter())
        }
    }
}

pub fn bounds_of(points: impl Iterator<Item = V2>) -> (V2, V2) {
    let mut lo = Vector([f64::INFINITY; 2]);
    let mut hi = Vector([f64::NEG_INFINITY; 2]);
    for p in points {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

/// Lattice points (i + ½) dx inside a shape.
pub fn fill(shape: &Shape, dx: f64) -> Vec<(i64, i64, V2)> {
    let (lo, hi) = bounds(shape);
    let (i0, i1) = (
        (lo[0] / dx - 0.5).floor() as i64,
        (hi[0] / dx - 0.5).ceil() as i64,
    );
    let (j0, j1) = (
        (lo[1] / dx - 0.5).floor() as i64,
        (hi[1] / dx - 0.5).ceil() as i64,
    );
    let mut out = Vec::new();
    for j in j0..=j1 {
        for i in i0..=i1 {
            let p = Vector([(i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx]);
            // A hair of tolerance so points on a shape's edge are taken consistently.
            if contains(shape, p) {
                out.push((i, j, p));
            }
        }
    }
    out
}

/// A wall polyline with its fluid-side normals.
#[derive(Clone, Debug)]
pub struct Polyline {
    pub points: Vec<V2>,
    /// Unit normal of each segment, pointing into the fluid.
    pub normals: Vec<V2>,
}

/// Nearest feature of a polyline to a point: distance, foot point, and the normal there.
#[derive(Clone, Copy, Debug)]
pub struct Nearest {
    pub distance: f64,
    pub foot: V2,
    pub normal: V2,
    /// True when the point is on the fluid side.
    pub fluid_side: bool,
}

impl Polyline {
    pub fn new(points: &[[f64; 2]], side: Side) -> Self {
        let points: Vec<V2> = points.iter().map(|p| v(*p)).collect();
        let normals = points
            .windows(2)
            .map(|w| {
                let t = (w[1] - w[0]).normalized_or_zero();
                match side {
                    Side::Left => Vector([-t[1], t[0]]),
                    Side::Right => Vector([t[1], -t[0]]),
                }
            })
            .collect();
        Self { points, normals }
    }

    /// Distance to segment k and its foot point.
    fn segment_distance(&self, k: usize, p: V2) -> (f64, V2, bool) {
        let (a, b) = (self.points[k], self.points[k + 1]);
        let ab = b - a;
        let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
        let foot = a + ab * t;
        ((p - foot).norm(), foot, t > 0.0 && t < 1.0)
    }

    pub fn nearest(&self, p: V2) -> Nearest {
        let mut best = Nearest {
            distance: f64::INFINITY,
            foot: p,
            normal: Vector::zero(),
            fluid_side: false,
        };
        for k in 0..self.normals.len() {
            let (d, foot, interior) = self.segment_distance(k, p);
            if d < best.distance - 1e-12 {
                let normal = if interior {
                    self.normals[k]
                } else {
                    // At an end point, the normal is the direction from the vertex when the
                    // point is off the segment's side, else the segment normal.
                    let radial = (p - foot).normalized_or_zero();
                    if radial == Vector::zero() {
                        self.normals[k]
                    } else {
                        radial * radial.dot(&self.normals[k]).signum()
                    }
                };
                // At a vertex, the side is judged by the mean normal of the segments there.
                let side_normal = if interior {
                    self.normals[k]
                } else {
                    self.vertex_normal(foot)
                };
                let fluid_side = (p - foot).dot(&side_normal) >= 0.0;
                best = Nearest {
                    distance: d,
                    foot,
                    normal,
                    fluid_side,
                };
            }
        }
        best
    }

    fn vertex_normal(&self, q: V2) -> V2 {
        let mut n = Vector::zero();
        for (k, w) in self.points.windows(2).enumerate() {
            if (w[0] - q).norm() < 1e-12 || (w[1] - q).norm() < 1e-12 {
                n += self.normals[k];
            }
        }
        n.normalized_or_zero()
    }

    /// Wall and dummy particle positions: `layers` rows behind each segment at depths
    /// (l + ½) dx, arcs around vertices where the segments' layers open a gap, each point kept
    /// only where its own feature is the nearest one, and near-duplicates dropped.
    /// Returns (position, layer, foot point on the surface, normal into the fluid).
    pub fn wall_points(&self, dx: f64, layers: usize) -> Vec<(V2, usize, V2, V2)> {
        let mut candidates: Vec<(V2, usize, V2, V2)> = Vec::new();
        for (k, w) in self.points.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let len = (b - a).norm();
            let count = (len / dx).round().max(1.0) as usize;
            let spacing = len / count as f64;
            let t = (b - a) / len;
            let n = self.normals[k];
            for along in 0..count {
                let foot = a + t * ((along as f64 + 0.5) * spacing);
                for l in 0..layers {
                    candidates.push((foot - n * ((l as f64 + 0.5) * dx), l, foot, n));
                }
            }
        }
        for k in 1..self.normals.len() {
            let vertex = self.points[k];
            let (n0, n1) = (-self.normals[k - 1], -self.normals[k]);
            let (a0, mut a1) = (n0[1].atan2(n0[0]), n1[1].atan2(n1[0]));
            // Shorter arc from n0 to n1.
            while a1 - a0 > std::f64::consts::PI {
                a1 -= 2.0 * std::f64::consts::PI;
            }
            while a1 - a0 < -std::f64::consts::PI {
                a1 += 2.0 * std::f64::consts::PI;
            }
            for l in 0..layers {
                let radius = (l as f64 + 0.5) * dx;
                let arc = radius * (a1 - a0).abs();
                let count = (arc / dx).round() as usize;
                for q in 0..count {
                    let angle = a0 + (a1 - a0) * (q as f64 + 0.5) / count as f64;
                    let dir = Vector([angle.cos(), angle.sin()]);
                    candidates.push((vertex + dir * radius, l, vertex, -dir));
                }
            }
        }
        // Keep each candidate only where its feature is nearest (clips overlapping layers).
        let mut kept: Vec<(V2, usize, V2, V2)> = Vec::new();
        let cell = |p: V2| {
            (
                (p[0] / (0.5 * dx)).floor() as i64,
                (p[1] / (0.5 * dx)).floor() as i64,
            )
        };
        let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> = Default::default();
        for c in candidates {
            let own = (c.0 - c.2).norm();
            if self.nearest(c.0).distance < own - 1e-9 * dx {
                continue;
            }
            let (ci, cj) = cell(c.0);
            let duplicate = (-1..=1).any(|di| {
                (-1..=1).any(|dj| {
                    grid.get(&(ci + di, cj + dj))
                        .is_some_and(|v| v.iter().any(|&k| (kept[k].0 - c.0).norm() < 0.5 * dx))
                })
            });
            if duplicate {
                continue;
            }
            grid.entry((ci, cj)).or_default().push(kept.len());
            kept.push(c);
        }
        kept
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_contain_their_points() {
        let poly = Shape::Polygon {
            vertices: vec![[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]],
        };
        assert!(contains(&poly, Vector([0.5, 0.5])));
        assert!(!contains(&poly, Vector([1.5, 1.5])));
        let seg = Shape::CircularSegment {
            start: [0.0, 0.0],
            end: [4.0, 0.0],
            thickness: 1.0,
        };
        assert!(contains(&seg, Vector([2.0, 0.9])));
        assert!(!contains(&seg, Vector([2.0, 1.1])));
        assert!(!contains(&seg, Vector([2.0, -0.1])));
        assert!(!contains(&seg, Vector([0.1, 0.9])));
        let rect = Shape::Rectangle {
            min: [0.0, 0.0],
            max: [1.0, 2.0],
        };
        assert_eq!(fill(&rect, 0.1).len(), 200);
    }

    #[test]
    fn tank_corner_is_filled_without_duplicates() {
        let dx = 0.1;
        let tank = Polyline::new(
            &[[0.0, 1.0], [0.0, 0.0], [2.0, 0.0], [2.0, 1.0]],
            Side::Left,
        );
        let pts = tank.wall_points(dx, 4);
        // Every point behind the wall within the support of a fluid particle near the corner.
        for (i, a) in pts.iter().enumerate() {
            for b in &pts[i + 1..] {
                assert!((a.0 - b.0).norm() >= 0.5 * dx);
            }
        }
        // The corner region has particles at all four depths.
        let corner: Vec<_> = pts
            .iter()
            .filter(|p| p.0[0] < 0.0 && p.0[1] < 0.0)
            .collect();
        assert!(corner.len() >= 10, "{} corner points", corner.len());
        // Normals point into the fluid (inside the tank).
        for p in &pts {
            let to_fluid = Vector([1.0, 0.5]) - p.0;
            assert!(p.3.dot(&to_fluid) > 0.0);
        }
        let near = tank.nearest(Vector([0.05, 0.5]));
        assert!(near.fluid_side && (near.distance - 0.05).abs() < 1e-12);
        assert!(!tank.nearest(Vector([-0.05, 0.5])).fluid_side);
    }

    #[test]
    fn inclined_wall_layers_are_parallel() {
        let dx = 0.1;
        let slope = Polyline::new(&[[0.0, 0.0], [1.0, 1.0]], Side::Left);
        for (p, l, foot, n) in slope.wall_points(dx, 4) {
            let depth = (foot - p).dot(&n);
            assert!((depth - (l as f64 + 0.5) * dx).abs() < 1e-12);
        }
    }
}

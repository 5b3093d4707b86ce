//! What the probes measure: pure functions of the particle state.

use crate::particles::Kind;
use crate::physics::energy;
use crate::state::State;
use crate::vector::Vector;

/// Free-surface elevation at x: the top of the highest fluid particle within dx/2 of the
/// vertical line (its centre plus dx/2), or `None` where there is no fluid.
pub fn surface_elevation(s: &State<2>, x: f64) -> Option<f64> {
    let p = &s.particles;
    let dx = s.settings.dx;
    (0..p.len())
        .filter(|&i| {
            p.kind[i] == Kind::Fluid
                && s.domain
                    .displacement(&p.position[i], &Vector([x, p.position[i][1]]))[0]
                    .abs()
                    <= 0.5 * dx
        })
        .map(|i| p.position[i][1] + 0.5 * dx)
        .reduce(f64::max)
}

/// Shepard interpolation Σ V_j f_j W / Σ V_j W over the particles `include` accepts.
fn shepard<T: Copy + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>>(
    s: &State<2>,
    point: Vector<2>,
    zero: T,
    include: impl Fn(Kind) -> bool,
    value: impl Fn(usize) -> T,
) -> Option<T> {
    let p = &s.particles;
    let support = s.kernel.support();
    let (mut acc, mut wsum) = (zero, 0.0);
    for i in 0..p.len() {
        if !include(p.kind[i]) {
            continue;
        }
        let r = s.domain.displacement(&point, &p.position[i]).norm();
        if r < support {
            let w = p.volume[i] * s.kernel.w(r);
            acc = acc + value(i) * w;
            wsum += w;
        }
    }
    (wsum > 0.0).then(|| acc * (1.0 / wsum))
}

/// Pressure at a point, interpolated from fluid, wall and dummy particles.
pub fn pressure_at(s: &State<2>, point: Vector<2>) -> Option<f64> {
    shepard(s, point, 0.0, |_| true, |i| s.particles.pressure[i])
}

/// Velocity at a point, interpolated from fluid particles.
pub fn velocity_at(s: &State<2>, point: Vector<2>) -> Option<Vector<2>> {
    shepard(
        s,
        point,
        Vector::zero(),
        |k| k == Kind::Fluid,
        |i| s.particles.velocity[i],
    )
}

fn particles_of(s: &State<2>, phase: u16) -> impl Iterator<Item = usize> + '_ {
    let p = &s.particles;
    (0..p.len()).filter(move |&i| p.kind[i] == Kind::Fluid && p.phase[i] == phase)
}

/// Largest x of the fluid particles of one material.
pub fn front(s: &State<2>, phase: u16) -> Option<f64> {
    particles_of(s, phase)
        .map(|i| s.particles.position[i][0])
        .reduce(f64::max)
}

/// A particle of a connected body has at least this many particles of its material within
/// `CLUSTER_RADIUS` dx: single splash particles and pairs do not count as a crest or a run-up.
pub const CLUSTER_NEIGHBOURS: usize = 5;
pub const CLUSTER_RADIUS: f64 = 2.0;

/// The highest particle of a material with x in [x_start, x_end] that belongs to a connected
/// body (see `CLUSTER_NEIGHBOURS`): (elevation of its top, centre + dx/2; its x).
pub fn highest_connected(s: &State<2>, phase: u16, x_start: f64, x_end: f64) -> Option<(f64, f64)> {
    let p = &s.particles;
    let dx = s.settings.dx;
    // Candidates include a margin so that clusters straddling the range ends are counted whole.
    let margin = CLUSTER_RADIUS * dx;
    let near: Vec<Vector<2>> = particles_of(s, phase)
        .map(|i| p.position[i])
        .filter(|r| r[0] >= x_start - margin && r[0] <= x_end + margin)
        .collect();
    let candidates = (0..near.len()).filter(|&a| near[a][0] >= x_start && near[a][0] <= x_end);
    highest_in_cluster(&near, candidates, dx)
}

/// The highest of the `candidates` (indices into `positions`) that has at least
/// `CLUSTER_NEIGHBOURS` of `positions` within `CLUSTER_RADIUS` dx: (its top, centre + dx/2;
/// its x).
fn highest_in_cluster(
    positions: &[Vector<2>],
    candidates: impl Iterator<Item = usize>,
    dx: f64,
) -> Option<(f64, f64)> {
    let radius2 = (CLUSTER_RADIUS * dx).powi(2);
    let mut order: Vec<usize> = candidates.collect();
    order.sort_by(|&a, &b| positions[b][1].total_cmp(&positions[a][1]));
    order.into_iter().find_map(|a| {
        let count = positions
            .iter()
            .filter(|r| (**r - positions[a]).norm_squared() <= radius2)
            .count()
            - 1;
        (count >= CLUSTER_NEIGHBOURS).then(|| (positions[a][1] + 0.5 * dx, positions[a][0]))
    })
}

/// Particles of one material whose centres lie within this many dx of each other are joined
/// into one body by `main_body`: the same reach as `CLUSTER_RADIUS`, so that a tongue that
/// counts as a cluster is also joined to what it runs out of.
pub const BODY_LINK: f64 = CLUSTER_RADIUS;

/// A particle within this many dx of a slope, measured normal to it, is on the slope: the first
/// two layers of fluid beside its wall particles.
pub const SLOPE_BAND: f64 = 2.0;

/// Marks the particles (indices into `positions`) of the largest body among them, bodies
/// being the sets joined by links of at most `link` (connected components over a cell grid of
/// side `link`; of two bodies of one size, the one holding the lower index).
pub fn main_body(positions: &[Vector<2>], link: f64) -> Vec<bool> {
    let cell = |r: &Vector<2>| ((r[0] / link).floor() as i64, (r[1] / link).floor() as i64);
    let mut cells: std::collections::HashMap<(i64, i64), Vec<u32>> =
        std::collections::HashMap::new();
    for (a, r) in positions.iter().enumerate() {
        cells.entry(cell(r)).or_default().push(a as u32);
    }
    // Union–find with path halving, each root the lowest index of its set; each link is joined
    // once, from its lower end.
    let mut parent: Vec<u32> = (0..positions.len() as u32).collect();
    fn root(parent: &mut [u32], mut a: u32) -> u32 {
        while parent[a as usize] != a {
            parent[a as usize] = parent[parent[a as usize] as usize];
            a = parent[a as usize];
        }
        a
    }
    let link2 = link * link;
    for (a, r) in positions.iter().enumerate() {
        let (cx, cy) = cell(r);
        for (dx, dy) in (-1..=1).flat_map(|x| (-1..=1).map(move |y| (x, y))) {
            for &b in cells.get(&(cx + dx, cy + dy)).into_iter().flatten() {
                if (b as usize) > a && (positions[b as usize] - *r).norm_squared() <= link2 {
                    let (ra, rb) = (root(&mut parent, a as u32), root(&mut parent, b));
                    if ra != rb {
                        parent[ra.max(rb) as usize] = ra.min(rb);
                    }
                }
            }
        }
    }
    let roots: Vec<u32> = (0..positions.len() as u32)
        .map(|a| root(&mut parent, a))
        .collect();
    let mut size = vec![0usize; positions.len()];
    roots.iter().for_each(|&r| size[r as usize] += 1);
    let largest = (0..size.len()).max_by_key(|&r| (size[r], std::cmp::Reverse(r)));
    roots.iter().map(|&r| Some(r as usize) == largest).collect()
}

/// A material's particles and which of them form its main body (`main_body`, links of
/// `BODY_LINK` dx): found once per probe sample and read by every probe of that material that
/// asks for the body.
pub struct Body {
    positions: Vec<Vector<2>>,
    in_body: Vec<bool>,
    dx: f64,
}

impl Body {
    pub fn of(s: &State<2>, phase: u16) -> Self {
        let p = &s.particles;
        let positions: Vec<Vector<2>> = particles_of(s, phase).map(|i| p.position[i]).collect();
        let in_body = main_body(&positions, BODY_LINK * s.settings.dx);
        Self {
            positions,
            in_body,
            dx: s.settings.dx,
        }
    }

    /// As `highest_connected`, but only the main body counts: the crest of the water itself,
    /// not a fragment thrown over it.
    pub fn highest(&self, x_start: f64, x_end: f64) -> Option<(f64, f64)> {
        let r = &self.positions;
        let candidates =
            (0..r.len()).filter(|&a| self.in_body[a] && r[a][0] >= x_start && r[a][0] <= x_end);
        highest_in_cluster(r, candidates, self.dx)
    }

    /// The run-up on a slope from `toe` to `top` (2D, a straight wall): the highest particle
    /// of the main body that lies on the slope (within `SLOPE_BAND` dx of it, between its
    /// ends) and belongs to a cluster (`CLUSTER_NEIGHBOURS`): (elevation of its top, centre +
    /// dx/2; its x). Clumps that have broken away from the water and slide or fly ahead of its
    /// tongue do not count, however many particles they hold (`highest_connected` counts them).
    pub fn runup(&self, toe: Vector<2>, top: Vector<2>) -> Option<(f64, f64)> {
        let length = (top - toe).norm();
        let tangent = (top - toe) * (1.0 / length);
        let on_slope = |r: &Vector<2>| {
            let d = *r - toe;
            let along = d.dot(&tangent);
            (0.0..=length).contains(&along) && (d - tangent * along).norm() <= SLOPE_BAND * self.dx
        };
        let r = &self.positions;
        let candidates = (0..r.len()).filter(|&a| self.in_body[a] && on_slope(&r[a]));
        highest_in_cluster(r, candidates, self.dx)
    }
}

/// Largest gap, in dx, between successive particles along a probe line that still counts as
/// one layer.
pub const LAYER_GAP: f64 = 2.0;

/// Half-width of the band around a probe line whose particles count as on it, in dx. Within
/// dx/2 a lattice at 45° still puts a particle every √2 dx along the line, but a disordered
/// layer leaves gaps of more than `LAYER_GAP` dx in so narrow a band while the layer is whole
/// (the Lituya slide's normal thickness at x = −67 m fell from 82 to 11 m for one sample while
/// its vertical one stayed at 131 m); a band of ±dx holds twice the particles.
pub const LAYER_BAND: f64 = 1.0;

/// Thickness of a material's layer on a slope at `point`: along `normal` (unit, out of the
/// slope) and vertically. Along each line, the particles within `LAYER_BAND` dx of it are taken
/// outward from the slope while no gap exceeds `LAYER_GAP` dx (splash above the layer does not count);
/// the thickness is the last one's distance plus dx/2, or 0 when no particle lies within
/// `LAYER_GAP` dx of the slope.
pub fn layer_thickness(
    s: &State<2>,
    phase: u16,
    point: Vector<2>,
    normal: Vector<2>,
) -> (f64, f64) {
    let p = &s.particles;
    let dx = s.settings.dx;
    let thickness_along = |n: Vector<2>| {
        let mut along: Vec<f64> = particles_of(s, phase)
            .filter_map(|i| {
                let d = p.position[i] - point;
                let a = d.dot(&n);
                ((d - n * a).norm() <= LAYER_BAND * dx && a > 0.0).then_some(a)
            })
            .collect();
        along.sort_by(f64::total_cmp);
        let mut top = 0.0;
        for a in along {
            if a - top > LAYER_GAP * dx {
                break;
            }
            top = a;
        }
        if top > 0.0 { top + 0.5 * dx } else { 0.0 }
    };
    (thickness_along(normal), thickness_along(Vector([0.0, 1.0])))
}

/// How a body of one material moves: its front (largest x) and the mean speed of the particles
/// within 2 dx of it, and its centroid and the speed of its centre of mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyMotion {
    pub front_x: f64,
    pub front_speed: f64,
    pub centroid_x: f64,
    pub centroid_speed: f64,
}

pub fn body_motion(s: &State<2>, phase: u16) -> Option<BodyMotion> {
    let p = &s.particles;
    let front_x = front(s, phase)?;
    let lead = 2.0 * s.settings.dx;
    let (mut lead_speed, mut lead_count) = (0.0, 0usize);
    let (mut mass, mut moment, mut momentum) = (0.0, 0.0, Vector::<2>::zero());
    for i in particles_of(s, phase) {
        let m = p.mass(i);
        mass += m;
        moment += m * p.position[i][0];
        momentum += p.velocity[i] * m;
        if p.position[i][0] >= front_x - lead {
            lead_speed += p.velocity[i].norm();
            lead_count += 1;
        }
    }
    Some(BodyMotion {
        front_x,
        front_speed: lead_speed / lead_count as f64,
        centroid_x: moment / mass,
        centroid_speed: (momentum * (1.0 / mass)).norm(),
    })
}

/// Kinetic energy Σ ½ m |u|² and potential energy −Σ m g·r (zero at the origin) of the fluid
/// particles of `phase`, per unit width in 2D.
pub fn phase_energy(s: &State<2>, phase: u16) -> (f64, f64) {
    let p = &s.particles;
    particles_of(s, phase).fold((0.0, 0.0), |(kinetic, potential), i| {
        (
            kinetic + energy::kinetic_of(p, i, p.velocity[i]),
            potential + energy::potential_of(p, i, p.position[i], s.gravity),
        )
    })
}

//! Helpers shared by the integration tests that set up a particle by hand.

use isph::particles::{Kind, Particles};

/// Index of the fluid particle nearest to (x, y).
pub fn nearest_fluid(p: &Particles<2>, x: f64, y: f64) -> usize {
    (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .min_by(|&a, &b| {
            let d = |i: usize| (p.position[i][0] - x).hypot(p.position[i][1] - y);
            d(a).total_cmp(&d(b))
        })
        .expect("the case has fluid")
}

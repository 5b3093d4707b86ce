//! Gradients of several fields in one pass over the pairs (`gradient::scalar_gradients_at`, as
//! the k-ε shift correction takes ∇k and ∇ε) equal each field's own pass to the bit, and the
//! values a pass shows its visitor (the Taylor limiter's range) are exactly those it summed.

mod common;

use isph::particles::Kind;
use isph::physics::{free_surface, gradient, walls};
use isph::vector::Vector;

#[test]
fn two_fields_in_one_pass_give_each_field_alone_and_visit_what_they_sum() {
    let mut sim = common::still_water("fused_gradients", None, &[]);
    let s = &mut sim.state;
    let p = &mut s.particles;
    let disturbed = common::nearest_fluid(p, 0.2, 0.2);
    p.position[disturbed][0] += 0.37 * 0.02;
    let ws = &mut sim.ws;
    ws.neighbours
        .rebuild(&p.position, &p.kind, &s.kernel)
        .unwrap();
    let pairs = &ws.neighbours.pairs;
    free_surface::flag_dry_walls(p, pairs, s.settings.dx);
    gradient::correction_matrices(p, pairs, true, &mut ws.correction);
    let l = &ws.correction;
    let p = &*p;
    // Two unrelated, non-linear fields; walls have none, as a laminar phase has no k or ε.
    let field = |f: usize, j: usize| {
        let x = p.position[j];
        [(3.0 * x[0]).sin() + x[1] * x[1], (x[0] * x[1]).exp()][f]
    };
    let value = |f: usize| move |j: usize| (p.kind[j] == Kind::Fluid).then(|| field(f, j));
    let value = &value;
    let both = |j: usize| (p.kind[j] == Kind::Fluid).then(|| [field(0, j), field(1, j)]);
    let bits = |g: Vector<2>| g.0.map(f64::to_bits);
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
        let mut visited = Vec::new();
        let fused = gradient::scalar_gradients_at(p, pairs, l, both, i, |v| visited.push(*v));
        for (f, g) in fused.into_iter().enumerate() {
            let alone = gradient::scalar_gradient(p, pairs, l, value(f), i);
            assert_eq!(bits(g), bits(alone), "∇ of field {f} at {i}");
        }
        let summed: Vec<[f64; 2]> = pairs
            .range(i)
            .map(|k| pairs.neighbour[k] as usize)
            .filter(|&j| p.kind[j] == Kind::Fluid && free_surface::fills(p, j))
            .map(|j| [field(0, j), field(1, j)])
            .collect();
        assert_eq!(visited, summed, "values visited at {i}");
    }

    // The velocity gradient visits the velocities each neighbour shows i, filled ones alone.
    let p = &mut s.particles;
    for (j, u) in p.velocity.iter_mut().enumerate() {
        *u = Vector([j as f64 * 1e-3, -(j as f64) * 2e-3]);
    }
    let state = &*s;
    let p = &state.particles;
    let seen = |i: usize, j: usize| walls::velocity_seen_by(state, i, j);
    let mut checked = 0;
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
        let mut visited = Vec::new();
        gradient::vector_gradient_at(p, pairs, l, seen, i, |v| visited.push(*v));
        let expected: Vec<Vector<2>> = pairs
            .range(i)
            .map(|k| pairs.neighbour[k] as usize)
            .filter(|&j| free_surface::fills(p, j))
            .map(|j| seen(i, j))
            .collect();
        assert_eq!(visited, expected, "velocities visited at {i}");
        checked += usize::from(expected.iter().any(|_| true));
    }
    assert!(checked > 100, "{checked} particles with neighbours");
}

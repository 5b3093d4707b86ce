//! Sums that share one pass over the pairs give, to the bit, what their separate passes give, in
//! the bulk, at the surface and around a disturbed particle: ∇·r with the correction matrices
//! L_i (`gradient::position_sums`, as the step takes them), and several fields' gradients
//! (`gradient::scalar_gradients_at`, as the k-ε shift correction takes ∇k and ∇ε), whose
//! visitor (the Taylor limiter's range) sees exactly the values summed.

mod common;

use isph::particles::Kind;
use isph::physics::{free_surface, gradient, walls};
use isph::simulation::Simulation;
use isph::vector::Vector;

/// `common::still_water` with the particle nearest (0.2, 0.2) moved off the lattice, its
/// neighbour list built and the dry walls flagged.
fn disturbed_pool(name: &str) -> Simulation<2> {
    let mut sim = common::still_water(name, None, &[]);
    let s = &mut sim.state;
    let p = &mut s.particles;
    let disturbed = common::nearest_fluid(p, 0.2, 0.2);
    p.position[disturbed][0] += 0.37 * 0.02;
    p.position[disturbed][1] -= 0.21 * 0.02;
    sim.ws
        .neighbours
        .rebuild(&p.position, &p.kind, &s.kernel)
        .unwrap();
    free_surface::flag_dry_walls(p, &sim.ws.neighbours.pairs, s.settings.dx);
    sim
}

#[test]
fn one_pass_gives_the_two_passes_to_the_bit() {
    let mut sim = disturbed_pool("position_sums");
    let p = &mut sim.state.particles;
    let pairs = &sim.ws.neighbours.pairs;
    let n = p.len();
    for enabled in [true, false] {
        let (mut div_apart, mut l_apart) = (vec![0.0; n], Vec::new());
        free_surface::divergence_of_position(p, pairs, &mut div_apart);
        gradient::correction_matrices(p, pairs, enabled, &mut l_apart);
        // Every value must be written by the fused pass.
        p.div_position.fill(f64::NAN);
        let mut l_fused = Vec::new();
        gradient::position_sums(p, pairs, enabled, &mut l_fused);
        let div_fused = &p.div_position;
        for i in 0..n {
            assert_eq!(div_fused[i].to_bits(), div_apart[i].to_bits(), "∇·r of {i}");
            let bits = |l: &isph::vector::Matrix<2>| l.0.map(|row| row.map(f64::to_bits));
            assert_eq!(bits(&l_fused[i]), bits(&l_apart[i]), "L of {i} ({enabled})");
        }
        // The pool has a surface, so the sums are not all the bulk's.
        assert!(div_apart.iter().any(|&d| d < 1.5));
    }
}

#[test]
fn two_fields_in_one_pass_give_each_field_alone_and_visit_what_they_sum() {
    let mut sim = disturbed_pool("fused_gradients");
    let s = &mut sim.state;
    let ws = &mut sim.ws;
    let pairs = &ws.neighbours.pairs;
    let p = &s.particles;
    gradient::correction_matrices(p, pairs, true, &mut ws.correction);
    let l = &ws.correction;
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

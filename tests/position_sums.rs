//! ∇·r and the correction matrices L_i computed in one pass (`gradient::position_sums`, as the
//! step does) are those of their two separate passes, to the bit, in the bulk, at the surface
//! and around a disturbed particle.

mod common;

use isph::physics::{free_surface, gradient};

#[test]
fn one_pass_gives_the_two_passes_to_the_bit() {
    let mut sim = common::still_water("position_sums", None, &[]);
    let s = &mut sim.state;
    let p = &mut s.particles;
    let disturbed = common::nearest_fluid(p, 0.2, 0.2);
    p.position[disturbed][0] += 0.37 * 0.02;
    p.position[disturbed][1] -= 0.21 * 0.02;
    let ws = &mut sim.ws;
    ws.neighbours
        .rebuild(&p.position, &p.kind, &s.kernel)
        .unwrap();
    let pairs = &ws.neighbours.pairs;
    free_surface::flag_dry_walls(p, pairs, s.settings.dx);
    let n = p.len();
    for enabled in [true, false] {
        let (mut div_apart, mut l_apart) = (vec![0.0; n], Vec::new());
        free_surface::divergence_of_position(p, pairs, &mut div_apart);
        gradient::correction_matrices(p, pairs, enabled, &mut l_apart);
        let (mut div_fused, mut l_fused) = (vec![0.0; n], Vec::new());
        gradient::position_sums(p, pairs, enabled, &mut div_fused, &mut l_fused);
        for i in 0..n {
            assert_eq!(div_fused[i].to_bits(), div_apart[i].to_bits(), "∇·r of {i}");
            let bits = |l: &isph::vector::Matrix<2>| l.0.map(|row| row.map(f64::to_bits));
            assert_eq!(bits(&l_fused[i]), bits(&l_apart[i]), "L of {i} ({enabled})");
        }
        // The pool has a surface, so the sums are not all the bulk's.
        assert!(div_apart.iter().any(|&d| d < 1.5));
    }
}

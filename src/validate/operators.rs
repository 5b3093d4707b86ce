//! Operator checks on a square lattice (method-notes §3.0): the library's kernel, neighbour
//! search, ∇·r and gradient correction, against values computed independently for h = 1.3 dx.

use super::Report;
use crate::kernel::Quintic;
use crate::neighbours::{Domain, Neighbours};
use crate::particles::{NewParticle, Particles};
use crate::physics::{free_surface, gradient};
use crate::vector::Vector;
use anyhow::Result;

/// A lattice block of n^D particles at integer positions (dx = 1) with its pair list.
fn lattice<const D: usize>(n: usize) -> (Particles<D>, Neighbours<D>, Quintic<D>) {
    let kernel = Quintic::<D>::new(1.3);
    let mut p = Particles::<D>::default();
    for k in 0..n.pow(D as u32) {
        let mut rem = k;
        let position = Vector::from_fn(|_| {
            let c = rem % n;
            rem /= n;
            c as f64
        });
        p.push(NewParticle::unit_fluid(position));
    }
    let domain = Domain {
        min: Vector::splat(-1.0),
        max: Vector::splat(n as f64),
        periodic: [false; D],
    };
    let mut nb = Neighbours::new(domain, kernel.support()).expect("lattice grid");
    nb.rebuild(&p.position, &p.kind, &kernel)
        .expect("lattice inside its box");
    (p, nb, kernel)
}

fn index<const D: usize>(n: usize, c: [usize; D]) -> usize {
    c.iter().rev().fold(0, |acc, &v| acc * n + v)
}

fn relative(report: &mut Report, name: &str, value: f64, reference: f64) {
    report.below(
        format!("{name} = {value:.5} (ref {reference})"),
        ((value - reference) / reference).abs(),
        1e-3,
    );
}

pub fn run(fast: bool) -> Result<Report> {
    let mut r = Report::new("operators", fast);
    let n = 25;
    let (p, nb, kernel) = lattice::<2>(n);
    let pairs = &nb.pairs;
    let mut div = vec![0.0; p.len()];
    free_surface::divergence_of_position(&p, pairs, &mut div);
    let centre = index(n, [12, 12]);
    let top = |below: usize| index(n, [12, n - 1 - below]);
    let shepard = |i: usize| pairs.range(i).map(|k| pairs.w(k)).sum::<f64>() + kernel.w(0.0);
    relative(&mut r, "sum V W (interior)", shepard(centre), 0.99995);
    relative(&mut r, "sum V W (surface)", shepard(top(0)), 0.7151);
    relative(&mut r, "div r (interior)", div[centre], 2.0012);
    relative(&mut r, "div r (surface row)", div[top(0)], 1.2161);
    relative(&mut r, "div r (1 below)", div[top(1)], 1.7422);
    relative(&mut r, "div r (2 below)", div[top(2)], 1.9867);
    relative(
        &mut r,
        "div r (90 deg corner)",
        div[index(n, [0, n - 1])],
        0.7158,
    );
    // Morris/Shao–Lo Laplacian of f = x² + y² (exact 4), with η = 0 and η² = 0.01 h².
    let laplacian = |eta2: f64| {
        let f = |v: &Vector<2>| v.norm_squared();
        pairs
            .range(centre)
            .map(|k| {
                let j = pairs.neighbour[k] as usize;
                let r2 = pairs.rij(centre, k).norm_squared();
                2.0 * (f(&p.position[centre]) - f(&p.position[j])) * pairs.f(k) * r2 / (r2 + eta2)
            })
            .sum::<f64>()
    };
    relative(
        &mut r,
        "Laplacian of x^2+y^2 (eta = 0)",
        laplacian(0.0),
        4.0024,
    );
    relative(
        &mut r,
        "Laplacian of x^2+y^2 (eta^2 = 0.01 h^2)",
        laplacian(0.01 * 1.69),
        3.9707,
    );
    // Difference-form gradient of p = x, uncorrected and corrected.
    let raw: f64 = pairs
        .range(centre)
        .map(|k| {
            (p.position[pairs.neighbour[k] as usize][0] - p.position[centre][0])
                * pairs.f(k)
                * pairs.rij(centre, k)[0]
        })
        .sum();
    relative(&mut r, "grad x, difference form", raw, 1.0006);
    let mut l = Vec::new();
    gradient::correction_matrices(&p, pairs, true, &mut l);
    let g_top = gradient::scalar_gradient(&p, pairs, &l, |j| Some(p.position[j][0]), top(0));
    relative(&mut r, "grad x, corrected, at the surface", g_top[0], 1.0);
    let grad_c: Vector<2> = pairs.range(top(0)).fold(Vector::zero(), |acc, k| {
        acc + pairs.rij(top(0), k) * pairs.f(k)
    });
    relative(
        &mut r,
        "|grad C| h at the surface",
        grad_c.norm() * 1.3,
        0.5050,
    );
    relative(&mut r, "W(dx)/W(0)", kernel.w(1.0) / kernel.w(0.0), 0.5804);
    r.holds(
        format!("neighbours within 3h = {}", pairs.range(centre).len()),
        pairs.range(centre).len() == 44,
        "= 44",
    );

    let n3 = 15;
    let (p3, nb3, _) = lattice::<3>(n3);
    let mut div3 = vec![0.0; p3.len()];
    free_surface::divergence_of_position(&p3, &nb3.pairs, &mut div3);
    let top3 = |below: usize| index(n3, [7, 7, n3 - 1 - below]);
    relative(
        &mut r,
        "3D div r (interior)",
        div3[index(n3, [7, 7, 7])],
        2.9995,
    );
    relative(&mut r, "3D div r (surface)", div3[top3(0)], 1.9377);
    relative(&mut r, "3D div r (1 below)", div3[top3(1)], 2.7164);
    relative(&mut r, "3D div r (2 below)", div3[top3(2)], 2.9875);
    Ok(r)
}

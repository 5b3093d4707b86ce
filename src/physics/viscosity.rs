//! Intermediate velocity u* = uⁿ + Δt (∇·τ/ρ + g) (paper eq. 6) with a variable viscosity µ̃
//! (rheology and phases), by one of two operators and, for Morris, explicitly or implicitly.
//!
//! - Morris et al. (1997), with the harmonic pair viscosity µ_ij = 2µ̃_iµ̃_j/(µ̃_i + µ̃_j) (Hu &
//!   Adams 2006; exact for layered shear flows):
//!   (∇·τ/ρ)_i = Σ_j V_j 2µ_ij/ρ̃_i · (r_ij·∇_i W_ij)/(r_ij² + η²) · u_ij.
//! - Stress divergence (paper eq. 15): Σ_j m_j (τ_i/ρ̃_i² + τ_j/ρ̃_j²)·∇_i W_ij with τ = µ̃ D;
//!   a no-slip wall particle carries the stress of the fluid particle it faces (zero-gradient).
//!
//! The implicit form (backward Euler in the viscous term, Picard-linearised: µ̃ from uⁿ) solves
//! (I − Δt V) u* = uⁿ + Δt g with the project's BiCGSTAB, one solve per velocity component, so
//! the viscous limit no longer bounds Δt. With `viscous.implicit_above` > 0 only the rows whose
//! explicit viscous number Δt Σ_j c_ij exceeds it are solved for (the stiff slide, not the
//! water around it); the others are stepped explicitly, and the solved rows see their velocities
//! uⁿ as given.

use crate::linalg::{BiCgStab, CsrMatrix, HierarchyAge, Preconditioner, SolveError, SolveReport};
use crate::neighbours::PairList;
use crate::particles::{Kind, Particles};
use crate::physics::{pressure, pressure_gradient, walls};
use crate::state::{State, WallCondition};
use crate::vector::{Matrix, Vector};
use rayon::prelude::*;

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Operator {
    Morris,
    StressDivergence,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Scheme {
    Explicit,
    Implicit,
}

/// Harmonic mean of two viscosities (0 if either is 0).
#[inline]
fn pair_viscosity(a: f64, b: f64) -> f64 {
    if a + b > 0.0 {
        2.0 * a * b / (a + b)
    } else {
        0.0
    }
}

/// One Morris coupling of fluid particle i: u_i' gains −c (u_i − u_other) per unit time, c ≥ 0.
enum Coupling {
    Fluid {
        j: usize,
        c: f64,
    },
    /// A no-slip wall: −c β (u_i − u_wall).
    Wall {
        c: f64,
        wall_velocity_index: u16,
    },
}

/// The Morris couplings of fluid particle i, handed to `visit`.
fn morris_couplings<const D: usize>(
    s: &State<D>,
    pairs: &PairList<D>,
    i: usize,
    mut visit: impl FnMut(Coupling),
) {
    let p: &Particles<D> = &s.particles;
    let eta2 = s.eta2();
    let (mu_i, rho_i) = (p.viscosity[i], p.smoothed_density[i]);
    for k in pairs.range(i) {
        let j = pairs.neighbour[k] as usize;
        let r2 = pairs.rij(i, k).norm_squared();
        // −(r·∇W)/(r² + η²) ≥ 0
        let shape = -pairs.f(k) * r2 / (r2 + eta2);
        match p.kind[j] {
            Kind::Fluid => {
                let c = p.volume[j] * 2.0 * pair_viscosity(mu_i, p.viscosity[j]) / rho_i * shape;
                visit(Coupling::Fluid { j, c });
            }
            Kind::Wall | Kind::Dummy => {
                // Free-slip: no shear; log-law: the wall function's shear (`wall_shear`).
                if walls::condition_for(s, i, j) != WallCondition::NoSlip {
                    continue;
                }
                let beta = walls::no_slip_factor(p, j, pairs.rij(i, k));
                let c = p.volume[j] * 2.0 * mu_i / rho_i * shape * beta;
                visit(Coupling::Wall {
                    c,
                    wall_velocity_index: p.wall_body[j],
                });
            }
        }
    }
}

/// Δt Σ_j c_ij of fluid particle i: at most 1, its explicit step is a weighted mean of the old
/// velocities around it, and so stable.
fn explicit_viscous_number<const D: usize>(
    s: &State<D>,
    pairs: &PairList<D>,
    i: usize,
    dt: f64,
) -> f64 {
    let mut sum = 0.0;
    morris_couplings(s, pairs, i, |c| match c {
        Coupling::Fluid { c, .. } | Coupling::Wall { c, .. } => sum += c,
    });
    dt * sum
}

fn morris_acceleration<const D: usize>(s: &State<D>, pairs: &PairList<D>, i: usize) -> Vector<D> {
    let p = &s.particles;
    let mut a = Vector::zero();
    morris_couplings(s, pairs, i, |c| match c {
        Coupling::Fluid { j, c } => a -= (p.velocity[i] - p.velocity[j]) * c,
        Coupling::Wall {
            c,
            wall_velocity_index,
        } => a -= (p.velocity[i] - s.wall_velocity(wall_velocity_index)) * c,
    });
    a
}

/// Eq. 15 at fluid particle i, with `tensor` = D of every particle.
fn stress_divergence<const D: usize>(
    s: &State<D>,
    pairs: &PairList<D>,
    tensor: &[Matrix<D>],
    i: usize,
) -> Vector<D> {
    let p = &s.particles;
    let rho_i = p.smoothed_density[i];
    let tau_i = tensor[i].scale(p.viscosity[i] / (rho_i * rho_i));
    let mut a = Vector::zero();
    for k in pairs.range(i) {
        let j = pairs.neighbour[k] as usize;
        let tau_j = match p.kind[j] {
            Kind::Fluid => {
                let rho_j = p.smoothed_density[j];
                tensor[j].scale(p.viscosity[j] / (rho_j * rho_j))
            }
            _ if walls::condition_for(s, i, j) != WallCondition::NoSlip => continue,
            _ => tau_i,
        };
        let mass = p.volume[j]
            * if p.kind[j] == Kind::Fluid {
                p.smoothed_density[j]
            } else {
                rho_i
            };
        a += tau_i.add(&tau_j).mul_vec(&(pairs.rij(i, k) * pairs.f(k))) * mass;
    }
    a
}

/// Scratch of the implicit solve, kept between steps.
#[derive(Debug, Default)]
pub struct ImplicitSolve<const D: usize> {
    /// The particle of each row: fluid particles only (the walls' velocities are given), and with
    /// `viscous.implicit_above` only those above it.
    particle_of_row: Vec<u32>,
    /// The row of each particle (`pressure::NO_ROW` for walls, dummies and explicit rows).
    row_of: Vec<u32>,
    /// Fluid particles stepped explicitly (`viscous.implicit_above`).
    explicit: Vec<bool>,
    matrix: CsrMatrix,
    /// Δt ∇pⁿ/ρ of every particle.
    pressure_force: Vec<Vector<D>>,
    rhs: Vec<Vector<D>>,
    /// One solve per velocity component.
    components: Vec<ComponentSolve>,
    /// One solver per component (Jacobi, side by side), or the first for all (multigrid).
    solvers: Vec<BiCgStab>,
    /// The history of the multigrid hierarchy the first solver holds.
    hierarchy: HierarchyAge,
}

/// The right-hand side and solution of one velocity component.
#[derive(Debug, Default)]
struct ComponentSolve {
    b: Vec<f64>,
    x: Vec<f64>,
}

/// What the viscous stage did.
#[derive(Clone, Copy, Debug, Default)]
pub struct ViscousStats {
    /// BiCGSTAB iterations summed over the components (0 when explicit).
    pub iterations: usize,
    /// Rows of the implicit solve (0 when explicit).
    pub rows: usize,
}

/// What the viscous stage reads besides the state, all at r*.
pub struct Inputs<'a, const D: usize> {
    pub pairs: &'a PairList<D>,
    pub correction: &'a [Matrix<D>],
    /// D of every particle (for the stress-divergence operator).
    pub strain_tensor: &'a [Matrix<D>],
    /// Wall-function shear acceleration of every particle (empty: none; see `turbulence`).
    pub wall_shear: &'a [Vector<D>],
    /// The PPE builds a new multigrid hierarchy this step: so does the viscous solve, so that
    /// both are built anew at every step where a checkpoint can be written (exact restarts).
    pub ppe_rebuilds_hierarchy: bool,
}

impl<const D: usize> Inputs<'_, D> {
    fn wall_shear(&self, i: usize) -> Vector<D> {
        self.wall_shear.get(i).copied().unwrap_or_else(Vector::zero)
    }
}

/// Writes u* for every particle: fluid from eq. (6), walls their prescribed velocity.
pub fn predict<const D: usize>(
    s: &State<D>,
    inputs: &Inputs<D>,
    dt: f64,
    u_star: &mut Vec<Vector<D>>,
    implicit: &mut ImplicitSolve<D>,
) -> Result<ViscousStats, SolveError> {
    let st = &s.settings;
    if st.viscous_scheme == Scheme::Implicit {
        return predict_implicit(s, inputs, dt, u_star, implicit);
    }
    let p = &s.particles;
    u_star.resize(p.len(), Vector::zero());
    u_star
        .par_iter_mut()
        .enumerate()
        .with_min_len(256)
        .for_each(|(i, u)| {
            *u = if p.kind[i] == Kind::Fluid {
                explicit_velocity(s, inputs, i, dt)
            } else {
                p.velocity[i]
            };
        });
    Ok(ViscousStats::default())
}

/// uⁿ + Δt (∇·τ/ρ + wall shear + g) of fluid particle i.
fn explicit_velocity<const D: usize>(
    s: &State<D>,
    inputs: &Inputs<D>,
    i: usize,
    dt: f64,
) -> Vector<D> {
    let pairs = inputs.pairs;
    let a = match s.settings.viscous_operator {
        Operator::Morris => morris_acceleration(s, pairs, i),
        Operator::StressDivergence => stress_divergence(s, pairs, inputs.strain_tensor, i),
    };
    s.particles.velocity[i] + (a + inputs.wall_shear(i) + s.gravity) * dt
}

/// The implicit solve sees the last pressure gradient as a force, and it is added back after:
/// u* = (I − Δt V)⁻¹(uⁿ + Δt(g − ∇pⁿ/ρ)) + Δt ∇pⁿ/ρ. The projection then only corrects the
/// pressure increment, so the part of gravity the pressure cannot hold (the corners of a standing
/// block) is resisted by the viscosity within the step instead of passing through the projection
/// as an inviscid kick (an incremental pressure correction, van Kan 1986).
fn predict_implicit<const D: usize>(
    s: &State<D>,
    inputs: &Inputs<D>,
    dt: f64,
    u_star: &mut Vec<Vector<D>>,
    w: &mut ImplicitSolve<D>,
) -> Result<ViscousStats, SolveError> {
    let (p, pairs, correction) = (&s.particles, inputs.pairs, inputs.correction);
    let n = p.len();
    let above = s.settings.viscous_implicit_above;
    w.explicit.clear();
    w.explicit
        .par_extend((0..n).into_par_iter().with_min_len(256).map(|i| {
            above > 0.0
                && p.kind[i] == Kind::Fluid
                && explicit_viscous_number(s, pairs, i, dt) <= above
        }));
    let explicit = &w.explicit;
    w.pressure_force.clear();
    w.pressure_force.par_extend((0..n).into_par_iter().map(|i| {
        if p.kind[i] == Kind::Fluid && !explicit[i] {
            let forms = (s.settings.interface_density, s.settings.gradient_reference);
            pressure_gradient::pressure_gradient(p, pairs, correction, forms, i) * dt
        } else {
            Vector::zero()
        }
    }));
    w.particle_of_row.clear();
    w.particle_of_row.extend(
        (0..n as u32).filter(|&i| p.kind[i as usize] == Kind::Fluid && !explicit[i as usize]),
    );
    w.row_of.clear();
    w.row_of.resize(n, pressure::NO_ROW);
    for (r, &i) in w.particle_of_row.iter().enumerate() {
        w.row_of[i as usize] = r as u32;
    }
    let (pressure_force, particle_of_row, row_of) =
        (&w.pressure_force, &w.particle_of_row, &w.row_of);
    w.matrix
        .assemble(particle_of_row.len(), &mut w.rhs, |r, entries| {
            let i = particle_of_row[r] as usize;
            let mut diag = 1.0;
            let mut rhs =
                p.velocity[i] + (s.gravity + inputs.wall_shear(i)) * dt - pressure_force[i];
            morris_couplings(s, pairs, i, |c| match c {
                // A neighbour stepped explicitly: its uⁿ is given, like a wall's velocity.
                Coupling::Fluid { j, c } if row_of[j] == pressure::NO_ROW => {
                    diag += dt * c;
                    rhs += p.velocity[j] * (dt * c);
                }
                Coupling::Fluid { j, c } => {
                    diag += dt * c;
                    entries.push((row_of[j], -dt * c));
                }
                Coupling::Wall {
                    c,
                    wall_velocity_index,
                } => {
                    diag += dt * c;
                    rhs += s.wall_velocity(wall_velocity_index) * (dt * c);
                }
            });
            entries.push((r as u32, diag));
            rhs
        });
    // Walls and dummies keep their prescribed velocity; the explicit rows take their step.
    u_star.clone_from(&p.velocity);
    u_star
        .par_iter_mut()
        .enumerate()
        .with_min_len(256)
        .filter(|(i, _)| explicit[*i])
        .for_each(|(i, u)| *u = explicit_velocity(s, inputs, i, dt));
    if w.particle_of_row.is_empty() {
        return Ok(ViscousStats::default());
    }
    w.components.resize_with(D, ComponentSolve::default);
    w.solvers.resize_with(D, BiCgStab::default);
    let (matrix, rhs) = (&w.matrix, &w.rhs);
    let settings = &s.settings;
    let solve = |c: usize, component: &mut ComponentSolve, solver: &mut BiCgStab| {
        component.b.clear();
        component.b.extend(rhs.iter().map(|v| v[c]));
        // Start from the inviscid update (the right-hand side): it already holds gravity
        // and the pressure force; 12 % fewer iterations in the Lituya case than from uⁿ.
        component.x.clear();
        component.x.extend_from_slice(&component.b);
        solver.solve(
            matrix,
            &component.b,
            &mut component.x,
            settings.viscous_tolerance,
            settings.viscous_max_iterations,
        )
    };
    let side_by_side = |components: &mut Vec<ComponentSolve>, solvers: &mut Vec<BiCgStab>| {
        // Each component on its own thread where the pool has two, instead of each splitting
        // its short passes.
        components
            .par_iter_mut()
            .zip(solvers.par_iter_mut())
            .enumerate()
            .map(|(c, (component, solver))| solve(c, component, solver))
            .collect::<Result<Vec<SolveReport>, SolveError>>()
    };
    let reports = match settings.viscous_preconditioner {
        Preconditioner::Amg => {
            // One multigrid hierarchy serves every component (one matrix) and, like the PPE's,
            // up to `solver.multigrid_reuse` steps: the components are solved one after the
            // other by one solver, which keeps its hierarchy between them.
            let solver = &mut w.solvers[0];
            solver.preconditioner = Preconditioner::Amg;
            let components = &mut w.components;
            let keep = !inputs.ppe_rebuilds_hierarchy
                && w.hierarchy
                    .may_serve(&w.particle_of_row, settings.multigrid_reuse);
            let mut solve_all = |keep: bool| -> Result<Vec<SolveReport>, SolveError> {
                (0..D)
                    .map(|c| {
                        solver.reuse_hierarchy = keep || c > 0;
                        solve(c, &mut components[c], solver)
                    })
                    .collect()
            };
            let (reports, kept) = match solve_all(keep) {
                // A kept hierarchy that no longer carries the solve: once more with a new one.
                Err(_) if keep => (solve_all(false)?, false),
                result => (result?, keep),
            };
            let total = reports.iter().map(|r| r.iterations).sum();
            w.hierarchy.record(&w.particle_of_row, kept, total);
            reports
        }
        Preconditioner::Lu => {
            // One factorisation serves every component (one matrix), the components then
            // solved side by side. A new one every step: the slide's matrix changes too much
            // for a step's factors to carry the next.
            let (first, others) = w.solvers.split_first_mut().expect("D ≥ 1 solvers");
            others.iter_mut().for_each(|solver| solver.adopt_lu(None));
            let lu = first.factor_lu(matrix);
            others
                .iter_mut()
                .for_each(|solver| solver.adopt_lu(lu.clone()));
            side_by_side(&mut w.components, &mut w.solvers)?
        }
        Preconditioner::Jacobi => {
            for solver in &mut w.solvers {
                solver.preconditioner = Preconditioner::Jacobi;
            }
            side_by_side(&mut w.components, &mut w.solvers)?
        }
    };
    let iterations = reports.iter().map(|r| r.iterations).sum();
    for (c, component) in w.components.iter().enumerate() {
        for (&i, &x) in w.particle_of_row.iter().zip(&component.x) {
            let i = i as usize;
            u_star[i][c] = x + w.pressure_force[i][c];
        }
    }
    Ok(ViscousStats {
        iterations,
        rows: w.particle_of_row.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::Simulation;

    const STILL_WATER: &str = r#"
name = "still_box"
[particles]
dx = 0.01
[time]
end = 1.0
[physics]
gravity = [0.0, 0.0]
[domain]
min = [-0.1, -0.1]
max = [0.3, 0.3]
[materials.water]
density = 1000.0
viscosity = 1.0e-3
[[fluid]]
material = "water"
shape = "rectangle"
min = [0.0, 0.0]
max = [0.2, 0.2]
[[wall]]
name = "box"
points = [[0.0, 0.2], [0.0, 0.0], [0.2, 0.0], [0.2, 0.2]]
fluid_side = "left"
"#;

    /// `viscous.implicit_above = 0.4` is documented as the explicit scheme's own limit: at
    /// Δt = 0.125 h²/ν an interior lattice particle's explicit viscous number is about 0.4.
    #[test]
    fn the_explicit_time_step_limit_is_a_viscous_number_of_about_0_4_on_the_lattice() {
        let case = crate::case::parse(STILL_WATER, "still_box", &[]).expect("case parses");
        let mut sim = Simulation::from_case(&case).expect("case builds");
        sim.step(f64::INFINITY).expect("step");
        let (s, pairs) = (&sim.state, &sim.ws.neighbours.pairs);
        let p = &s.particles;
        let centre = (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .min_by(|&a, &b| {
                let d = |i: usize| (p.position[i][0] - 0.1).hypot(p.position[i][1] - 0.1);
                d(a).total_cmp(&d(b))
            })
            .expect("a fluid particle");
        let nu = p.viscosity[centre] / p.smoothed_density[centre];
        let dt = 0.125 * s.h() * s.h() / nu;
        let number = explicit_viscous_number(s, pairs, centre, dt);
        assert!((number - 0.40).abs() < 0.02, "{number}");
    }
}

//! Projection: the pressure Poisson equation (paper eqs. 7–8) with the Shao & Lo (2003)
//! Laplacian, solved by BiCGSTAB, then the velocity correction uⁿ⁺¹ = u* − Δt ∇p/ρ (eq. 9).
//!
//! Unknowns are the fluid particles and the wall-layer particles. Free-surface particles are
//! Dirichlet rows (p = 0). Dummy particles are not unknowns: wherever one appears, its pressure
//! is its wall particle's plus the Neumann condition ∂p/∂n = ρ(ũ* − u_wall)·n/Δt continued
//! through the wall, which is the hydrostatic pressure at rest. A wall particle's pressure is
//! extrapolated from the fluid beside it (Adami et al. 2012 style), so it never carries
//! pressure along the wall away from the fluid that causes it.

use crate::linalg::{BiCgStab, CsrMatrix, HierarchyAge, Preconditioner, SolveError, SolveReport};
use crate::neighbours::PairList;
use crate::particles::{Kind, Particles};
use crate::physics::free_surface::fills;
use crate::physics::gradient::corrected_grad;
use crate::physics::interface::{self, InterfaceDensity};
use crate::physics::pressure_gradient::{correct_velocity, pair_density};
use crate::physics::walls;
use crate::state::State;
use crate::vector::{Matrix, Vector};
use rayon::prelude::*;

/// The row index of a particle that has no row of its own (here dummies; in the implicit viscous
/// solve walls too).
pub(crate) const NO_ROW: u32 = u32::MAX;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum RowKind {
    /// Interior fluid: Laplacian = ∇·u*/Δt.
    Fluid,
    /// Wall layer: extrapolated from the fluid beside it (see `wall_row`).
    Wall,
    /// p = 0: free-surface fluid, or wall particles with no fluid near them.
    Dirichlet,
}

/// The PPE system and its work arrays, kept between steps.
#[derive(Default, Debug)]
pub struct Ppe<const D: usize> {
    pub matrix: CsrMatrix,
    pub rhs: Vec<f64>,
    pub solution: Vec<f64>,
    row_of: Vec<u32>,
    particle_of_row: Vec<u32>,
    row_kind: Vec<RowKind>,
    /// Pressure gradient continued into the wall at each wall particle (see
    /// `walls::dummy_pressure_offset`).
    wall_gradient: Vec<Vector<D>>,
    /// What each row's build returns: its right-hand side and ∇·u* of its particle (0 on the
    /// wall and Dirichlet rows), summed while the row's pairs are read anyway, which saves a
    /// pass over the pairs of its own.
    row_outputs: Vec<[f64; 2]>,
    /// ∇·uⁿ⁺¹ after the correction at each particle, for `PpeStats::strain_after`.
    divergence_after: Vec<f64>,
    /// Wall particles with a fluid neighbour (kept to reuse its allocation).
    has_fluid: Vec<bool>,
    /// The Laplacian rows' diagonals (`scale_algebraic_rows`, kept to reuse its allocation).
    diagonals: Vec<f64>,
    solver: BiCgStab,
    hierarchy: HierarchyAge,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PpeStats {
    pub iterations: usize,
    pub relative_residual: f64,
    pub unknowns: usize,
    /// True when no Dirichlet row existed (closed or periodic flow; see
    /// `regularise_pure_neumann`).
    pub pure_neumann: bool,
    /// Wall-clock seconds of the BiCGSTAB solve (its preconditioner's setup included); the rest
    /// of `project` is assembly and velocity correction.
    pub solve_seconds: f64,
    /// Mean |∇·u*| Δt and |∇·uⁿ⁺¹| Δt over the PPE's fluid rows, with the same discrete
    /// divergence: the volume strain per step before and after the projection (the second is 0
    /// for an exact projection).
    pub strain_before: f64,
    pub strain_after: f64,
}

/// Kernel volume fraction V_i W(0) + Σ_j V_j W_ij over filled neighbours: 1 on an undisturbed
/// lattice, above 1 where particles are compressed.
pub fn volume_fraction<const D: usize>(
    p: &Particles<D>,
    pairs: &PairList<D>,
    i: usize,
    w0: f64,
) -> f64 {
    p.volume[i] * w0
        + pairs
            .range(i)
            .filter(|&k| fills(p, pairs.neighbour[k] as usize))
            .map(|k| p.volume[pairs.neighbour[k] as usize] * pairs.w(k))
            .sum::<f64>()
}

/// The kernel volume fraction of a particle inside an undisturbed square lattice of spacing dx
/// (0.99995 for h = 1.3 dx in 2D): the rest state the density-invariant source aims for.
pub fn lattice_volume_fraction<const D: usize>(kernel: &crate::kernel::Quintic<D>, dx: f64) -> f64 {
    let reach = (kernel.support() / dx).ceil() as i64;
    let side = (2 * reach + 1) as usize;
    (0..side.pow(D as u32))
        .map(|k| {
            let mut rem = k;
            let r2: f64 = (0..D)
                .map(|_| {
                    let c = (rem % side) as i64 - reach;
                    rem /= side;
                    (c as f64 * dx).powi(2)
                })
                .sum();
            dx.powi(D as i32) * kernel.w(r2.sqrt())
        })
        .sum()
}

/// Mean kernel volume fraction of interior fluid particles (∇·r above the shifting band): 1 on
/// an undisturbed lattice, so its drift measures compression or expansion.
pub fn mean_interior_volume_fraction<const D: usize>(s: &State<D>, pairs: &PairList<D>) -> f64 {
    let p = &s.particles;
    let (w0, limit) = (
        s.kernel.w(0.0),
        s.settings.free_surface_threshold + s.settings.shifting_band,
    );
    let (sum, count) = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid && !p.free_surface[i] && p.div_position[i] > limit)
        .fold((0.0, 0usize), |(sum, n), i| {
            (sum + volume_fraction(p, pairs, i, w0), n + 1)
        });
    if count > 0 { sum / count as f64 } else { 1.0 }
}

/// Relative size of the diagonal shift that makes a pure Neumann PPE solvable.
pub const NEUMANN_REGULARISATION: f64 = 1e-6;

/// A PPE with no Dirichlet row is singular (constants are in its null space) and, with a
/// non-symmetric operator, its source is not exactly compatible. Pinning one particle would
/// put that incompatibility into a pressure spike there, which grows step after step. Instead
/// the mean source of the Laplacian rows is removed and a tiny shift ε = 1e-6 × mean diagonal
/// is added to their diagonals: the remaining incompatibility goes into the pressure level,
/// which the difference-form gradient does not see.
fn regularise_pure_neumann(row_kind: &[RowKind], matrix: &mut CsrMatrix, rhs: &mut [f64]) {
    let diagonal = matrix.diagonal();
    let fluid: Vec<usize> = (0..row_kind.len())
        .filter(|&r| row_kind[r] == RowKind::Fluid)
        .collect();
    if fluid.is_empty() {
        return;
    }
    let mean_source = fluid.iter().map(|&r| rhs[r]).sum::<f64>() / fluid.len() as f64;
    let mean_diagonal = fluid.iter().map(|&r| diagonal[r]).sum::<f64>() / fluid.len() as f64;
    let shift = NEUMANN_REGULARISATION * mean_diagonal;
    for &r in &fluid {
        rhs[r] -= mean_source;
        matrix.add_to_diagonal(r, shift);
    }
}

/// Multiplies the wall and Dirichlet rows, whose entries are pure numbers (1 and the
/// extrapolation weights), by the mean diagonal of the Laplacian rows, whose entries scale like
/// 1/(ρh²). The solution is the same, but unscaled the two kinds of rows differ by 1/(ρh²):
/// about 7 in the 1:675 Lituya experiment and 2 × 10⁻⁵ at its field scale, where the multigrid
/// then judged every wall coupling weak and the PPE took 90 iterations a step instead of 8.
fn scale_algebraic_rows(
    row_kind: &[RowKind],
    matrix: &mut CsrMatrix,
    rhs: &mut [f64],
    diagonals: &mut Vec<f64>,
) {
    // The diagonals are looked up in parallel (a search of every row) and summed in row order.
    diagonals.clear();
    diagonals.par_extend(
        (0..row_kind.len())
            .into_par_iter()
            .with_min_len(1024)
            .filter(|&r| row_kind[r] == RowKind::Fluid)
            .map(|r| {
                let mut row = matrix.row_start[r] as usize..matrix.row_start[r + 1] as usize;
                row.find(|&k| matrix.col[k] as usize == r)
                    .map_or(0.0, |k| f64::from(matrix.val[k]))
            }),
    );
    let sum = diagonals.iter().fold(0.0, |s, d| s + d);
    if diagonals.is_empty() || sum.is_nan() || sum <= 0.0 {
        return;
    }
    let scale = sum / diagonals.len() as f64;
    for (r, kind) in row_kind.iter().enumerate() {
        if *kind != RowKind::Fluid {
            matrix.scale_row(r, scale);
            rhs[r] *= scale;
        }
    }
}

/// α = ½(1 − cos(π(∇·r − threshold)/band)) inside the band above the threshold, 1 beyond it.
fn surface_ramp(div_position: f64, threshold: f64, band: f64) -> f64 {
    if band <= 0.0 || div_position >= threshold + band {
        1.0
    } else {
        let x = ((div_position - threshold) / band).clamp(0.0, 1.0);
        0.5 * (1.0 - (std::f64::consts::PI * x).cos())
    }
}

/// Row of wall particle w: p_w − Σ_f ω_f p_f = ∇p_w·Σ_f ω_f (ρ_fw/ρ̃_w)(r_w − r_f), with Shepard weights
/// ω_f over fluid neighbours and the wall's pressure gradient ρ̃(g_t + a_n n). Exact for the
/// hydrostatic field, including at a waterline and in corners.
#[allow(clippy::too_many_arguments)]
fn wall_row<const D: usize>(
    p: &Particles<D>,
    pairs: &PairList<D>,
    mode: InterfaceDensity,
    w: usize,
    r: usize,
    row_of: &[u32],
    wall_gradient: &[Vector<D>],
    entries: &mut Vec<(u32, f64)>,
) -> f64 {
    let total: f64 = pairs
        .range(w)
        .filter(|&k| p.kind[pairs.neighbour[k] as usize] == Kind::Fluid)
        .map(|k| p.volume[pairs.neighbour[k] as usize] * pairs.w(k))
        .sum();
    entries.push((r as u32, 1.0));
    // Each fluid neighbour continues its pressure to the wall with the density of the path
    // between them: the wall gradient ρ̃_w(g_t + a_n n) is scaled by that over ρ̃_w, which keeps
    // a wall beside a density interface hydrostatic on both sides.
    let rho_wall: f64 = pairs
        .range(w)
        .filter(|&k| p.kind[pairs.neighbour[k] as usize] == Kind::Fluid)
        .map(|k| {
            let f = pairs.neighbour[k] as usize;
            p.volume[f] * pairs.w(k) * p.smoothed_density[f]
        })
        .sum::<f64>()
        / total;
    let mut offset = Vector::<D>::zero();
    for k in pairs.range(w) {
        let f = pairs.neighbour[k] as usize;
        if p.kind[f] == Kind::Fluid {
            let weight = p.volume[f] * pairs.w(k) / total;
            entries.push((row_of[f], -weight));
            let path = match mode {
                // Density at the midpoint of the path from f to the wall, from f's ρ̃ and ∇ρ̃.
                InterfaceDensity::Smoothed => {
                    p.smoothed_density[f] + 0.5 * p.density_gradient[f].dot(&pairs.rij(w, k))
                }
                InterfaceDensity::Sharp => interface::sharp_path_density(p, f, w),
            };
            offset += pairs.rij(w, k) * (weight * path / rho_wall);
        }
    }
    wall_gradient[w].dot(&offset)
}

/// −2V_j (r_ij·∇W)/(r_ij²+η²) ≥ 0: the Shao & Lo (2003) Laplacian coefficient (eq. 8) times
/// the pair density ρ_ij, sign flipped so that the matrix has a positive diagonal. Divided by
/// ρ_ij (`pair_density`) it is the paper's m_j 8/(ρ_i+ρ_j)² for one phase; across phases the
/// pair density matches the pressure gradient's.
#[inline(always)]
fn density_free_laplacian<const D: usize>(
    p: &Particles<D>,
    pairs: &PairList<D>,
    i: usize,
    j: usize,
    k: usize,
    eta2: f64,
) -> f64 {
    let r2 = pairs.rij(i, k).norm_squared();
    -p.volume[j] * 2.0 * pairs.f(k) * r2 / (r2 + eta2)
}

/// A velocity field whose divergence the projection takes, with the velocity of each wall body
/// that goes with it.
#[derive(Clone, Copy)]
struct Flow<'a, const D: usize> {
    velocity: &'a [Vector<D>],
    wall_velocity: &'a (dyn Fn(u16) -> Vector<D> + Sync),
}

/// ∇·u of particle i for each of `flows`, over fluid neighbours, plus the approach of the fluid
/// toward walls: a wall neighbour j contributes V_j ((u_wall − uⁿ_i)·n_j)(n_j·L_i∇W_ij) where
/// particle i moves into the wall, so the pressure stops it. The rest of the wall condition
/// (body force, viscous acceleration) enters through the Neumann continuation into the dummies;
/// a particle leaving a wall is not pulled back (it separates as a free surface would). Several
/// flows share one pass over the pairs and their corrected gradients; each sum runs in pair
/// order, as it would alone.
#[inline(always)]
fn divergence_at<const D: usize, const K: usize>(
    p: &Particles<D>,
    pairs: &PairList<D>,
    l: &[Matrix<D>],
    flows: &[Flow<'_, D>; K],
    i: usize,
) -> [f64; K] {
    let mut d = [0.0; K];
    if p.kind[i] != Kind::Fluid {
        return d;
    }
    for k in pairs.range(i) {
        let j = pairs.neighbour[k] as usize;
        let g = corrected_grad(&l[i], pairs, i, k);
        if p.kind[j] == Kind::Fluid {
            for (d, flow) in d.iter_mut().zip(flows) {
                *d += p.volume[j] * (flow.velocity[j] - flow.velocity[i]).dot(&g);
            }
        } else if fills(p, j) {
            let n = p.wall_normal[j];
            for (d, flow) in d.iter_mut().zip(flows) {
                let approach = ((flow.wall_velocity)(p.wall_body[j]) - p.velocity[i]).dot(&n);
                *d += p.volume[j] * approach * n.dot(&g);
            }
        }
    }
    d
}

/// ∇·u of every particle (0 except at fluid particles), `divergence_at`.
fn divergence<const D: usize>(
    p: &Particles<D>,
    pairs: &PairList<D>,
    l: &[Matrix<D>],
    flow: Flow<'_, D>,
    out: &mut Vec<f64>,
) {
    out.resize(p.len(), 0.0);
    out.par_iter_mut()
        .enumerate()
        .for_each(|(i, d)| [*d] = divergence_at(p, pairs, l, &[flow], i));
}

/// ρ̃ (g_t + a_n n) at wall particles, with a_n = (ũ* − ũⁿ)·n/Δt the normal acceleration of the
/// fluid next to the wall (Shepard averages over fluid neighbours); `has_fluid` marks wall particles with any fluid neighbour.
fn wall_pressure_gradient<const D: usize>(
    p: &Particles<D>,
    pairs: &PairList<D>,
    u: &[Vector<D>],
    gravity: Vector<D>,
    dt: f64,
    out: &mut Vec<Vector<D>>,
    has_fluid: &mut Vec<bool>,
) {
    out.resize(p.len(), Vector::zero());
    has_fluid.resize(p.len(), false);
    out.par_iter_mut()
        .zip(has_fluid.par_iter_mut())
        .enumerate()
        .for_each(|(i, (g, any))| {
            *g = Vector::zero();
            *any = false;
            if p.kind[i] != Kind::Wall {
                return;
            }
            let (mut wsum, mut rho, mut vel) = (0.0, 0.0, Vector::<D>::zero());
            for k in pairs.range(i) {
                let j = pairs.neighbour[k] as usize;
                if p.kind[j] == Kind::Fluid {
                    let w = p.volume[j] * pairs.w(k);
                    wsum += w;
                    rho += w * p.smoothed_density[j];
                    vel += (u[j] - p.velocity[j]) * w;
                }
            }
            if wsum > 0.0 {
                *any = true;
                let n = p.wall_normal[i];
                let normal_acceleration = (vel / wsum).dot(&n) / dt;
                let tangential_force = gravity - n * gravity.dot(&n);
                *g = (tangential_force + n * normal_acceleration) * (rho / wsum);
            }
        });
}

impl<const D: usize> Ppe<D> {
    /// Solves for pⁿ⁺¹ (written into `s.particles.pressure`, warm-started from it) and
    /// corrects the velocity of fluid particles to uⁿ⁺¹ = u* − Δt ∇p/ρ.
    pub fn project(
        &mut self,
        s: &mut State<D>,
        pairs: &PairList<D>,
        l: &[Matrix<D>],
        u_star: &[Vector<D>],
        dt: f64,
    ) -> Result<PpeStats, SolveError> {
        let p = &s.particles;
        let n = p.len();
        let wall_velocity = |b: u16| s.wall_velocity(b);
        let projected = Flow {
            velocity: u_star,
            wall_velocity: &wall_velocity,
        };
        // The share of ∇·uⁿ left for later steps: uⁿ's divergence at the new positions (with
        // the walls where they were at tⁿ, so that a wall's acceleration within the step is
        // projected in full) decays over τ instead of being removed at once.
        let tau = s.settings.divergence_relaxation_time;
        let kept_share = if tau > dt { 1.0 - dt / tau } else { 0.0 };
        let wall_velocity_before = |b: u16| s.wall_velocity_at(b, s.time);
        let old = Flow {
            velocity: &p.velocity,
            wall_velocity: &wall_velocity_before,
        };
        let mut has_fluid = std::mem::take(&mut self.has_fluid);
        wall_pressure_gradient(
            p,
            pairs,
            u_star,
            s.gravity,
            dt,
            &mut self.wall_gradient,
            &mut has_fluid,
        );

        // Rows: every fluid and wall particle.
        self.row_of.clear();
        self.row_of.resize(n, NO_ROW);
        self.particle_of_row.clear();
        self.row_kind.clear();
        for (i, &wet) in has_fluid.iter().enumerate().take(n) {
            let kind = match p.kind[i] {
                Kind::Dummy => continue,
                Kind::Fluid if p.free_surface[i] => RowKind::Dirichlet,
                Kind::Fluid => RowKind::Fluid,
                Kind::Wall if wet && !p.free_surface[i] => RowKind::Wall,
                Kind::Wall => RowKind::Dirichlet,
            };
            self.row_of[i] = self.particle_of_row.len() as u32;
            self.particle_of_row.push(i as u32);
            self.row_kind.push(kind);
        }
        self.has_fluid = has_fluid;
        let rows = self.particle_of_row.len();
        // With no Dirichlet row (closed or periodic flow) the pressure level is free.
        let pure_neumann = !self.row_kind.contains(&RowKind::Dirichlet);
        let eta2 = s.eta2();
        let (threshold, band) = (s.settings.free_surface_threshold, s.settings.surface_ramp);
        let relaxation = s.settings.density_relaxation;
        let mode = s.settings.interface_density;
        // β(φ − φ₀)/Δt² would impose a velocity ∝ 1/Δt: with a short step (one fast splash
        // particle, the step that lands on the end time) it throws the whole fluid, which
        // shortens the step further. Over at least τ the velocity stays bounded.
        let relaxation_dt = dt * dt.max(s.settings.density_relaxation_time);
        let (interior_band, w0) = (s.settings.shifting_band, s.kernel.w(0.0));
        let reference_fraction = lattice_volume_fraction(&s.kernel, s.settings.dx);
        let row_of = &self.row_of;
        let wall_gradient = &self.wall_gradient;
        let row_kind = &self.row_kind;
        let particle_of_row = &self.particle_of_row;

        // One row: merged (column, value) entries, the right-hand side and ∇·u*.
        let build_row = |r: usize, entries: &mut Vec<(u32, f64)>| -> [f64; 2] {
            let i = particle_of_row[r] as usize;
            if row_kind[r] == RowKind::Dirichlet {
                entries.push((r as u32, 1.0));
                return [0.0, 0.0];
            }
            if row_kind[r] == RowKind::Wall {
                let rhs = wall_row(p, pairs, mode, i, r, row_of, wall_gradient, entries);
                return [rhs, 0.0];
            }
            let mut diag = 0.0;
            let [star, before] = if kept_share > 0.0 {
                divergence_at(p, pairs, l, &[projected, old], i)
            } else {
                let [star] = divergence_at(p, pairs, l, &[projected], i);
                [star, 0.0]
            };
            let mut rhs = -star / dt;
            if kept_share > 0.0 {
                rhs += kept_share * before / dt;
            }
            if relaxation > 0.0 && p.div_position[i] >= threshold + interior_band {
                // Density-invariant source (beyond the paper, off by default): drive the kernel
                // volume fraction Σ V_j W_ij of interior particles back toward 1.
                rhs += relaxation * (volume_fraction(p, pairs, i, w0) - reference_fraction)
                    / relaxation_dt;
            }
            // The density-free Shao & Lo coefficients ρ_ij a_ij ≥ 0 and their first moment
            // B_i = Σ ρ_ij a_ij r_ij, which is non-zero where the support is truncated (free
            // surface); a_ij itself divides by ρ_ij once, in the second loop. The first loop
            // leaves (pair slot, coefficient) in `entries` for the second to turn into
            // (column, value).
            let first = entries.len();
            let mut moment = Vector::<D>::zero();
            for k in pairs.range(i) {
                let j = pairs.neighbour[k] as usize;
                if !fills(p, j) {
                    continue;
                }
                let coefficient = density_free_laplacian(p, pairs, i, j, k, eta2);
                moment += pairs.rij(i, k) * coefficient;
                entries.push((k as u32, coefficient));
            }
            for entry in entries[first..].iter_mut() {
                let (k, coefficient) = (entry.0 as usize, entry.1);
                let j = pairs.neighbour[k] as usize;
                // Consistency correction: subtracting B_i·(∇p/ρ)_i, with B_i the first moment
                // of the density-free coefficients and (∇p/ρ)_i written in the same unknowns
                // (the pressure-gradient operator), makes the operator exact for linear p, so
                // a hydrostatic field is a discrete solution up to the free surface. B_i
                // vanishes in a full support, so at a density interface in the bulk the rows
                // keep the flux form ∇·(∇p/ρ).
                let a = (coefficient
                    + p.volume[j] * moment.dot(&corrected_grad(&l[i], pairs, i, k)))
                    / pair_density(p, pairs, mode, i, k);
                let (col, offset) = if p.kind[j] == Kind::Dummy {
                    let w = p.wall_owner[j] as usize;
                    (row_of[w], walls::dummy_pressure_offset(p, j, wall_gradient))
                } else {
                    (row_of[j], 0.0)
                };
                diag += a;
                rhs += a * offset;
                *entry = (col, -a);
            }
            // Near-surface ramp (Chow et al. 2018, method-notes 16b): across the band above the
            // free-surface threshold, scale the couplings and the source so that pressure blends
            // smoothly from the surface value 0 instead of jumping at the threshold.
            let ramp = surface_ramp(p.div_position[i], threshold, band);
            if ramp < 1.0 {
                for e in entries[first..].iter_mut() {
                    e.1 *= ramp;
                }
                rhs *= ramp;
            }
            entries.push((r as u32, diag));
            [rhs, star]
        };

        self.matrix.assemble(rows, &mut self.row_outputs, build_row);
        self.rhs.clear();
        self.rhs
            .par_extend(self.row_outputs.par_iter().map(|o| o[0]));
        scale_algebraic_rows(
            &self.row_kind,
            &mut self.matrix,
            &mut self.rhs,
            &mut self.diagonals,
        );
        if pure_neumann {
            regularise_pure_neumann(&self.row_kind, &mut self.matrix, &mut self.rhs);
        }

        let solve_started = std::time::Instant::now();
        self.solver.preconditioner = s.settings.ppe_preconditioner;
        let multigrid = s.settings.ppe_preconditioner == Preconditioner::Amg;
        let reuse = multigrid
            && self
                .hierarchy
                .may_serve(&self.particle_of_row, s.settings.multigrid_reuse);
        let (tolerance, max_iterations) = (s.settings.ppe_tolerance, s.settings.ppe_max_iterations);
        self.warm_start(p);
        self.solver.reuse_hierarchy = reuse;
        let (report, reused) = match self.solver.solve(
            &self.matrix,
            &self.rhs,
            &mut self.solution,
            tolerance,
            max_iterations,
        ) {
            // A kept hierarchy that no longer carries the solve: once more with a new one.
            Err(_) if reuse => {
                self.warm_start(p);
                let fresh = self.solver.solve(
                    &self.matrix,
                    &self.rhs,
                    &mut self.solution,
                    tolerance,
                    max_iterations,
                )?;
                (fresh, false)
            }
            result => (result?, reuse),
        };
        if multigrid {
            self.hierarchy
                .record(&self.particle_of_row, reused, report.iterations);
        }
        let SolveReport {
            iterations,
            relative_residual,
        } = report;
        let solve_seconds = solve_started.elapsed().as_secs_f64();

        if pure_neumann {
            // Report the level-free pressure with zero mean over the fluid.
            let fluid: Vec<f64> = (0..rows)
                .filter(|&r| self.row_kind[r] == RowKind::Fluid)
                .map(|r| self.solution[r])
                .collect();
            let mean = fluid.iter().sum::<f64>() / fluid.len().max(1) as f64;
            self.solution.iter_mut().for_each(|x| *x -= mean);
        }
        self.write_pressures(&mut s.particles);
        let reference = s.settings.gradient_reference;
        correct_velocity(&mut s.particles, pairs, l, (mode, reference), u_star, dt);
        let wall_velocity = |b: u16| s.wall_velocity(b);
        let p = &s.particles;
        let corrected = Flow {
            velocity: &p.velocity,
            wall_velocity: &wall_velocity,
        };
        divergence(p, pairs, l, corrected, &mut self.divergence_after);
        Ok(PpeStats {
            iterations,
            relative_residual,
            unknowns: rows,
            pure_neumann,
            solve_seconds,
            strain_before: self.mean_strain(|r| self.row_outputs[r][1], dt),
            strain_after: self.mean_strain(
                |r| self.divergence_after[self.particle_of_row[r] as usize],
                dt,
            ),
        })
    }

    /// The solve's starting guess: the previous pressure of each row's particle, 0 on Dirichlet
    /// rows.
    fn warm_start(&mut self, p: &Particles<D>) {
        self.solution.resize(self.particle_of_row.len(), 0.0);
        for (r, x) in self.solution.iter_mut().enumerate() {
            *x = if self.row_kind[r] == RowKind::Dirichlet {
                0.0
            } else {
                p.pressure[self.particle_of_row[r] as usize]
            };
        }
    }

    /// The next solve builds a new multigrid hierarchy (after a checkpoint, so that a run
    /// continued from it makes the same steps as the run that wrote it).
    pub fn forget_hierarchy(&mut self) {
        self.hierarchy.forget();
    }

    /// Whether the next solve builds a new multigrid hierarchy whatever its matrix.
    pub fn will_rebuild_hierarchy(&self, reuse: usize) -> bool {
        self.hierarchy.spent(reuse)
    }

    /// Mean |divergence| Δt over fluid rows (0 without any), given each row's divergence.
    fn mean_strain(&self, divergence_of_row: impl Fn(usize) -> f64, dt: f64) -> f64 {
        let (sum, count) = self
            .row_kind
            .iter()
            .enumerate()
            .filter(|(_, kind)| **kind == RowKind::Fluid)
            .fold((0.0, 0usize), |(sum, count), (r, _)| {
                (sum + divergence_of_row(r).abs(), count + 1)
            });
        if count > 0 {
            sum * dt / count as f64
        } else {
            0.0
        }
    }

    /// Every fluid and wall particle takes its row's solution; a dummy, its wall particle's
    /// (every wall particle has a row) plus the Neumann offset, written in place.
    fn write_pressures(&self, p: &mut Particles<D>) {
        let mut pressure = std::mem::take(&mut p.pressure);
        let particles = &*p;
        pressure
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, value)| match self.row_of[i] {
                NO_ROW if particles.kind[i] == Kind::Dummy => {
                    let w = particles.wall_owner[i] as usize;
                    *value = if particles.free_surface[w] {
                        0.0
                    } else {
                        self.solution[self.row_of[w] as usize]
                            + walls::dummy_pressure_offset(particles, i, &self.wall_gradient)
                    };
                }
                NO_ROW => {}
                r => *value = self.solution[r as usize],
            });
        p.pressure = pressure;
    }
}

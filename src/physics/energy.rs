//! The fluid's mechanical energy E = Σ m (½|u|² − g·r) and what each stage of a step changes
//! it by. Nothing in a case with fixed free-slip or no-slip walls can add energy, so a stage
//! whose share is positive there is a fault of the discretisation, and the budget says which.
//! Per unit depth in 2D (J/m).

use crate::linalg::vectors::{BLOCK, in_order};
use crate::particles::{Kind, Particles};
use crate::vector::Vector;
use rayon::prelude::*;

/// Σ term(i) over the fluid particles, in fixed blocks added in order, so that the budget does
/// not depend on the thread count.
fn fluid_sum<const D: usize, const K: usize>(
    p: &Particles<D>,
    term: impl Fn(usize) -> [f64; K] + Sync,
) -> [f64; K] {
    let partials: Vec<[f64; K]> = (0..p.len().div_ceil(BLOCK))
        .into_par_iter()
        .map(|b| {
            let mut sum = [0.0; K];
            for i in (b * BLOCK..p.len().min((b + 1) * BLOCK)).filter(|&i| p.kind[i] == Kind::Fluid)
            {
                for (s, t) in sum.iter_mut().zip(term(i)) {
                    *s += t;
                }
            }
            sum
        })
        .collect();
    in_order(&partials)
}

/// ½ m |u|² of particle i moving at `u`.
pub fn kinetic_of<const D: usize>(p: &Particles<D>, i: usize, u: Vector<D>) -> f64 {
    0.5 * p.mass(i) * u.norm_squared()
}

/// −m g·r of particle i at `r` (zero at the origin).
pub fn potential_of<const D: usize>(p: &Particles<D>, i: usize, r: Vector<D>, g: Vector<D>) -> f64 {
    -p.mass(i) * g.dot(&r)
}

/// Σ ½ m |u|² over the fluid particles, with velocities `u`.
pub fn kinetic<const D: usize>(p: &Particles<D>, u: &[Vector<D>]) -> f64 {
    fluid_sum(p, |i| [kinetic_of(p, i, u[i])])[0]
}

/// −Σ m g·r over the fluid particles, at positions `r`.
pub fn potential<const D: usize>(p: &Particles<D>, r: &[Vector<D>], gravity: Vector<D>) -> f64 {
    fluid_sum(p, |i| [potential_of(p, i, r[i], gravity)])[0]
}

/// The velocities a step passes through, for the work of its stages: uⁿ, the intermediate
/// u*, the projected u* − Δt∇p/ρ and uⁿ⁺¹ after the walls blocked what entered them.
pub struct StepVelocities<'a, const D: usize> {
    pub old: &'a [Vector<D>],
    pub star: &'a [Vector<D>],
    pub projected: &'a [Vector<D>],
    pub new: &'a [Vector<D>],
}

/// The work (viscous, projection, walls) of the velocity changes of a step of `dt`, each taken
/// with the mean velocity ū = (uⁿ + uⁿ⁺¹)/2 that moves the particles (eq. 10): then
/// ½|uⁿ⁺¹|² − ½|uⁿ|² = (uⁿ⁺¹ − uⁿ)·ū exactly, and gravity's share Δt g·ū is what the centred
/// positions lose in height, so the three sum to the step's change of E before shifting and
/// a fluid at rest reads zero in each.
pub fn step_work<const D: usize>(
    p: &Particles<D>,
    u: &StepVelocities<D>,
    gravity: Vector<D>,
    dt: f64,
) -> (f64, f64, f64) {
    let [viscous, projection, walls] = fluid_sum(p, |i| {
        let (m, mean) = (p.mass(i), (u.old[i] + u.new[i]) * 0.5);
        [
            m * (u.star[i] - u.old[i] - gravity * dt).dot(&mean),
            m * (u.projected[i] - u.star[i]).dot(&mean),
            m * (u.new[i] - u.projected[i]).dot(&mean),
        ]
    });
    (viscous, projection, walls)
}

/// One step's change of E, by stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnergyBudget {
    /// E at the end of the step.
    pub energy: f64,
    /// Work of the intermediate velocity's forces other than gravity (eq. 6: viscous, wall
    /// shear and, in the implicit scheme, the pressure increment it carries).
    pub viscous: f64,
    /// Work of the pressure gradient of eq. 9.
    pub projection: f64,
    /// Work of blocking the velocities into a wall after the projection
    /// (`walls::block_penetrating_velocities`).
    pub walls: f64,
    /// The potential energy the shifting displacement adds, −Σ m g·δr.
    pub shift_position: f64,
    /// The kinetic energy the shift's Taylor correction of the velocity adds.
    pub shift_velocity: f64,
    /// The rest: runaway resets, particles that left the domain, density changes of saturating
    /// particles, moving walls' bodies, and the jumps of −m g·r where a particle wraps around a
    /// periodic direction along gravity.
    pub other: f64,
}

impl EnergyBudget {
    /// The step's change of E, the sum of its stages.
    pub fn change(&self) -> f64 {
        self.viscous
            + self.projection
            + self.walls
            + self.shift_position
            + self.shift_velocity
            + self.other
    }
}

/// The budget's sums over a run, for the summary.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnergyTotals {
    /// E at the start of the run (J, or J/m in 2D).
    pub initial_j: f64,
    /// E at the last step.
    pub final_j: f64,
    pub viscous_j: f64,
    pub projection_j: f64,
    pub walls_j: f64,
    pub shift_position_j: f64,
    pub shift_velocity_j: f64,
    pub other_j: f64,
}

impl EnergyTotals {
    /// Adds a step's budget; the first step also sets the initial energy.
    pub fn add(&mut self, b: &EnergyBudget, first_step: bool) {
        if first_step {
            self.initial_j = b.energy - b.change();
        }
        self.final_j = b.energy;
        self.viscous_j += b.viscous;
        self.projection_j += b.projection;
        self.walls_j += b.walls;
        self.shift_position_j += b.shift_position;
        self.shift_velocity_j += b.shift_velocity;
        self.other_j += b.other;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::NewParticle;

    #[test]
    fn kinetic_and_potential_energy_count_the_fluid_only() {
        let mut p = Particles::<2>::default();
        p.push(NewParticle::unit_fluid(Vector([0.0, 2.0])));
        p.push(NewParticle::unit_fluid(Vector([1.0, -1.0])));
        p.kind[1] = Kind::Wall;
        let m = p.mass(0);
        let u = [Vector([3.0, 4.0]), Vector([10.0, 0.0])];
        let g = Vector([0.0, -9.81]);
        assert!((kinetic(&p, &u) - 12.5 * m).abs() < 1e-12 * m);
        assert!((potential(&p, &p.position, g) - 19.62 * m).abs() < 1e-12 * m);
        // Falling freely for 0.1 s: gravity is all, the stages do no work. A pressure that
        // halves the fall does work −Δt (∇p/ρ)·ū.
        let dt = 0.1;
        let old = [Vector([1.0, 0.0]); 2];
        let star = [old[0] + g * dt; 2];
        let work = |projected: &[Vector<2>; 2], new: &[Vector<2>; 2]| {
            let u = StepVelocities {
                old: &old,
                star: &star,
                projected,
                new,
            };
            step_work(&p, &u, g, dt)
        };
        assert_eq!(work(&star, &star), (0.0, 0.0, 0.0));
        let half = [old[0] + g * (0.5 * dt); 2];
        let (viscous, projection, walls) = work(&half, &half);
        let expected = m * (half[0] - star[0]).dot(&((old[0] + half[0]) * 0.5));
        assert_eq!((viscous, walls), (0.0, 0.0));
        assert!((projection - expected).abs() < 1e-12 * m && projection < 0.0);
    }

    #[test]
    fn the_totals_recover_the_initial_energy_and_add_the_stages() {
        let mut t = EnergyTotals::default();
        let step = |energy| EnergyBudget {
            energy,
            viscous: -1.0,
            projection: 3.0,
            walls: -0.5,
            shift_position: 0.5,
            shift_velocity: -0.25,
            other: 0.75,
        };
        t.add(&step(102.5), true);
        t.add(&step(105.0), false);
        assert_eq!(t.initial_j, 100.0);
        assert_eq!(t.final_j, 105.0);
        assert_eq!(t.projection_j, 6.0);
        let stages =
            t.viscous_j + t.projection_j + t.walls_j + t.shift_position_j + t.shift_velocity_j;
        assert_eq!(t.final_j - t.initial_j, stages + t.other_j);
    }
}

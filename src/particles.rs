//! Particle data as structure-of-arrays. No algorithms live here beyond bookkeeping.

use crate::vector::Vector;

/// What a particle is. Fluid particles move with the flow; wall particles form the wall layer
/// and are unknowns of the pressure Poisson equation; dummy particles fill the kernel support
/// behind the wall and take their pressure from their wall particle (Koshizuka et al. 1998).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Kind {
    Fluid = 0,
    Wall = 1,
    Dummy = 2,
}

/// All per-particle state. Mass is `density × volume`; volume never changes, and density only
/// through the saturation model (water filling the voids of a landslide particle).
#[derive(Clone, Debug, Default)]
pub struct Particles<const D: usize> {
    /// Stable identity, kept through reordering.
    pub id: Vec<u32>,
    pub kind: Vec<Kind>,
    /// Material index (into the case's material list). Walls carry the material whose density
    /// extrapolates pressure into their dummy layers; with `solver.interface_density = "sharp"`,
    /// the majority phase of the fluid beside them, updated every step (`interface::locate`).
    pub phase: Vec<u16>,
    pub position: Vec<Vector<D>>,
    pub velocity: Vec<Vector<D>>,
    pub pressure: Vec<f64>,
    /// Density in kg/m³.
    pub density: Vec<f64>,
    /// Volume m/ρ in m^D.
    pub volume: Vec<f64>,
    /// Free-surface flag from the divergence of position.
    pub free_surface: Vec<bool>,
    /// Divergence of position ∇·r (≈ D in the bulk).
    pub div_position: Vec<f64>,
    /// ρ̃: density smoothed over the neighbours (paper eqs. 27–28), used in every 1/ρ factor.
    pub smoothed_density: Vec<f64>,
    /// ∇ρ̃ over fluid neighbours (zero inside one phase).
    pub density_gradient: Vec<Vector<D>>,
    /// Every fluid particle has one phase, saturation and density, so that ρ̃ = ρ and
    /// ∇ρ̃ = 0 exactly (set by `phases::smooth` every step; false until then).
    pub one_fluid: bool,
    /// Distance to the interface with another phase, read from the share of the particle's
    /// own phase in its kernel support (and followed over `solver.interface_relaxation_time`);
    /// infinite where the support holds no other phase. Set by `interface::locate` with
    /// `solver.interface_density = "sharp"` only.
    pub interface_distance: Vec<f64>,
    /// For a wall, the mean own density of the fluid beside it, which the wall stands for in
    /// the sharp path densities (`interface::locate`, `sharp` only); other particles: their own.
    pub side_density: Vec<f64>,
    /// |D| = √(½ D:D) with D = ∇u + ∇uᵀ (paper eq. 17), 1/s.
    pub strain_rate: Vec<f64>,
    /// |Ω| = √(½ W:W) with W = ∇u − ∇uᵀ, 1/s (|D| in simple shear, 0 in pure strain).
    pub vorticity: Vec<f64>,
    /// µ̃: effective dynamic viscosity (rheology, then smoothed as eq. 28), Pa·s.
    pub viscosity: Vec<f64>,
    /// Time t0 the particle first reached the water level (saturating materials; ∞ before).
    pub saturation_time: Vec<f64>,
    /// Turbulent kinetic energy k in m²/s² (0 for laminar particles).
    pub turbulent_energy: Vec<f64>,
    /// Turbulent dissipation ε in m²/s³ (0 for laminar particles).
    pub dissipation: Vec<f64>,
    /// Kinematic eddy viscosity ν_T = C_µ k²/ε in m²/s (paper eq. 14 over ρ).
    pub eddy_viscosity: Vec<f64>,
    /// y⁺ = u_τ y/ν of a turbulent particle near a log-law wall (0 elsewhere).
    pub wall_y_plus: Vec<f64>,
    /// Wall body index for wall and dummy particles (unused for fluid).
    pub wall_body: Vec<u16>,
    /// For a dummy particle: index of the wall particle it takes its pressure from. For a wall
    /// particle: its own index. Unused for fluid.
    pub wall_owner: Vec<u32>,
    /// Unit wall normal pointing into the fluid (wall and dummy particles).
    pub wall_normal: Vec<Vector<D>>,
    /// The nearest point on the wall surface (wall and dummy particles).
    pub wall_point: Vec<Vector<D>>,
}

/// One particle's initial values, for building.
#[derive(Clone, Copy, Debug)]
pub struct NewParticle<const D: usize> {
    pub kind: Kind,
    pub phase: u16,
    pub position: Vector<D>,
    pub velocity: Vector<D>,
    pub density: f64,
    pub volume: f64,
    /// Initial effective viscosity, Pa·s.
    pub viscosity: f64,
    pub wall_body: u16,
    pub wall_normal: Vector<D>,
    pub wall_point: Vector<D>,
}

impl<const D: usize> NewParticle<D> {
    /// A fluid particle at rest with unit density and volume: the lattices of the operator
    /// checks, whose sums do not depend on the material.
    pub fn unit_fluid(position: Vector<D>) -> Self {
        NewParticle {
            kind: Kind::Fluid,
            phase: 0,
            position,
            velocity: Vector::zero(),
            density: 1.0,
            volume: 1.0,
            viscosity: 1e-3,
            wall_body: 0,
            wall_normal: Vector::zero(),
            wall_point: Vector::zero(),
        }
    }
}

impl<const D: usize> Particles<D> {
    pub fn len(&self) -> usize {
        self.position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Appends a particle; a wall particle owns itself, a dummy's owner is set later.
    pub fn push(&mut self, p: NewParticle<D>) {
        let index = self.len() as u32;
        self.id.push(index);
        self.kind.push(p.kind);
        self.phase.push(p.phase);
        self.position.push(p.position);
        self.velocity.push(p.velocity);
        self.pressure.push(0.0);
        self.density.push(p.density);
        self.volume.push(p.volume);
        self.smoothed_density.push(p.density);
        self.density_gradient.push(Vector::zero());
        self.interface_distance.push(f64::INFINITY);
        self.side_density.push(p.density);
        self.strain_rate.push(0.0);
        self.vorticity.push(0.0);
        self.viscosity.push(p.viscosity);
        self.saturation_time.push(f64::INFINITY);
        self.turbulent_energy.push(0.0);
        self.dissipation.push(0.0);
        self.eddy_viscosity.push(0.0);
        self.wall_y_plus.push(0.0);
        self.free_surface.push(false);
        self.div_position.push(D as f64);
        self.wall_body.push(p.wall_body);
        self.wall_owner.push(index);
        self.wall_normal.push(p.wall_normal);
        self.wall_point.push(p.wall_point);
    }

    pub fn mass(&self, i: usize) -> f64 {
        self.density[i] * self.volume[i]
    }

    pub fn count(&self, kind: Kind) -> usize {
        self.kind.iter().filter(|&&k| k == kind).count()
    }

    /// Reorders every array so that new index `n` holds old particle `order[n]`, and remaps the
    /// wall-owner indices accordingly. Particles missing from `order` are dropped; they must not
    /// own dummies (fluid particles never do).
    pub fn permute(&mut self, order: &[u32]) {
        assert!(order.len() <= self.len());
        fn gather<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
            let new: Vec<T> = order.iter().map(|&o| v[o as usize]).collect();
            *v = new;
        }
        let mut new_index_of_old = vec![u32::MAX; self.len()];
        for (new, &old) in order.iter().enumerate() {
            new_index_of_old[old as usize] = new as u32;
        }
        gather(&mut self.id, order);
        gather(&mut self.kind, order);
        gather(&mut self.phase, order);
        gather(&mut self.position, order);
        gather(&mut self.velocity, order);
        gather(&mut self.pressure, order);
        gather(&mut self.density, order);
        gather(&mut self.volume, order);
        gather(&mut self.smoothed_density, order);
        gather(&mut self.density_gradient, order);
        gather(&mut self.interface_distance, order);
        gather(&mut self.side_density, order);
        gather(&mut self.strain_rate, order);
        gather(&mut self.vorticity, order);
        gather(&mut self.viscosity, order);
        gather(&mut self.saturation_time, order);
        gather(&mut self.turbulent_energy, order);
        gather(&mut self.dissipation, order);
        gather(&mut self.eddy_viscosity, order);
        gather(&mut self.wall_y_plus, order);
        gather(&mut self.free_surface, order);
        gather(&mut self.div_position, order);
        gather(&mut self.wall_body, order);
        gather(&mut self.wall_owner, order);
        gather(&mut self.wall_normal, order);
        gather(&mut self.wall_point, order);
        for owner in &mut self.wall_owner {
            *owner = new_index_of_old[*owner as usize];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn particle(kind: Kind, x: f64) -> NewParticle<2> {
        NewParticle {
            kind,
            phase: 0,
            position: Vector([x, 0.0]),
            velocity: Vector::zero(),
            density: 1000.0,
            volume: 1.0,
            viscosity: 1e-3,
            wall_body: 0,
            wall_normal: Vector::zero(),
            wall_point: Vector::zero(),
        }
    }

    #[test]
    fn permute_keeps_identity_and_remaps_owners() {
        let mut p = Particles::<2>::default();
        p.push(particle(Kind::Wall, 0.0));
        p.push(particle(Kind::Dummy, 1.0));
        p.push(particle(Kind::Fluid, 2.0));
        p.wall_owner[1] = 0;
        p.permute(&[2, 1, 0]);
        assert_eq!(p.id, vec![2, 1, 0]);
        assert_eq!(p.kind, vec![Kind::Fluid, Kind::Dummy, Kind::Wall]);
        // The dummy (now index 1) points at the wall, now at index 2.
        assert_eq!(p.wall_owner[1], 2);
        assert_eq!(p.position[0][0], 2.0);
    }
}

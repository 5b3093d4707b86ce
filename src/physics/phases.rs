//! Multi-phase properties (paper §2.6, eqs. 26–28), for any number of phases. With the smoothed
//! colour c̃ᵏ_i = Σ_j V_j cᵏ_j W_ij / Σ_j V_j W_ij, eq. 28 reads ρ̃_i = Σ_k c̃ᵏ_i ρᵏ and
//! µ̃_i = Σ_k c̃ᵏ_i µᵏ(|D|_i). Written over particles instead of phases, this is a Shepard average
//! of each fluid neighbour's own density, and of its own viscosity law evaluated at i's strain
//! rate — the same thing when a phase's properties are uniform, and still defined when the
//! saturation model gives every landslide particle its own density and parameters.
//!
//! The paper blends viscosities arithmetically (eq. 28). Across a large viscosity ratio that
//! stiffens the weak side of the interface; the harmonic blend 1/µ̃_i = Σ_k c̃ᵏ_i/µᵏ adds the
//! layers' resistances in series, which is exact for shear along the interface, but it gives the
//! strong side within 3h of the interface nearly the weak side's viscosity. `own` keeps each
//! particle's own law and leaves the blending to the Morris pair mean µ_ij (`viscosity.rs`),
//! which is harmonic per pair. All three are offered (`viscous.blend`).

use crate::neighbours::PairList;
use crate::particles::Kind;
use crate::physics::saturation;
use crate::state::State;
use crate::vector::Vector;
use rayon::prelude::*;

/// How the phase viscosities are blended by the smoothed colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ViscosityBlend {
    /// µ̃ = Σ c̃ᵏ µᵏ (paper eq. 28).
    Arithmetic,
    /// 1/µ̃ = Σ c̃ᵏ/µᵏ.
    Harmonic,
    /// µ̃_i = µ_i: no blend; the pair mean of the viscous term joins the phases.
    Own,
}

/// Whether every fluid particle has the same phase, saturation and density: then every blend
/// of eq. 28 gives each particle its own ρ and µ, and the kernel sums can be skipped.
fn one_fluid<const D: usize>(s: &State<D>) -> bool {
    let p = &s.particles;
    let mut fluid = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid);
    let Some(first) = fluid.next() else {
        return true;
    };
    let (phase, density) = (p.phase[first], p.density[first]);
    let fraction = saturation::fraction_of(s, first);
    fluid.all(|i| {
        p.phase[i] == phase && p.density[i] == density && saturation::fraction_of(s, i) == fraction
    })
}

/// Writes ρ̃ and µ̃ of every fluid particle (walls keep their own density).
pub fn smooth<const D: usize>(s: &mut State<D>, pairs: &PairList<D>) {
    let n = s.particles.len();
    s.particles.one_fluid = one_fluid(s);
    if s.particles.one_fluid {
        let state = &*s;
        let viscosity: Vec<f64> = (0..n)
            .into_par_iter()
            .with_min_len(256)
            .map(|i| {
                let p = &state.particles;
                if p.kind[i] != Kind::Fluid {
                    return p.viscosity[i];
                }
                let fraction = saturation::fraction_of(state, i);
                let law = state.materials[p.phase[i] as usize].law_at(fraction);
                law.viscosity(p.strain_rate[i])
            })
            .collect();
        let p = &mut s.particles;
        p.smoothed_density.clone_from(&p.density);
        p.density_gradient.fill(Vector::zero());
        p.viscosity = viscosity;
        return;
    }
    let w0 = s.kernel.w(0.0);
    let blend = s.settings.viscosity_blend;
    let harmonic = blend == ViscosityBlend::Harmonic;
    // The blended quantity: µ, or its inverse for the harmonic blend (0 stays 0: inviscid).
    let blended = move |mu: f64| {
        if harmonic && mu > 0.0 { 1.0 / mu } else { mu }
    };
    let state = &*s;
    let values: Vec<(f64, f64)> = (0..n)
        .into_par_iter()
        .with_min_len(256)
        .map(|i| {
            let p = &state.particles;
            if p.kind[i] != Kind::Fluid {
                return (p.density[i], 0.0);
            }
            let rate = p.strain_rate[i];
            let own_fraction = saturation::fraction_of(state, i);
            let law_of =
                |j: usize, fraction: f64| state.materials[p.phase[j] as usize].law_at(fraction);
            let own_mu = law_of(i, own_fraction).viscosity(rate);
            let (mut weight, mut rho, mut mu) = (
                p.volume[i] * w0,
                p.volume[i] * w0 * p.density[i],
                p.volume[i] * w0 * blended(own_mu),
            );
            let blends = blend != ViscosityBlend::Own;
            for k in pairs.range(i) {
                let j = pairs.neighbour[k] as usize;
                if p.kind[j] != Kind::Fluid {
                    continue;
                }
                let wj = p.volume[j] * pairs.w(k);
                weight += wj;
                rho += wj * p.density[j];
                if blends {
                    let fraction = saturation::fraction_of(state, j);
                    let mu_j = if p.phase[j] == p.phase[i] && fraction == own_fraction {
                        own_mu
                    } else {
                        law_of(j, fraction).viscosity(rate)
                    };
                    mu += wj * blended(mu_j);
                }
            }
            let mean = mu / weight;
            let viscosity = match blend {
                ViscosityBlend::Own => own_mu,
                ViscosityBlend::Harmonic if mean > 0.0 => 1.0 / mean,
                ViscosityBlend::Harmonic | ViscosityBlend::Arithmetic => mean,
            };
            (rho / weight, viscosity)
        })
        .collect();
    let p = &mut s.particles;
    for (i, (rho, mu)) in values.into_iter().enumerate() {
        p.smoothed_density[i] = rho;
        if p.kind[i] == Kind::Fluid {
            p.viscosity[i] = mu;
        }
    }
    // ∇ρ̃ = Σ_j V_j (ρ̃_j − ρ̃_i) ∇_i W_ij over fluid neighbours: exactly zero inside one phase.
    let p = &s.particles;
    let gradient: Vec<Vector<D>> = (0..n)
        .into_par_iter()
        .with_min_len(256)
        .map(|i| {
            let mut g = Vector::zero();
            if p.kind[i] == Kind::Fluid {
                for k in pairs.range(i) {
                    let j = pairs.neighbour[k] as usize;
                    if p.kind[j] == Kind::Fluid {
                        g += pairs.rij(i, k)
                            * (p.volume[j]
                                * (p.smoothed_density[j] - p.smoothed_density[i])
                                * pairs.f(k));
                    }
                }
            }
            g
        })
        .collect();
    s.particles.density_gradient = gradient;
}

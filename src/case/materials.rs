//! Turns a `[materials.NAME]` table into a material of the state: the rheology model with its
//! parameters, the cap, and the saturated values. Every problem names its key.

use super::schema::{MaterialSpec, RheologyKind, SaturationSpec};
use crate::physics::rheology::{Rheology, ViscosityLaw};
use crate::state::{Material, Saturation};

/// Default plateau ratio α of the bilinear models (paper eq. 22: "order of 10²").
pub const DEFAULT_ALPHA: f64 = 100.0;

struct Params {
    viscosity: f64,
    yield_stress: Option<f64>,
    exponent: Option<f64>,
    alpha: Option<f64>,
    growth: Option<f64>,
}

fn rheology(kind: RheologyKind, q: &Params, key: &str, problems: &mut Vec<String>) -> Rheology {
    let mut need = |name: &str, value: Option<f64>, lower: f64, strict: bool| -> f64 {
        match value {
            None => {
                problems.push(format!("{key}.{name}: required by the {kind:?} model"));
                f64::NAN
            }
            Some(v) if !(v.is_finite() && (v > lower || (!strict && v == lower))) => {
                let op = if strict { ">" } else { "≥" };
                problems.push(format!("{key}.{name} = {v}: must be {op} {lower}"));
                f64::NAN
            }
            Some(v) => v,
        }
    };
    let viscosity = q.viscosity;
    match kind {
        RheologyKind::Newtonian => Rheology::Newtonian { viscosity },
        RheologyKind::PowerLaw => Rheology::PowerLaw {
            consistency: viscosity,
            exponent: need("exponent", q.exponent, 0.0, true),
        },
        RheologyKind::Bingham => Rheology::Bingham {
            viscosity,
            yield_stress: need("yield_stress", q.yield_stress, 0.0, false),
            alpha: need("alpha", q.alpha.or(Some(DEFAULT_ALPHA)), 1.0, false),
        },
        RheologyKind::HerschelBulkley => Rheology::HerschelBulkley {
            consistency: viscosity,
            exponent: need("exponent", q.exponent, 0.0, true),
            yield_stress: need("yield_stress", q.yield_stress, 0.0, false),
            alpha: need("alpha", q.alpha.or(Some(DEFAULT_ALPHA)), 1.0, false),
        },
        RheologyKind::Papanastasiou => Rheology::Papanastasiou {
            consistency: viscosity,
            exponent: need("exponent", q.exponent, 0.0, true),
            yield_stress: need("yield_stress", q.yield_stress, 0.0, false),
            growth: need("growth", q.growth, 0.0, true),
        },
    }
}

fn law(
    r: Rheology,
    viscosity_max: Option<f64>,
    key: &str,
    problems: &mut Vec<String>,
) -> ViscosityLaw {
    let cap = viscosity_max.unwrap_or(f64::INFINITY);
    if viscosity_max.is_some() && !(cap.is_finite() && cap > 0.0) {
        problems.push(format!(
            "{key}.viscosity_max = {cap}: must be a positive number"
        ));
    }
    let law = ViscosityLaw {
        rheology: r,
        viscosity_max: cap,
    };
    if problems.is_empty() && !law.viscosity_bound().is_finite() {
        problems.push(format!(
            "{key}: the viscosity is unbounded at rest (power law with exponent < 1); set {key}.viscosity_max"
        ));
    }
    law
}

fn saturation(
    dry: &MaterialSpec,
    sat: &SaturationSpec,
    key: &str,
    problems: &mut Vec<String>,
) -> Saturation {
    let key = format!("{key}.saturation");
    if !(sat.period.is_finite() && sat.period > 0.0) {
        problems.push(format!(
            "{key}.period = {}: must be a positive time (s)",
            sat.period
        ));
    }
    if !(sat.density.is_finite() && sat.density > 0.0) {
        problems.push(format!(
            "{key}.density = {}: must be a positive number",
            sat.density
        ));
    }
    if !sat.water_level.is_finite() {
        problems.push(format!(
            "{key}.water_level = {}: must be finite",
            sat.water_level
        ));
    }
    if !(sat.viscosity.is_finite() && sat.viscosity >= 0.0) {
        problems.push(format!("{key}.viscosity = {}: must be ≥ 0", sat.viscosity));
    }
    // The saturated state keeps the dry model and the parameters it does not list.
    let params = Params {
        viscosity: sat.viscosity,
        yield_stress: sat.yield_stress.or(dry.yield_stress),
        exponent: sat.exponent.or(dry.exponent),
        alpha: dry.alpha,
        growth: dry.growth,
    };
    let r = rheology(dry.rheology, &params, &key, problems);
    Saturation {
        water_level: sat.water_level,
        period: sat.period,
        density: sat.density,
        law: law(r, dry.viscosity_max, &key, problems),
        dry_wall: sat.dry_wall,
        wet_wall: sat.wet_wall,
        conserve_momentum: sat.conserve_momentum,
    }
}

/// The state's material for `[materials.NAME]`, or every problem found. Keys a model does not
/// read are ignored, so that `--set materials.NAME.rheology=...` can switch models.
pub fn material(name: &str, spec: &MaterialSpec) -> Result<Material, Vec<String>> {
    let key = format!("materials.{name}");
    let mut problems = Vec::new();
    if !(spec.viscosity.is_finite() && spec.viscosity >= 0.0) {
        problems.push(format!(
            "{key}.viscosity = {}: must be ≥ 0 (Pa·s, or Pa·sᴺ for a consistency)",
            spec.viscosity
        ));
    }
    let params = Params {
        viscosity: spec.viscosity,
        yield_stress: spec.yield_stress,
        exponent: spec.exponent,
        alpha: spec.alpha,
        growth: spec.growth,
    };
    let r = rheology(spec.rheology, &params, &key, &mut problems);
    let law = law(r, spec.viscosity_max, &key, &mut problems);
    let saturation = spec
        .saturation
        .as_ref()
        .map(|sat| saturation(spec, sat, &key, &mut problems));
    if problems.is_empty() {
        Ok(Material {
            name: name.into(),
            density: spec.density,
            law,
            saturation,
            turbulent: spec.turbulent,
        })
    } else {
        Err(problems)
    }
}

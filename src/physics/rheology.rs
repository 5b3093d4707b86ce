//! Inelastic rheology (paper §2.4): the effective dynamic viscosity µ(|D|) in Pa·s as a function
//! of the strain-rate invariant |D| in 1/s.
//!
//! Convention (paper eqs. 16–18): D = ∇u + ∇uᵀ, |D| = √(½ Σ D_ij D_ij) and τ = µ(|D|) D. In a
//! simple shear u(y) this gives |D| = |du/dy| and τ_xy = µ du/dy, so µ and τ_y mean what they
//! mean in a rheometer.

/// One closed set of models. Consistencies K are in Pa·sᴺ (Pa·s when N = 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rheology {
    /// µ = µ₀.
    Newtonian { viscosity: f64 },
    /// Eq. 20: µ = K |D|ᴺ⁻¹.
    PowerLaw { consistency: f64, exponent: f64 },
    /// Eq. 22 (bilinear Bingham, Hosseini et al. 2007): µ = α µ_B for |D| ≤ τ_y/(α µ_B), else
    /// µ = τ_y/|D| + µ_B.
    Bingham {
        viscosity: f64,
        yield_stress: f64,
        alpha: f64,
    },
    /// Eq. 23 with the bilinear regularisation of eq. 22 ("similar to equations (22)"): the
    /// plateau is α K (K read in Pa·s), reached where the yield term alone equals it,
    /// |D| ≤ τ_y/(α K); above, µ = τ_y/|D| + K |D|ᴺ⁻¹.
    HerschelBulkley {
        consistency: f64,
        exponent: f64,
        yield_stress: f64,
        alpha: f64,
    },
    /// Papanastasiou (1987) regularisation of Herschel–Bulkley (beyond the paper):
    /// µ = K |D|ᴺ⁻¹ + τ_y (1 − e^{−m|D|})/|D|, which tends to K|D|ᴺ⁻¹ + m τ_y at rest.
    Papanastasiou {
        consistency: f64,
        exponent: f64,
        yield_stress: f64,
        growth: f64,
    },
}

/// A rheology with the viscosity cap every model is evaluated under.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViscosityLaw {
    pub rheology: Rheology,
    /// Upper bound on µ in Pa·s (∞: none). Needed by a power law with N < 1, whose viscosity
    /// is unbounded at rest.
    pub viscosity_max: f64,
}

impl Rheology {
    /// τ_y in Pa (0 for the models without one).
    pub fn yield_stress(&self) -> f64 {
        match *self {
            Rheology::Newtonian { .. } | Rheology::PowerLaw { .. } => 0.0,
            Rheology::Bingham { yield_stress, .. }
            | Rheology::HerschelBulkley { yield_stress, .. }
            | Rheology::Papanastasiou { yield_stress, .. } => yield_stress,
        }
    }

    /// The largest |D| at which a bilinear model is still on its plateau α µ (unyielded):
    /// τ_y/(α µ_B) for Bingham, τ_y/(α K) for Herschel–Bulkley. `None` for the models that have
    /// no plateau, or no yield stress.
    pub fn unyielded_rate(&self) -> Option<f64> {
        match *self {
            Rheology::Bingham {
                viscosity: k,
                yield_stress,
                alpha,
            }
            | Rheology::HerschelBulkley {
                consistency: k,
                yield_stress,
                alpha,
                ..
            } if yield_stress > 0.0 => Some(yield_stress / (alpha * k)),
            _ => None,
        }
    }

    /// The viscosity before the cap. |D| = 0 is allowed (a fluid at rest).
    pub fn viscosity(&self, strain_rate: f64) -> f64 {
        let d = strain_rate.abs();
        match *self {
            Rheology::Newtonian { viscosity } => viscosity,
            Rheology::PowerLaw {
                consistency,
                exponent,
            } => power(consistency, exponent, d),
            Rheology::Bingham {
                viscosity,
                yield_stress,
                alpha,
            } => {
                let plateau = alpha * viscosity;
                if d * plateau <= yield_stress {
                    plateau
                } else {
                    yield_stress / d + viscosity
                }
            }
            Rheology::HerschelBulkley {
                consistency,
                exponent,
                yield_stress,
                alpha,
            } => {
                let plateau = alpha * consistency;
                if d * plateau <= yield_stress {
                    plateau
                } else {
                    yield_stress / d + power(consistency, exponent, d)
                }
            }
            Rheology::Papanastasiou {
                consistency,
                exponent,
                yield_stress,
                growth,
            } => {
                let x = growth * d;
                // (1 − e^{−x})/x → 1 as x → 0; expm1 keeps it accurate there.
                let yield_part = if x > 1e-12 { -(-x).exp_m1() / x } else { 1.0 };
                power(consistency, exponent, d) + yield_stress * growth * yield_part
            }
        }
    }

    /// The same model with every parameter moved linearly from `self` (s = 0) to `wet` (s = 1):
    /// the saturation transition of eq. 25. Models of different kinds cannot be blended.
    pub fn blend(&self, wet: &Rheology, s: f64) -> Option<Rheology> {
        let l = |a: f64, b: f64| a + (b - a) * s;
        Some(match (*self, *wet) {
            (Rheology::Newtonian { viscosity: a }, Rheology::Newtonian { viscosity: b }) => {
                Rheology::Newtonian { viscosity: l(a, b) }
            }
            (
                Rheology::PowerLaw {
                    consistency: k0,
                    exponent: n0,
                },
                Rheology::PowerLaw {
                    consistency: k1,
                    exponent: n1,
                },
            ) => Rheology::PowerLaw {
                consistency: l(k0, k1),
                exponent: l(n0, n1),
            },
            (
                Rheology::Bingham {
                    viscosity: m0,
                    yield_stress: t0,
                    alpha: a0,
                },
                Rheology::Bingham {
                    viscosity: m1,
                    yield_stress: t1,
                    alpha: a1,
                },
            ) => Rheology::Bingham {
                viscosity: l(m0, m1),
                yield_stress: l(t0, t1),
                alpha: l(a0, a1),
            },
            (
                Rheology::HerschelBulkley {
                    consistency: k0,
                    exponent: n0,
                    yield_stress: t0,
                    alpha: a0,
                },
                Rheology::HerschelBulkley {
                    consistency: k1,
                    exponent: n1,
                    yield_stress: t1,
                    alpha: a1,
                },
            ) => Rheology::HerschelBulkley {
                consistency: l(k0, k1),
                exponent: l(n0, n1),
                yield_stress: l(t0, t1),
                alpha: l(a0, a1),
            },
            (
                Rheology::Papanastasiou {
                    consistency: k0,
                    exponent: n0,
                    yield_stress: t0,
                    growth: m0,
                },
                Rheology::Papanastasiou {
                    consistency: k1,
                    exponent: n1,
                    yield_stress: t1,
                    growth: m1,
                },
            ) => Rheology::Papanastasiou {
                consistency: l(k0, k1),
                exponent: l(n0, n1),
                yield_stress: l(t0, t1),
                growth: l(m0, m1),
            },
            _ => return None,
        })
    }
}

/// K |D|ᴺ⁻¹, with 0^(N−1) read as ∞ for N < 1 (the cap bounds it) and 0 for N > 1.
fn power(k: f64, n: f64, d: f64) -> f64 {
    if n == 1.0 {
        k
    } else if d > 0.0 {
        k * d.powf(n - 1.0)
    } else if n < 1.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

impl ViscosityLaw {
    /// µ(|D|) under the cap.
    pub fn viscosity(&self, strain_rate: f64) -> f64 {
        self.rheology.viscosity(strain_rate).min(self.viscosity_max)
    }

    /// The largest viscosity the law can return (its value at rest, or the cap): the bound the
    /// explicit viscous time step must respect.
    pub fn viscosity_bound(&self) -> f64 {
        self.viscosity(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
    }

    #[test]
    fn newtonian_and_power_law_follow_eq_20() {
        let n = Rheology::Newtonian { viscosity: 2.0 };
        assert_eq!(n.viscosity(0.0), 2.0);
        assert_eq!(n.viscosity(5.0), 2.0);
        let p = Rheology::PowerLaw {
            consistency: 3.0,
            exponent: 0.5,
        };
        assert!(close(p.viscosity(4.0), 1.5));
        assert!(p.viscosity(0.0).is_infinite());
        let thick = Rheology::PowerLaw {
            consistency: 3.0,
            exponent: 1.5,
        };
        assert!(close(thick.viscosity(4.0), 6.0));
        assert_eq!(thick.viscosity(0.0), 0.0);
    }

    #[test]
    fn bilinear_bingham_follows_eq_22() {
        let b = Rheology::Bingham {
            viscosity: 0.5,
            yield_stress: 10.0,
            alpha: 100.0,
        };
        // Switch at |D| = τ_y/(α µ_B) = 0.2.
        assert_eq!(b.viscosity(0.0), 50.0);
        assert_eq!(b.viscosity(0.2), 50.0);
        assert!(close(b.viscosity(0.25), 40.0 + 0.5));
        assert!(close(b.viscosity(100.0), 0.1 + 0.5));
        // Above the switch the stress is τ_y + µ_B|D|.
        let d = 7.0;
        assert!(close(b.viscosity(d) * d, 10.0 + 0.5 * d));
    }

    #[test]
    fn the_unyielded_rate_is_the_end_of_the_plateau() {
        let b = Rheology::Bingham {
            viscosity: 2.0,
            yield_stress: 10.0,
            alpha: 100.0,
        };
        let rate = b.unyielded_rate().expect("Bingham has a plateau");
        assert!(close(rate, 0.05));
        // At the rate the plateau ends; beyond it the yielded branch τ_y/|D| + µ_B.
        assert_eq!(b.viscosity(rate), 200.0);
        assert_eq!(b.viscosity(0.9999 * rate), 200.0);
        let beyond = 1.0001 * rate;
        assert!(close(b.viscosity(beyond), 10.0 / beyond + 2.0));
        let hb = Rheology::HerschelBulkley {
            consistency: 3.0,
            exponent: 0.5,
            yield_stress: 6.0,
            alpha: 100.0,
        };
        let rate = hb.unyielded_rate().expect("Herschel–Bulkley has a plateau");
        assert_eq!(hb.viscosity(rate), 300.0);
        let beyond = 1.0001 * rate;
        assert!(close(
            hb.viscosity(beyond),
            6.0 / beyond + 3.0 / beyond.sqrt()
        ));
        let no_yield = Rheology::Bingham {
            viscosity: 2.0,
            yield_stress: 0.0,
            alpha: 100.0,
        };
        assert_eq!(no_yield.unyielded_rate(), None);
        let papanastasiou = Rheology::Papanastasiou {
            consistency: 1.0,
            exponent: 1.0,
            yield_stress: 1.0,
            growth: 100.0,
        };
        assert_eq!(papanastasiou.unyielded_rate(), None);
    }

    #[test]
    fn bilinear_herschel_bulkley_follows_eq_23() {
        let h = Rheology::HerschelBulkley {
            consistency: 150.0,
            exponent: 0.1,
            yield_stress: 100.0,
            alpha: 100.0,
        };
        assert_eq!(h.viscosity(0.0), 15000.0);
        let d = 3.0;
        assert!(close(h.viscosity(d), 100.0 / d + 150.0 * d.powf(-0.9)));
        // Stress τ_y + K|D|ᴺ above the switch.
        assert!(close(h.viscosity(d) * d, 100.0 + 150.0 * d.powf(0.1)));
        // With N = 1 it is the bilinear Bingham model.
        let as_hb = Rheology::HerschelBulkley {
            consistency: 0.5,
            exponent: 1.0,
            yield_stress: 10.0,
            alpha: 100.0,
        };
        let as_b = Rheology::Bingham {
            viscosity: 0.5,
            yield_stress: 10.0,
            alpha: 100.0,
        };
        for d in [0.0, 0.1, 0.2, 0.3, 1.0, 50.0] {
            assert!(close(as_hb.viscosity(d), as_b.viscosity(d)));
        }
    }

    #[test]
    fn papanastasiou_is_finite_at_rest_and_tends_to_herschel_bulkley() {
        let p = Rheology::Papanastasiou {
            consistency: 1.0,
            exponent: 1.0,
            yield_stress: 0.2,
            growth: 1000.0,
        };
        assert!(close(p.viscosity(0.0), 1.0 + 200.0));
        let d = 10.0;
        assert!(close(p.viscosity(d), 1.0 + 0.2 / d));
    }

    #[test]
    fn the_cap_bounds_every_model() {
        let law = ViscosityLaw {
            rheology: Rheology::PowerLaw {
                consistency: 1.0,
                exponent: 0.5,
            },
            viscosity_max: 100.0,
        };
        assert_eq!(law.viscosity(0.0), 100.0);
        assert_eq!(law.viscosity_bound(), 100.0);
        assert!(close(law.viscosity(1.0), 1.0));
    }

    #[test]
    fn blending_moves_every_parameter_linearly() {
        let dry = Rheology::HerschelBulkley {
            consistency: 150.0,
            exponent: 0.1,
            yield_stress: 100.0,
            alpha: 100.0,
        };
        let wet = Rheology::HerschelBulkley {
            consistency: 750.0,
            exponent: 1.0,
            yield_stress: 1000.0,
            alpha: 100.0,
        };
        let half = dry.blend(&wet, 0.5).unwrap();
        assert_eq!(
            half,
            Rheology::HerschelBulkley {
                consistency: 450.0,
                exponent: 0.55,
                yield_stress: 550.0,
                alpha: 100.0,
            }
        );
        assert_eq!(dry.blend(&wet, 0.0), Some(dry));
        assert_eq!(dry.blend(&wet, 1.0), Some(wet));
        assert_eq!(
            dry.blend(&Rheology::Newtonian { viscosity: 1.0 }, 0.5),
            None
        );
    }
}

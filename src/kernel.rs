//! Quintic spline kernel (Morris 1997) with support 3h, as used by the paper (§2.2, h = 1.3 dx).

use std::f64::consts::PI;

/// The quintic spline W(r, h) and its radial derivative, normalised in D dimensions.
#[derive(Clone, Copy, Debug)]
pub struct Quintic<const D: usize> {
    pub h: f64,
    /// 1/h: the pair list evaluates the kernel for every pair at every fill, and a product
    /// costs a fraction of a division.
    inv_h: f64,
    norm: f64,
    /// F at r → 0 (the second derivative at the origin), taken below `ORIGIN` h.
    f_at_origin: f64,
}

/// Below this many h, F is its limit at the origin.
const ORIGIN: f64 = 1e-12;

impl<const D: usize> Quintic<D> {
    pub fn new(h: f64) -> Self {
        let norm = match D {
            1 => 1.0 / (120.0 * h),
            2 => 7.0 / (478.0 * PI * h * h),
            3 => 1.0 / (120.0 * PI * h * h * h),
            _ => panic!("quintic kernel defined for 1 ≤ D ≤ 3"),
        };
        let mut kernel = Self {
            h,
            inv_h: 1.0 / h,
            norm,
            f_at_origin: 0.0,
        };
        let e = 1e-6 * h;
        kernel.f_at_origin = kernel.dw_dr(e) / e;
        kernel
    }

    /// Radius beyond which W vanishes.
    pub fn support(&self) -> f64 {
        3.0 * self.h
    }

    /// (x⁴, x⁵) of the three spline terms x = max(3 − q, 0), max(2 − q, 0), max(1 − q, 0),
    /// q = r/h, branch-free: which terms vanish varies from pair to pair.
    #[inline]
    fn terms(&self, r: f64) -> [(f64, f64); 3] {
        let q = r * self.inv_h;
        [3.0, 2.0, 1.0].map(|c: f64| {
            let x = (c - q).max(0.0);
            let x2 = x * x;
            let x4 = x2 * x2;
            (x4, x4 * x)
        })
    }

    #[inline]
    fn w_of(&self, [(_, a), (_, b), (_, c)]: [(f64, f64); 3]) -> f64 {
        self.norm * (a - 6.0 * b + 15.0 * c)
    }

    #[inline]
    fn dw_dr_of(&self, [(a, _), (b, _), (c, _)]: [(f64, f64); 3]) -> f64 {
        self.norm * self.inv_h * (-5.0 * a + 30.0 * b - 75.0 * c)
    }

    pub fn w(&self, r: f64) -> f64 {
        self.w_of(self.terms(r))
    }

    /// dW/dr.
    pub fn dw_dr(&self, r: f64) -> f64 {
        self.dw_dr_of(self.terms(r))
    }

    /// F(r) = (1/r) dW/dr, so that ∇_i W_ij = F r_ij. Finite as r → 0.
    pub fn f(&self, r: f64) -> f64 {
        self.w_and_f(r).1
    }

    /// W(r) and F(r) from one evaluation of the spline terms, without a branch (the origin's F
    /// is selected, not branched to), so that a loop over pairs runs several at a time.
    #[inline]
    pub fn w_and_f(&self, r: f64) -> (f64, f64) {
        let t = self.terms(r);
        let f = self.dw_dr_of(t) / r;
        (
            self.w_of(t),
            if r < ORIGIN * self.h {
                self.f_at_origin
            } else {
                f
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalised_in_2d_by_quadrature() {
        let k = Quintic::<2>::new(1.3);
        let n = 400;
        let r_max = k.support();
        let dr = r_max / n as f64;
        let integral: f64 = (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                2.0 * PI * r * k.w(r) * dr
            })
            .sum();
        assert!((integral - 1.0).abs() < 1e-4, "∫W dA = {integral}");
    }

    #[test]
    fn normalised_in_3d_and_1d() {
        let k3 = Quintic::<3>::new(0.7);
        let k1 = Quintic::<1>::new(0.7);
        let n = 2000;
        let dr = k3.support() / n as f64;
        let (mut i3, mut i1) = (0.0, 0.0);
        for i in 0..n {
            let r = (i as f64 + 0.5) * dr;
            i3 += 4.0 * PI * r * r * k3.w(r) * dr;
            i1 += 2.0 * k1.w(r) * dr;
        }
        assert!(
            (i3 - 1.0).abs() < 1e-4 && (i1 - 1.0).abs() < 1e-4,
            "{i3} {i1}"
        );
    }

    #[test]
    fn derivative_matches_finite_difference_and_vanishes_at_support() {
        let k = Quintic::<2>::new(1.0);
        for &r in &[0.3, 0.99, 1.5, 2.2, 2.9] {
            let e = 1e-6;
            let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
            assert!((fd - k.dw_dr(r)).abs() < 1e-7, "r={r}");
        }
        assert_eq!(k.w(3.0), 0.0);
        assert_eq!(k.dw_dr(3.0), 0.0);
        assert!(k.f(0.0).is_finite() && k.f(0.0) < 0.0);
    }

    #[test]
    fn f_near_the_origin_meets_its_limit() {
        let k = Quintic::<2>::new(0.01);
        // Below the threshold F is the limit; just above it, the quotient agrees with it to
        // its cancellation (the spline terms' O(1) parts cancel in dW/dr as r → 0).
        let (below, above) = (k.f(0.5 * ORIGIN * k.h), k.f(2.0 * ORIGIN * k.h));
        assert_eq!(below, k.f(0.0));
        assert!(((above - below) / below).abs() < 1e-3, "{above} {below}");
        let (w, f) = k.w_and_f(0.0);
        assert!(w.is_finite() && f.is_finite() && f < 0.0);
    }

    #[test]
    fn ratio_at_one_spacing() {
        let dx = 1.0;
        let k = Quintic::<2>::new(1.3 * dx);
        assert!((k.w(dx) / k.w(0.0) - 0.5804).abs() < 1e-4);
    }
}

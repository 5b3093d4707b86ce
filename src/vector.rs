//! `Vector<D>`: a small fixed-size vector over `f64`, generic over the spatial dimension, and
//! `Matrix<D>` for the kernel-gradient correction. 2D is validated; 3D uses the same code.

use std::ops::{Add, AddAssign, Div, Index, IndexMut, Mul, Neg, Sub, SubAssign};

#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(transparent)]
pub struct Vector<const D: usize>(pub [f64; D]);

// Safety: a transparent wrapper around `[f64; D]`, which is Pod.
unsafe impl<const D: usize> bytemuck::Zeroable for Vector<D> {}
unsafe impl<const D: usize> bytemuck::Pod for Vector<D> {}

impl<const D: usize> Default for Vector<D> {
    fn default() -> Self {
        Self::zero()
    }
}

impl<const D: usize> Vector<D> {
    pub const fn zero() -> Self {
        Vector([0.0; D])
    }
    pub fn splat(v: f64) -> Self {
        Vector([v; D])
    }
    pub fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Vector(std::array::from_fn(f))
    }
    pub fn dot(&self, o: &Self) -> f64 {
        let mut s = 0.0;
        for k in 0..D {
            s += self.0[k] * o.0[k];
        }
        s
    }
    pub fn norm_squared(&self) -> f64 {
        self.dot(self)
    }
    pub fn norm(&self) -> f64 {
        self.norm_squared().sqrt()
    }
    /// Unit vector, or zero for a (near-)zero vector.
    pub fn normalized_or_zero(&self) -> Self {
        let n = self.norm();
        if n > 1e-300 { *self / n } else { Self::zero() }
    }
    pub fn outer(&self, o: &Self) -> Matrix<D> {
        Matrix(std::array::from_fn(|r| {
            std::array::from_fn(|c| self.0[r] * o.0[c])
        }))
    }
    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }
}

impl<const D: usize> Index<usize> for Vector<D> {
    type Output = f64;
    fn index(&self, k: usize) -> &f64 {
        &self.0[k]
    }
}
impl<const D: usize> IndexMut<usize> for Vector<D> {
    fn index_mut(&mut self, k: usize) -> &mut f64 {
        &mut self.0[k]
    }
}
impl<const D: usize> Add for Vector<D> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Vector(std::array::from_fn(|k| self.0[k] + o.0[k]))
    }
}
impl<const D: usize> Sub for Vector<D> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Vector(std::array::from_fn(|k| self.0[k] - o.0[k]))
    }
}
impl<const D: usize> Neg for Vector<D> {
    type Output = Self;
    fn neg(self) -> Self {
        Vector(std::array::from_fn(|k| -self.0[k]))
    }
}
impl<const D: usize> Mul<f64> for Vector<D> {
    type Output = Self;
    fn mul(self, s: f64) -> Self {
        Vector(std::array::from_fn(|k| self.0[k] * s))
    }
}
impl<const D: usize> Div<f64> for Vector<D> {
    type Output = Self;
    fn div(self, s: f64) -> Self {
        Vector(std::array::from_fn(|k| self.0[k] / s))
    }
}
impl<const D: usize> AddAssign for Vector<D> {
    fn add_assign(&mut self, o: Self) {
        for k in 0..D {
            self.0[k] += o.0[k];
        }
    }
}
impl<const D: usize> SubAssign for Vector<D> {
    fn sub_assign(&mut self, o: Self) {
        for k in 0..D {
            self.0[k] -= o.0[k];
        }
    }
}

/// Row-major D×D matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Matrix<const D: usize>(pub [[f64; D]; D]);

impl<const D: usize> Default for Matrix<D> {
    fn default() -> Self {
        Self::zero()
    }
}

impl<const D: usize> Matrix<D> {
    pub const fn zero() -> Self {
        Matrix([[0.0; D]; D])
    }
    pub fn identity() -> Self {
        Matrix(std::array::from_fn(|r| {
            std::array::from_fn(|c| if r == c { 1.0 } else { 0.0 })
        }))
    }
    pub fn mul_vec(&self, v: &Vector<D>) -> Vector<D> {
        Vector(std::array::from_fn(|r| {
            let mut s = 0.0;
            for c in 0..D {
                s += self.0[r][c] * v.0[c];
            }
            s
        }))
    }
    pub fn scale(&self, s: f64) -> Self {
        Matrix(std::array::from_fn(|r| {
            std::array::from_fn(|c| self.0[r][c] * s)
        }))
    }
    pub fn add(&self, o: &Self) -> Self {
        Matrix(std::array::from_fn(|r| {
            std::array::from_fn(|c| self.0[r][c] + o.0[r][c])
        }))
    }
    pub fn determinant(&self) -> f64 {
        let m = &self.0;
        match D {
            1 => m[0][0],
            2 => m[0][0] * m[1][1] - m[0][1] * m[1][0],
            3 => {
                m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                    - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                    + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
            }
            _ => unimplemented!("determinant for D > 3"),
        }
    }
    /// Inverse by cofactors (D ≤ 3); `None` when singular.
    pub fn inverse(&self) -> Option<Self> {
        let det = self.determinant();
        if !det.is_finite() || det.abs() < 1e-300 {
            return None;
        }
        let m = &self.0;
        let mut inv = Matrix::zero();
        match D {
            1 => inv.0[0][0] = 1.0 / m[0][0],
            2 => {
                inv.0[0][0] = m[1][1] / det;
                inv.0[0][1] = -m[0][1] / det;
                inv.0[1][0] = -m[1][0] / det;
                inv.0[1][1] = m[0][0] / det;
            }
            3 => {
                for r in 0..3 {
                    for c in 0..3 {
                        let (r1, r2) = ((c + 1) % 3, (c + 2) % 3);
                        let (c1, c2) = ((r + 1) % 3, (r + 2) % 3);
                        inv.0[r][c] = (m[r1][c1] * m[r2][c2] - m[r1][c2] * m[r2][c1]) / det;
                    }
                }
            }
            _ => unimplemented!("inverse for D > 3"),
        }
        Some(inv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_times_matrix_is_identity_2d_and_3d() {
        let m2 = Matrix([[2.0, 1.0], [0.5, 3.0]]);
        let p2 = m2.inverse().unwrap();
        let v = Vector([1.0, -2.0]);
        let back = m2.mul_vec(&p2.mul_vec(&v));
        assert!((back - v).norm() < 1e-14);
        let m3 = Matrix([[2.0, 1.0, 0.0], [0.5, 3.0, 1.0], [0.0, 1.0, 4.0]]);
        let p3 = m3.inverse().unwrap();
        let v3 = Vector([1.0, -2.0, 0.5]);
        let back3 = m3.mul_vec(&p3.mul_vec(&v3));
        assert!((back3 - v3).norm() < 1e-14);
        assert!(Matrix([[1.0, 2.0], [2.0, 4.0]]).inverse().is_none());
    }

    #[test]
    fn dot_norm_outer() {
        let a = Vector([3.0, 4.0]);
        assert_eq!(a.norm(), 5.0);
        assert_eq!(a.outer(&Vector([1.0, 0.0])).0, [[3.0, 0.0], [4.0, 0.0]]);
        assert_eq!(Vector::<2>::zero().normalized_or_zero(), Vector::zero());
    }
}

//! The box the particles live in: its periodic axes, the minimum image and wrapping.

use crate::vector::Vector;

/// The box particles live in, with optional periodic axes.
#[derive(Clone, Copy, Debug)]
pub struct Domain<const D: usize> {
    pub min: Vector<D>,
    pub max: Vector<D>,
    pub periodic: [bool; D],
}

impl<const D: usize> Domain<D> {
    pub fn length(&self) -> Vector<D> {
        self.max - self.min
    }

    /// r_a − r_b, by the minimum image along periodic axes.
    #[inline]
    pub fn displacement(&self, a: &Vector<D>, b: &Vector<D>) -> Vector<D> {
        let mut d = *a - *b;
        for k in 0..D {
            if self.periodic[k] {
                let l = self.max[k] - self.min[k];
                if d[k] > 0.5 * l {
                    d[k] -= l;
                } else if d[k] < -0.5 * l {
                    d[k] += l;
                }
            }
        }
        d
    }

    /// Maps a position back into the box along periodic axes.
    #[inline]
    pub fn wrap(&self, p: &mut Vector<D>) {
        for k in 0..D {
            if self.periodic[k] {
                let l = self.max[k] - self.min[k];
                while p[k] < self.min[k] {
                    p[k] += l;
                }
                while p[k] >= self.max[k] {
                    p[k] -= l;
                }
            }
        }
    }

    pub fn contains(&self, p: &Vector<D>) -> bool {
        (0..D).all(|k| p[k] >= self.min[k] && p[k] <= self.max[k])
    }
}

/// A particle outside the domain box (only possible along non-periodic axes).
#[derive(Debug, Clone, thiserror::Error)]
#[error("particle {index} at {position:?} is outside the domain box")]
pub struct OutsideDomain {
    pub index: usize,
    pub position: Vec<f64>,
}

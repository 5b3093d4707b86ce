//! Vector kernels on rayon. Reductions sum fixed-size chunks and then add the partial sums in
//! order, so results do not depend on the thread count or on scheduling.

use rayon::prelude::*;

/// Elements per block of a reduction; fixed so the summation order is fixed. Small enough that
/// the 7,000 unknowns of the Lituya PPE make 28 blocks, which two threads share within 4 %
/// (with 1,024 they made 7, split 4 to 3).
pub const BLOCK: usize = 256;

pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    let partial: Vec<f64> = a
        .par_chunks(BLOCK)
        .zip(b.par_chunks(BLOCK))
        .map(|(x, y)| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>())
        .collect();
    partial.iter().sum()
}

/// The sums of per-block partial sums, added in block order.
pub fn in_order<const K: usize>(partials: &[[f64; K]]) -> [f64; K] {
    partials.iter().fold([0.0; K], |mut total, part| {
        for (t, p) in total.iter_mut().zip(part) {
            *t += p;
        }
        total
    })
}

pub fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// Sum of a slice, chunked like `dot`.
pub fn sum(a: &[f64]) -> f64 {
    let partial: Vec<f64> = a.par_chunks(BLOCK).map(|x| x.iter().sum::<f64>()).collect();
    partial.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reductions_do_not_depend_on_thread_count() {
        let a: Vec<f64> = (0..100_003)
            .map(|i| ((i * 37) % 101) as f64 * 1e-3 + 1.0 / (i + 1) as f64)
            .collect();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let three = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let d1 = one.install(|| dot(&a, &a));
        let d3 = three.install(|| dot(&a, &a));
        assert_eq!(d1.to_bits(), d3.to_bits());
        assert_eq!(
            one.install(|| sum(&a)).to_bits(),
            three.install(|| sum(&a)).to_bits()
        );
    }
}

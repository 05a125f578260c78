//! Symmetric positive definite pentadiagonal systems: an `L D L^T` factorization
//! (L unit lower triangular with two subdiagonals) and solves, both O(n) with no
//! allocation after the first factorization of a given size.
//!
//! Why hand-written rather than faer's sparse Cholesky: the smoother factors one
//! pentadiagonal matrix per value of its multiplier and solves a few right-hand
//! sides with it; a band this narrow has nothing for a general sparse solver to
//! exploit (no fill-reducing ordering helps, the supernodes are trivial), and
//! `benches/smoother.rs` measures the difference (group `pentadiagonal-solve`).

/// The factorization failed: pivot `index` (0-based) was not positive (or not
/// finite), so the matrix is not (numerically) positive definite.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("pentadiagonal matrix not positive definite: pivot {index} is {pivot}")]
pub struct NotPositiveDefinite {
    /// Row of the failed pivot.
    pub index: usize,
    /// Its value.
    pub pivot: f64,
}

/// `A = L D L^T` of a symmetric pentadiagonal matrix `A` (dimension n).
///
/// Storage: `l1[i] = L[i][i-1]`, `l2[i] = L[i][i-2]`, `dinv[i] = 1 / D[i]`.
#[derive(Debug, Clone, Default)]
pub struct PentaLdl {
    l1: Vec<f64>,
    l2: Vec<f64>,
    dinv: Vec<f64>,
}

impl PentaLdl {
    /// An empty factorization (call [`PentaLdl::factor`] before solving).
    pub fn new() -> Self {
        Self::default()
    }

    /// Dimension of the last factored matrix.
    pub fn dim(&self) -> usize {
        self.dinv.len()
    }

    /// Factors the matrix given by its bands: `a0` the diagonal (length n),
    /// `a1[i] = A[i+1][i]` (length n-1), `a2[i] = A[i+2][i]` (length n-2; shorter
    /// slices are read as zeros, longer ones are truncated).
    pub fn factor(
        &mut self,
        a0: &[f64],
        a1: &[f64],
        a2: &[f64],
    ) -> Result<(), NotPositiveDefinite> {
        self.factor_with(a0.len(), |i| {
            let c1 = if i >= 1 {
                a1.get(i - 1).copied().unwrap_or(0.0)
            } else {
                0.0
            };
            let c2 = if i >= 2 {
                a2.get(i - 2).copied().unwrap_or(0.0)
            } else {
                0.0
            };
            (a0[i], c1, c2)
        })
    }

    /// Factors the matrix whose row `i` is given by `row(i) = (A[i][i], A[i][i-1],
    /// A[i][i-2])` (entries left of column 0 are ignored). Lets the caller form
    /// `R + lambda M` on the fly without storing it.
    #[inline]
    pub fn factor_with(
        &mut self,
        n: usize,
        mut row: impl FnMut(usize) -> (f64, f64, f64),
    ) -> Result<(), NotPositiveDefinite> {
        self.l1.resize(n, 0.0);
        self.l2.resize(n, 0.0);
        self.dinv.resize(n, 0.0);
        if n == 0 {
            return Ok(());
        }
        let fail = |index: usize, pivot: f64| Err(NotPositiveDefinite { index, pivot });
        // Row 0.
        let (c0, _, _) = row(0);
        let d0 = c0;
        if !(d0 > 0.0 && d0.is_finite()) {
            return fail(0, d0);
        }
        self.l1[0] = 0.0;
        self.l2[0] = 0.0;
        self.dinv[0] = 1.0 / d0;
        if n == 1 {
            return Ok(());
        }
        // Row 1.
        let (c0, c1, _) = row(1);
        let l1 = c1 * self.dinv[0];
        let d1 = c0 - l1 * l1 * d0;
        if !(d1 > 0.0 && d1.is_finite()) {
            return fail(1, d1);
        }
        self.l1[1] = l1;
        self.l2[1] = 0.0;
        self.dinv[1] = 1.0 / d1;
        // Rows 2..n, carrying the last two pivots and L[i-1][i-2] in registers.
        let (mut dm2, mut dm1, mut l1m1) = (d0, d1, l1);
        let (mut im2, mut im1) = (self.dinv[0], self.dinv[1]);
        let l1s = &mut self.l1[2..n];
        let l2s = &mut self.l2[2..n];
        let dinvs = &mut self.dinv[2..n];
        for (j, ((l1o, l2o), dio)) in l1s
            .iter_mut()
            .zip(l2s.iter_mut())
            .zip(dinvs.iter_mut())
            .enumerate()
        {
            let i = j + 2;
            let (c0, c1, c2) = row(i);
            let l2 = c2 * im2;
            let l1 = (c1 - l2 * dm2 * l1m1) * im1;
            let d = c0 - l1 * l1 * dm1 - l2 * l2 * dm2;
            if !(d > 0.0 && d.is_finite()) {
                return fail(i, d);
            }
            let di = 1.0 / d;
            *l1o = l1;
            *l2o = l2;
            *dio = di;
            dm2 = dm1;
            dm1 = d;
            im2 = im1;
            im1 = di;
            l1m1 = l1;
        }
        Ok(())
    }

    /// Solves `A x = b` in place (`x` holds b on entry, x on exit; length must be
    /// the factored dimension, else nothing happens and `false` is returned).
    #[inline]
    pub fn solve_in_place(&self, x: &mut [f64]) -> bool {
        let n = self.dinv.len();
        if x.len() != n {
            return false;
        }
        if n == 0 {
            return true;
        }
        let (l1, l2, dinv) = (&self.l1[..n], &self.l2[..n], &self.dinv[..n]);
        // Forward: L y = b.
        if n >= 2 {
            x[1] -= l1[1] * x[0];
        }
        let (mut xm2, mut xm1) = (x[0], if n >= 2 { x[1] } else { 0.0 });
        for i in 2..n {
            let xi = x[i] - l1[i] * xm1 - l2[i] * xm2;
            x[i] = xi;
            xm2 = xm1;
            xm1 = xi;
        }
        // Backward: L^T x = D^{-1} y.
        let mut xp1 = 0.0; // x[i+1]
        let mut xp2 = 0.0; // x[i+2]
        let mut lp1 = 0.0; // l1[i+1]
        let mut lp2 = 0.0; // l2[i+2]
        for i in (0..n).rev() {
            let xi = x[i] * dinv[i] - lp1 * xp1 - lp2 * xp2;
            x[i] = xi;
            xp2 = xp1;
            xp1 = xi;
            lp2 = if i + 1 < n { l2[i + 1] } else { 0.0 };
            lp1 = l1[i];
        }
        true
    }

    /// Solves `A x_j = b_j` in place for several right-hand sides stored one
    /// after another in `x` (block j is `x[j n .. (j+1) n]`, holding b_j on
    /// entry), stepping through them in lockstep so that the independent
    /// recurrences overlap in the CPU; no allocation. Returns `false` (and does
    /// nothing) if `x.len()` is not a multiple of the factored dimension.
    /// Bit-for-bit the same as solving each block with [`PentaLdl::solve_in_place`].
    pub fn solve_blocks_in_place(&self, x: &mut [f64]) -> bool {
        let n = self.dinv.len();
        if n == 0 {
            return x.is_empty();
        }
        if !x.len().is_multiple_of(n) {
            return false;
        }
        let m = x.len() / n;
        if m == 1 {
            return self.solve_in_place(x);
        }
        let (l1, l2, dinv) = (&self.l1[..n], &self.l2[..n], &self.dinv[..n]);
        if n >= 2 {
            for xj in x.chunks_exact_mut(n) {
                xj[1] -= l1[1] * xj[0];
            }
        }
        for i in 2..n {
            let (a, b) = (l1[i], l2[i]);
            for xj in x.chunks_exact_mut(n) {
                let w = &mut xj[i - 2..=i];
                w[2] = w[2] - a * w[1] - b * w[0];
            }
        }
        for xj in x.chunks_exact_mut(n) {
            xj[n - 1] *= dinv[n - 1];
        }
        if n >= 2 {
            let a = l1[n - 1];
            for xj in x.chunks_exact_mut(n) {
                xj[n - 2] = xj[n - 2] * dinv[n - 2] - a * xj[n - 1];
            }
        }
        for i in (0..n.saturating_sub(2)).rev() {
            let (d, a, b) = (dinv[i], l1[i + 1], l2[i + 2]);
            for xj in x.chunks_exact_mut(n) {
                let w = &mut xj[i..i + 3];
                w[0] = w[0] * d - a * w[1] - b * w[2];
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dense check: random SPD pentadiagonal matrices, solve, multiply back.
    #[test]
    fn solves_random_spd_pentadiagonal() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for n in [1usize, 2, 3, 4, 5, 9, 50] {
            let a1: Vec<f64> = (0..n.saturating_sub(1))
                .map(|_| rng.random_range(-1.0..1.0))
                .collect();
            let a2: Vec<f64> = (0..n.saturating_sub(2))
                .map(|_| rng.random_range(-1.0..1.0))
                .collect();
            // Diagonally dominant => SPD.
            let a0: Vec<f64> = (0..n).map(|_| 4.5 + rng.random_range(0.0..1.0)).collect();
            let b: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut ldl = PentaLdl::new();
            ldl.factor(&a0, &a1, &a2).unwrap();
            let mut x = b.clone();
            assert!(ldl.solve_in_place(&mut x));
            for i in 0..n {
                let mut ax = a0[i] * x[i];
                if i >= 1 {
                    ax += a1[i - 1] * x[i - 1];
                }
                if i >= 2 {
                    ax += a2[i - 2] * x[i - 2];
                }
                if i + 1 < n {
                    ax += a1[i] * x[i + 1];
                }
                if i + 2 < n {
                    ax += a2[i] * x[i + 2];
                }
                assert!((ax - b[i]).abs() < 1e-13, "n={n} row {i}: {ax} vs {}", b[i]);
            }
        }
    }

    #[test]
    fn many_right_hand_sides_match_single_solves() {
        let n = 37;
        let a0: Vec<f64> = (0..n).map(|i| 6.0 + (i % 3) as f64).collect();
        let a1: Vec<f64> = (0..n - 1).map(|i| -1.0 - 0.1 * (i % 5) as f64).collect();
        let a2: Vec<f64> = (0..n - 2).map(|i| 0.5 + 0.05 * (i % 7) as f64).collect();
        let mut ldl = PentaLdl::new();
        ldl.factor(&a0, &a1, &a2).unwrap();
        let bs: Vec<Vec<f64>> = (0..4)
            .map(|j| {
                (0..n)
                    .map(|i| ((i * 31 + j * 17) % 13) as f64 - 6.0)
                    .collect()
            })
            .collect();
        let mut flat: Vec<f64> = bs.concat();
        assert!(ldl.solve_blocks_in_place(&mut flat));
        let many: Vec<Vec<f64>> = flat.chunks(n).map(|c| c.to_vec()).collect();
        for (b, x) in bs.iter().zip(&many) {
            let mut y = b.clone();
            ldl.solve_in_place(&mut y);
            assert_eq!(&y, x);
        }
    }

    #[test]
    fn rejects_indefinite() {
        let mut ldl = PentaLdl::new();
        let e = ldl
            .factor(&[1.0, 1.0, 1.0], &[2.0, 0.0], &[0.0])
            .unwrap_err();
        assert_eq!(e.index, 1);
        assert!(e.pivot < 0.0);
    }
}

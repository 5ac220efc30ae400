//! A block-tridiagonal system of 3×3 blocks solved by Gaussian elimination with partial
//! pivoting in band form: the stable counterpart of the chain's block elimination, which takes
//! each diagonal block as its pivot and loses every digit where one is nearly singular.

type M3 = [[f64; 3]; 3];

/// Rows below (and columns above) the diagonal a 3×3 block-tridiagonal matrix reaches.
const KL: usize = 5;
const KU: usize = 5;
/// Each row's stored columns: from `i − KL` to `i + KL + KU` (row swaps widen the upper band).
const WIDTH: usize = 2 * KL + KU + 1;

/// The LU factors of a band matrix with partial pivoting (`P A = L U`).
#[derive(Clone, Default)]
pub struct BandLu {
    n: usize,
    /// Row `i`'s entries at columns `i − KL ..= i + KL + KU`, row-major: `U` on and above the
    /// diagonal, the multipliers of `L` below it.
    a: Vec<f64>,
    /// The row swapped with row `k` at step `k`.
    swaps: Vec<usize>,
}

impl BandLu {
    fn at(&self, i: usize, j: usize) -> usize {
        i * WIDTH + j + KL - i
    }

    /// Factors the matrix with diagonal blocks `diagonal[p]` and blocks `lower[p]` (rows of
    /// point `p + 1`, columns of point `p`) and their transposes above; false if singular.
    pub fn factor(&mut self, diagonal: &[M3], lower: &[M3]) -> bool {
        let n = 3 * diagonal.len();
        self.n = n;
        self.a.clear();
        self.a.resize(n * WIDTH, 0.0);
        self.swaps.clear();
        self.swaps.resize(n, 0);
        for (p, d) in diagonal.iter().enumerate() {
            for (r, row) in d.iter().enumerate() {
                for (c, &v) in row.iter().enumerate() {
                    let k = self.at(3 * p + r, 3 * p + c);
                    self.a[k] = v;
                }
            }
        }
        for (p, l) in lower.iter().enumerate() {
            for (r, row) in l.iter().enumerate() {
                for (c, &v) in row.iter().enumerate() {
                    let (i, j) = (3 * (p + 1) + r, 3 * p + c);
                    let (below, above) = (self.at(i, j), self.at(j, i));
                    self.a[below] = v;
                    self.a[above] = v;
                }
            }
        }
        for k in 0..n {
            let last = (k + KL).min(n - 1);
            let mut p = k;
            for i in k + 1..=last {
                if self.a[self.at(i, k)].abs() > self.a[self.at(p, k)].abs() {
                    p = i;
                }
            }
            let pivot = self.a[self.at(p, k)];
            if pivot == 0.0 || !pivot.is_finite() {
                return false;
            }
            self.swaps[k] = p;
            let right = (k + KL + KU).min(n - 1);
            if p != k {
                for j in k..=right {
                    let (x, y) = (self.at(k, j), self.at(p, j));
                    self.a.swap(x, y);
                }
            }
            for i in k + 1..=last {
                let ik = self.at(i, k);
                let l = self.a[ik] / pivot;
                self.a[ik] = l;
                if l != 0.0 {
                    let (row_k, row_i) = (self.at(k, k + 1), self.at(i, k + 1));
                    for t in 0..right - k {
                        self.a[row_i + t] -= l * self.a[row_k + t];
                    }
                }
            }
        }
        true
    }

    /// Solves `A x = b` in place.
    pub fn solve(&self, b: &mut [f64]) {
        let n = self.n;
        for k in 0..n {
            let p = self.swaps[k];
            b.swap(k, p);
            let last = (k + KL).min(n - 1);
            for i in k + 1..=last {
                b[i] -= self.a[self.at(i, k)] * b[k];
            }
        }
        for k in (0..n).rev() {
            let right = (k + KL + KU).min(n - 1);
            let row = &self.a[self.at(k, k)..=self.at(k, right)];
            let v = b[k]
                - row[1..]
                    .iter()
                    .zip(&b[k + 1..=right])
                    .map(|(a, x)| a * x)
                    .sum::<f64>();
            b[k] = v / row[0];
        }
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // dense matrices, indexed as in their formulas
mod tests {
    use super::*;

    /// Dense Gaussian elimination with complete pivoting, the reference.
    fn dense_solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
        let n = b.len();
        let mut order: Vec<usize> = (0..n).collect();
        for k in 0..n {
            let (mut pi, mut pj) = (k, k);
            for i in k..n {
                for j in k..n {
                    if a[i][j].abs() > a[pi][pj].abs() {
                        (pi, pj) = (i, j);
                    }
                }
            }
            a.swap(k, pi);
            b.swap(k, pi);
            a.iter_mut().for_each(|row| row.swap(k, pj));
            order.swap(k, pj);
            for i in k + 1..n {
                let l = a[i][k] / a[k][k];
                for j in k..n {
                    a[i][j] -= l * a[k][j];
                }
                b[i] -= l * b[k];
            }
        }
        let mut x = vec![0.0; n];
        for k in (0..n).rev() {
            let v = b[k] - (k + 1..n).map(|j| a[k][j] * x[j]).sum::<f64>();
            x[k] = v / a[k][k];
        }
        let mut out = vec![0.0; n];
        for (k, &j) in order.iter().enumerate() {
            out[j] = x[k];
        }
        out
    }

    /// Symmetric block-tridiagonal systems whose diagonal blocks are singular one in three
    /// (no elimination without pivoting solves them) agree with a dense solve.
    #[test]
    fn solves_block_tridiagonal_systems_that_need_pivoting() {
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for points in [1, 2, 3, 7, 20] {
            let mut diagonal = vec![[[0.0; 3]; 3]; points];
            for (p, d) in diagonal.iter_mut().enumerate() {
                for r in 0..3 {
                    for c in 0..=r {
                        let v = if p % 3 == 1 && r < 2 && c < 2 {
                            0.0
                        } else {
                            rnd()
                        };
                        d[r][c] = v;
                        d[c][r] = v;
                    }
                }
            }
            let lower: Vec<M3> = (1..points)
                .map(|_| std::array::from_fn(|_| std::array::from_fn(|_| rnd())))
                .collect();
            let n = 3 * points;
            let mut dense = vec![vec![0.0; n]; n];
            for (p, d) in diagonal.iter().enumerate() {
                for r in 0..3 {
                    for c in 0..3 {
                        dense[3 * p + r][3 * p + c] = d[r][c];
                    }
                }
            }
            for (p, l) in lower.iter().enumerate() {
                for r in 0..3 {
                    for c in 0..3 {
                        dense[3 * (p + 1) + r][3 * p + c] = l[r][c];
                        dense[3 * p + c][3 * (p + 1) + r] = l[r][c];
                    }
                }
            }
            let b: Vec<f64> = (0..n).map(|_| rnd()).collect();
            let expected = dense_solve(dense, b.clone());
            let mut lu = BandLu::default();
            assert!(lu.factor(&diagonal, &lower));
            let mut x = b;
            lu.solve(&mut x);
            let scale = expected.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for (got, want) in x.iter().zip(&expected) {
                assert!(
                    (got - want).abs() <= 1e-10 * scale,
                    "{points}: {got} {want}"
                );
            }
        }
    }

    #[test]
    fn a_singular_system_is_reported() {
        let diagonal = [[[1.0, 2.0, 0.0], [2.0, 4.0, 0.0], [0.0, 0.0, 1.0]]];
        assert!(!BandLu::default().factor(&diagonal, &[]));
    }
}

//! The dense LU factorization with partial pivoting that the implicit solver's Newton iteration
//! solves with: the iteration matrix I - c J of a Model Exchange FMU, small (its continuous states)
//! and factorized again only when the step size or the Jacobian changes.

/// `A = P L U` of a square matrix, kept factorized in place (row-major).
#[derive(Debug, Clone, Default)]
pub struct Lu {
    n: usize,
    /// L below the diagonal (unit diagonal implied), U on and above it.
    factors: Vec<f64>,
    /// Row `i` of the factorization is row `pivots[i]` of A.
    pivots: Vec<usize>,
}

impl Lu {
    /// The factorization of the `n` x `n` row-major matrix `a` (consumed into the factors), or
    /// `None` where a pivot is zero or not finite (the matrix is singular to working precision).
    pub fn factorize(n: usize, mut a: Vec<f64>) -> Option<Lu> {
        debug_assert_eq!(a.len(), n * n);
        if a.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let mut pivots: Vec<usize> = (0..n).collect();
        for k in 0..n {
            let (p, largest) = (k..n)
                .map(|i| (i, a[i * n + k].abs()))
                .fold((k, -1.0), |best, c| if c.1 > best.1 { c } else { best });
            // Entries are finite (checked above): no pivot is zero only where the column is.
            if largest <= 0.0 {
                return None;
            }
            if p != k {
                for j in 0..n {
                    a.swap(k * n + j, p * n + j);
                }
                pivots.swap(k, p);
            }
            let pivot = a[k * n + k];
            for i in k + 1..n {
                let l = a[i * n + k] / pivot;
                a[i * n + k] = l;
                if l != 0.0 {
                    for j in k + 1..n {
                        a[i * n + j] -= l * a[k * n + j];
                    }
                }
            }
        }
        Some(Lu {
            n,
            factors: a,
            pivots,
        })
    }

    /// `x` = A^-1 `b`, with `x` as scratch of the same length.
    pub fn solve(&self, b: &[f64], x: &mut [f64]) {
        let (n, a) = (self.n, &self.factors);
        for (i, xi) in x.iter_mut().enumerate() {
            *xi = b[self.pivots[i]];
        }
        for i in 0..n {
            let s: f64 = (0..i).map(|j| a[i * n + j] * x[j]).sum();
            x[i] -= s;
        }
        for i in (0..n).rev() {
            let s: f64 = (i + 1..n).map(|j| a[i * n + j] * x[j]).sum();
            x[i] = (x[i] - s) / a[i * n + i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_with_pivoting() {
        // The first pivot is zero: only a row exchange makes it solvable.
        let a = vec![0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        let lu = Lu::factorize(3, a.clone()).unwrap();
        let x_true = [1.0, -2.0, 0.5];
        let b: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|j| a[i * 3 + j] * x_true[j]).sum())
            .collect();
        let mut x = [0.0; 3];
        lu.solve(&b, &mut x);
        for (x, t) in x.iter().zip(x_true) {
            assert!((x - t).abs() < 1e-14, "{x} against {t}");
        }
    }

    #[test]
    fn a_singular_matrix_has_no_factorization() {
        assert!(Lu::factorize(2, vec![1.0, 2.0, 2.0, 4.0]).is_none());
        assert!(Lu::factorize(1, vec![f64::NAN]).is_none());
        assert!(Lu::factorize(0, Vec::new()).is_some());
    }
}

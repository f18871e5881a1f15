use super::*;
use std::time::{Duration, Instant};

/// The textbook dense elimination (every product, zeros included) and its solve: what the
/// sparse-row factorization must reproduce exactly.
fn dense_solution(n: usize, mut a: Vec<f64>, b: &[f64]) -> Vec<f64> {
    let mut p: Vec<usize> = (0..n).collect();
    for k in 0..n {
        let (q, _) = (k..n)
            .map(|i| (i, a[i * n + k].abs()))
            .fold((k, -1.0), |best, c| if c.1 > best.1 { c } else { best });
        for j in 0..n {
            a.swap(k * n + j, q * n + j);
        }
        p.swap(k, q);
        for i in k + 1..n {
            let l = a[i * n + k] / a[k * n + k];
            a[i * n + k] = l;
            for j in k + 1..n {
                a[i * n + j] -= l * a[k * n + j];
            }
        }
    }
    let mut x: Vec<f64> = p.iter().map(|&i| b[i]).collect();
    for i in 0..n {
        let s: f64 = (0..i).map(|j| a[i * n + j] * x[j]).sum();
        x[i] -= s;
    }
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|j| a[i * n + j] * x[j]).sum();
        x[i] = (x[i] - s) / a[i * n + i];
    }
    x
}

/// A deterministic stream of numbers in [-1, 1).
struct Numbers(u64);

impl Numbers {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// I - c J for a J whose entries are nonzero with probability `density` (and on the band
/// `band` around the diagonal), as the BDF iteration builds it.
fn iteration_matrix(n: usize, density: f64, band: usize, numbers: &mut Numbers) -> Vec<f64> {
    let mut m = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            let on_band = i.abs_diff(j) <= band;
            if on_band || (numbers.next() + 1.0) / 2.0 < density {
                m[i * n + j] = -0.3 * numbers.next();
            }
        }
        m[i * n + i] += 1.0;
    }
    m
}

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

#[test]
fn sparse_rows_give_the_dense_elimination_bit_for_bit() {
    let mut numbers = Numbers(7);
    for (n, density, band) in [
        (1, 0.0, 0),
        (5, 1.0, 0),
        (30, 0.1, 1),
        (60, 0.02, 0),
        (40, 0.5, 3),
    ] {
        let m = iteration_matrix(n, density, band, &mut numbers);
        let b: Vec<f64> = (0..n).map(|_| numbers.next()).collect();
        let lu = Lu::factorize(n, m.clone()).unwrap();
        let mut x = vec![0.0; n];
        lu.solve(&b, &mut x);
        assert_eq!(x, dense_solution(n, m, &b), "n = {n}, density {density}");
    }
}

#[test]
fn a_banded_matrix_keeps_its_band_in_the_factors() {
    let n = 1500;
    let m = iteration_matrix(n, 0.0, 1, &mut Numbers(3));
    let lu = Lu::factorize(n, m).unwrap();
    // Tridiagonal, diagonally dominant: no pivoting, no fill-in.
    assert_eq!(lu.nonzeros(), 3 * n - 2);
}

/// `cargo test -p cosim --release solver::lu::tests::factorization_cost -- --ignored --nocapture`:
/// the factorization against the dense elimination on a tridiagonal and a 5 % dense matrix of
/// 1,500 states, medians of rounds taken in turn.
#[test]
#[ignore]
fn factorization_cost() {
    let n = 1500;
    for (name, density, band) in [("tridiagonal", 0.0, 1), ("5 % dense", 0.05, 0)] {
        let m = iteration_matrix(n, density, band, &mut Numbers(11));
        let b = vec![1.0; n];
        let (mut ours, mut dense) = (Vec::new(), Vec::new());
        for _ in 0..3 {
            let start = Instant::now();
            let lu = Lu::factorize(n, m.clone()).unwrap();
            let mut x = vec![0.0; n];
            lu.solve(&b, &mut x);
            ours.push(start.elapsed());
            let start = Instant::now();
            std::hint::black_box(dense_solution(n, m.clone(), &b));
            dense.push(start.elapsed());
        }
        let median = |v: &mut Vec<Duration>| {
            v.sort();
            v[v.len() / 2]
        };
        let (o, d) = (median(&mut ours), median(&mut dense));
        println!(
            "{name}, n = {n}: factorize + solve {o:?}, dense elimination {d:?} ({:.0}x)",
            d.as_secs_f64() / o.as_secs_f64()
        );
    }
}

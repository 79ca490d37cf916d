//! Dense LU with partial pivoting for the small systems (n <= 16) of a
//! Rosenbrock step, on caller-provided storage so that a step allocates
//! nothing. Matrices are row-major: `a[i * n + j]`.

// Index loops over several arrays of one length read like the formulas.
#![allow(clippy::needless_range_loop)]

/// Largest system the dense one-step methods handle (stack scratch size).
pub const MAX_N: usize = 16;

/// Factor `a` in place into `L U` (unit lower L below the diagonal, U
/// above it, and on the diagonal the reciprocals of U's diagonal),
/// recording the row swapped into place at each column in `piv`. The
/// reciprocals because every solve divides by them: a division is a long
/// link in the serial chain of a Rosenbrock step's stages, a
/// multiplication a short one. Returns false if a pivot is zero or not finite: the matrix is
/// singular for this purpose and the caller must change the step.
#[inline]
pub fn lu_factor(a: &mut [f64], piv: &mut [u8], n: usize) -> bool {
    debug_assert!(n <= MAX_N && a.len() >= n * n && piv.len() >= n);
    for k in 0..n {
        let mut p = k;
        let mut best = a[k * n + k].abs();
        for i in k + 1..n {
            let v = a[i * n + k].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        // `!(best > 0)` also catches NaN.
        if !(best > 0.0 && best.is_finite()) {
            return false;
        }
        piv[k] = p as u8;
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
        }
        let inv = 1.0 / a[k * n + k];
        a[k * n + k] = inv;
        for i in k + 1..n {
            let l = a[i * n + k] * inv;
            a[i * n + k] = l;
            if l != 0.0 {
                for j in k + 1..n {
                    a[i * n + j] -= l * a[k * n + j];
                }
            }
        }
    }
    true
}

/// Solve `A x = b` in place with the factors of [`lu_factor`].
#[inline]
pub fn lu_solve(lu: &[f64], piv: &[u8], n: usize, b: &mut [f64]) {
    for k in 0..n {
        b.swap(k, piv[k] as usize);
    }
    for i in 1..n {
        let mut s = b[i];
        for j in 0..i {
            s -= lu[i * n + j] * b[j];
        }
        b[i] = s;
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for j in i + 1..n {
            s -= lu[i * n + j] * b[j];
        }
        b[i] = s * lu[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_system_that_needs_pivoting() {
        // Zero in the top-left corner: no LU without a row swap.
        let a0 = [0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        let x_true = [1.0, -2.0, 0.5];
        let mut b = [0.0; 3];
        for i in 0..3 {
            b[i] = (0..3).map(|j| a0[i * 3 + j] * x_true[j]).sum();
        }
        let mut a = a0;
        let mut piv = [0u8; 3];
        assert!(lu_factor(&mut a, &mut piv, 3));
        lu_solve(&a, &piv, 3, &mut b);
        for (got, want) in b.iter().zip(x_true) {
            assert!((got - want).abs() < 1e-14, "{got} vs {want}");
        }
    }

    #[test]
    fn reports_a_singular_matrix() {
        let mut a = [1.0, 2.0, 2.0, 4.0];
        assert!(!lu_factor(&mut a, &mut [0u8; 2], 2));
        let mut nan = [f64::NAN, 0.0, 0.0, 1.0];
        assert!(!lu_factor(&mut nan, &mut [0u8; 2], 2));
    }
}

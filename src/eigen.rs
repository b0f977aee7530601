//! Eigenvalues with a bounded iteration count.
//!
//! nalgebra's `complex_eigenvalues()` runs its Schur iteration without a limit
//! (`max_niter = 0`): on a matrix it cannot deflate it never returns. Seen: the autopilot's
//! sampled design for a 1e-12 s communication step, where the sampled loop is the identity to
//! round-off, hung the FMU's `fmi2DoStep`. Everything that a user's inputs reach computes its
//! eigenvalues here, and a decomposition that does not converge is an error, not a hang.

use nalgebra::{Complex, DMatrix, Schur};

/// Schur iterations allowed per eigenvalue (LAPACK's `dhseqr` allows 30; the matrices here
/// converge in 2-4 each).
const ITERATIONS_PER_EIGENVALUE: usize = 100;

/// The eigenvalues of the square matrix `m`, or None if the Schur iteration does not converge
/// within its bound or gives a non-finite value.
pub fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    let bound = ITERATIONS_PER_EIGENVALUE * m.nrows().max(1);
    let schur = Schur::try_new(m.clone(), f64::EPSILON, bound)?;
    let ev: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    ev.iter()
        .all(|z| z.re.is_finite() && z.im.is_finite())
        .then_some(ev)
}

/// [`eigenvalues`], with NaN in every entry when they cannot be computed: for results where a
/// test such as `re < 0` must then fail (a NaN pole is never a stable one).
pub fn eigenvalues_or_nan(m: &DMatrix<f64>) -> Vec<Complex<f64>> {
    eigenvalues(m).unwrap_or_else(|| vec![Complex::new(f64::NAN, f64::NAN); m.nrows()])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rotation_has_its_two_conjugate_eigenvalues() {
        // [[cos, -sin], [sin, cos]]: e^{+-i a}.
        let a: f64 = 0.3;
        let m = DMatrix::from_row_slice(2, 2, &[a.cos(), -a.sin(), a.sin(), a.cos()]);
        let mut ev = eigenvalues(&m).unwrap();
        ev.sort_by(|x, y| x.im.total_cmp(&y.im));
        assert!((ev[0] - Complex::new(a.cos(), -a.sin())).norm() < 1e-14);
        assert!((ev[1] - Complex::new(a.cos(), a.sin())).norm() < 1e-14);
    }

    #[test]
    fn non_finite_entries_are_refused_not_iterated_forever() {
        let m = DMatrix::from_row_slice(2, 2, &[f64::NAN, 1.0, 0.0, 1.0]);
        assert!(eigenvalues(&m).is_none());
    }
}

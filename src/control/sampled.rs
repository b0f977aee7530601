//! Discrete-time design of the autopilot loops for the sample time they run at (issue 9).
//!
//! A co-simulation master that exchanges values only at communication points (Jacobi: fmpy
//! `simulate_ssp`, libcosim, Ecos) applies the command the autopilot computed from the
//! measurements at t_k only over [t_{k+1}, t_{k+2}]: one sample of transport delay on top of
//! the zero-order hold. A Gauss-Seidel master (or the in-process loop) has no such delay.
//! Every loop is therefore designed on the plant discretised with a zero-order hold at the
//! sample time h, *with* the one-sample delay in the loop model, and checked without it.
//!
//! Each loop is single-input state feedback on measured signals, u = F . y, where y are the
//! angle, its measured rate (p, q, r: no differencing), and for the cascades the outer error,
//! its measured rate and its integral. The closed-loop characteristic polynomial of the
//! delay-augmented discrete system is affine in F, so asking for m desired poles (continuous
//! targets mapped by z = e^{s h}) and leaving the remaining N - m free gives N linear
//! equations in the m gains and the free factor's coefficients (the same idea as
//! [`super::design::place_inner`], in the z-plane). A family of targets (bandwidth omega,
//! damping zeta) is searched; the fastest one whose margins at the plant input (gain >= 6.5 dB,
//! phase >= 42 deg: headroom above the 6 dB / 40 deg targets) hold both with and without the
//! delay is kept.

use nalgebra::{Complex, DMatrix, DVector};

use super::Gains;
use crate::eigen::eigenvalues;
use crate::error::ModelError;
use crate::linearize::Linearization;

/// A single-input sampled loop: plant x_{k+1} = phi x_k + gamma u_k, feedback
/// v_k = F . (C x_k) + f_i xi_k, integrator xi_{k+1} = xi_k + h c_i . x_k, and the plant
/// input u_k = v_{k - delay}.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledLoop {
    pub phi: DMatrix<f64>,
    pub gamma: DVector<f64>,
    /// Measured outputs, one row each (m x n).
    pub c: DMatrix<f64>,
    /// Integrated output (n), if the loop has an integrator.
    pub c_i: Option<DVector<f64>>,
    pub h: f64,
}

/// The closed-loop characteristic polynomial's coefficients (highest power first) at zero
/// gains, `a0`, and their change per unit of each gain, `cols` (see
/// [`SampledLoop::placement_basis`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PlacementBasis {
    a0: Vec<f64>,
    cols: Vec<Vec<f64>>,
}

/// The controller keeps its own previous command mu_k = v_{k-1} (the delay state of a Jacobi
/// coupling, known exactly to the autopilot) and feeds it back with the last gain: with it
/// every closed-loop pole of the delayed loop can be placed.
pub const MEMORY: bool = true;

/// Stability margins at the plant input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Closed loop stable (all |z| < 1).
    pub stable: bool,
    /// Smallest |20 log10 |L|| over the phase crossovers (either way: the open loops of pitch
    /// and yaw are unstable, so the loop also has a lower gain margin), dB.
    pub gain_db: f64,
    /// Smallest phase margin over the gain crossovers, deg.
    pub phase_deg: f64,
    /// Smallest extra delay that destabilises (phase margin / crossover frequency), s.
    pub delay_s: f64,
    /// Gain crossover with the smallest phase margin, rad/s.
    pub crossover: f64,
    /// Largest closed-loop |z|.
    pub spectral_radius: f64,
}

/// Largest 1-norm of [A h, b h] that [`zoh`] exponentiates. nalgebra's `exp` squares
/// log2(norm) times, and a non-finite norm (a crafted restored design plant) makes that
/// count u64::MAX: an endless loop. 1e6 (about 18 squarings) is far above any vehicle's
/// (about 10 at 0.1 s for the REMUS 100).
const ZOH_MAX_NORM: f64 = 1e6;

/// Zero-order-hold discretisation of x' = A x + b u over h; NaN in every entry if A h or b h
/// is not finite or larger than 1e6 in the 1-norm (a design on it then fails).
pub fn zoh(a: &DMatrix<f64>, b: &DVector<f64>, h: f64) -> (DMatrix<f64>, DVector<f64>) {
    let n = a.nrows();
    let mut m = DMatrix::zeros(n + 1, n + 1);
    m.view_mut((0, 0), (n, n)).copy_from(&(a * h));
    m.view_mut((0, n), (n, 1)).copy_from(&(b * h));
    let norm = m
        .column_iter()
        .map(|c| c.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    if norm.is_nan() || norm > ZOH_MAX_NORM {
        return (
            DMatrix::from_element(n, n, f64::NAN),
            DVector::from_element(n, f64::NAN),
        );
    }
    let e = m.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, 1)).column(0).into_owned(),
    )
}

impl SampledLoop {
    pub fn new(
        a: &DMatrix<f64>,
        b: &DVector<f64>,
        c: DMatrix<f64>,
        c_i: Option<DVector<f64>>,
        h: f64,
    ) -> Self {
        let (phi, gamma) = zoh(a, b, h);
        SampledLoop {
            phi,
            gamma,
            c,
            c_i,
            h,
        }
    }

    fn n(&self) -> usize {
        self.phi.nrows()
    }

    fn n_i(&self) -> usize {
        usize::from(self.c_i.is_some())
    }

    /// Number of gains: one per measured output, one for the integrator, one for the
    /// previous command.
    pub fn gain_count(&self) -> usize {
        self.c.nrows() + self.n_i() + 1
    }

    /// The closed-loop transition matrix for gains `f` (outputs, then the integrator's, then
    /// the previous command's), the loop gain scaled by `scale` (the controller's own memory
    /// gain is not scaled: it is part of the controller, not of the loop), with `delay` (0 or
    /// 1) samples between the controller and the plant. States [x, xi, mu].
    pub fn closed_loop(&self, f: &[f64], scale: f64, delay: usize) -> DMatrix<f64> {
        assert!(delay <= 1, "one sample of coupling delay at most");
        let (n, ni) = (self.n(), self.n_i());
        let big = n + ni + 1;
        let m = self.c.nrows();
        let mu = n + ni;
        // v = row . X
        let mut row = DVector::zeros(big);
        for (i, fi) in f.iter().take(m).enumerate() {
            for j in 0..n {
                row[j] += scale * fi * self.c[(i, j)];
            }
        }
        if ni == 1 {
            row[n] = scale * f[m];
        }
        row[mu] = f[m + ni];
        let mut t = DMatrix::zeros(big, big);
        t.view_mut((0, 0), (n, n)).copy_from(&self.phi);
        if delay == 0 {
            for i in 0..n {
                for j in 0..big {
                    t[(i, j)] += self.gamma[i] * row[j];
                }
            }
        } else {
            for i in 0..n {
                t[(i, mu)] = self.gamma[i];
            }
        }
        for j in 0..big {
            t[(mu, j)] = row[j];
        }
        if let Some(ci) = &self.c_i {
            for j in 0..n {
                t[(n, j)] = self.h * ci[j];
            }
            t[(n, n)] = 1.0;
        }
        t
    }

    /// Loop transfer at the plant input, L(e^{j w h}) (closed loop: 1 + L = 0).
    pub fn loop_transfer(&self, f: &[f64], delay: usize, w: f64) -> Complex<f64> {
        let n = self.n();
        let z = Complex::from_polar(1.0, w * self.h);
        let mut zi =
            DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| Complex::new(-self.phi[(i, j)], 0.0));
        for i in 0..n {
            zi[(i, i)] += z;
        }
        let g = DVector::<Complex<f64>>::from_fn(n, |i, _| Complex::new(self.gamma[i], 0.0));
        let x = zi
            .lu()
            .solve(&g)
            .unwrap_or_else(|| DVector::from_element(n, Complex::new(f64::INFINITY, 0.0)));
        let m = self.c.nrows();
        let mut v = Complex::new(0.0, 0.0);
        for (i, fi) in f.iter().take(m).enumerate() {
            for j in 0..n {
                v += x[j] * (fi * self.c[(i, j)]);
            }
        }
        if let Some(ci) = &self.c_i {
            let mut s = Complex::new(0.0, 0.0);
            for j in 0..n {
                s += x[j] * ci[j];
            }
            v += s * (f[m] * self.h) / (z - 1.0);
        }
        // v_k = (...) + f_u v_{k-1}
        let f_u = f[m + self.n_i()];
        v /= 1.0 - f_u / z;
        -v * z.powi(-(delay as i32))
    }

    /// Margins of the loop with gains `f` and `delay` samples of transport delay. The return
    /// difference of a single loop is 1 + L(z) = c(z) / a(z), c and a the closed- and
    /// open-loop characteristic polynomials, so L is evaluated from two eigen-decompositions
    /// (the state-space [`SampledLoop::loop_transfer`] is the independent check).
    pub fn margins(&self, f: &[f64], delay: usize) -> Margins {
        self.margins_of(f, delay, false)
            .expect("margins are computed for unstable loops too")
    }

    /// [`SampledLoop::margins`] of a stable closed loop; None (before any frequency response
    /// is computed) if it is unstable.
    pub fn margins_if_stable(&self, f: &[f64], delay: usize) -> Option<Margins> {
        self.margins_of(f, delay, true)
    }

    fn margins_of(&self, f: &[f64], delay: usize, stable_only: bool) -> Option<Margins> {
        let t = self.closed_loop(f, 1.0, delay);
        let undetermined = Margins {
            stable: false,
            gain_db: f64::NAN,
            phase_deg: f64::NAN,
            delay_s: f64::NAN,
            crossover: f64::NAN,
            spectral_radius: f64::NAN,
        };
        let Some(ev) = eigenvalues(&t) else {
            return (!stable_only).then_some(undetermined);
        };
        let radius = ev.iter().map(|z| z.norm()).fold(0.0, f64::max);
        if stable_only && radius >= 1.0 {
            return None;
        }
        let c = poly_from_roots(&ev);
        let Some(a) = char_poly(&self.closed_loop(f, 0.0, delay)) else {
            return (!stable_only).then_some(undetermined);
        };
        let h = self.h;
        let l_of = |w: f64| {
            let z = Complex::from_polar(1.0, w * h);
            horner(&c, z) / horner(&a, z) - 1.0
        };
        let nyquist = std::f64::consts::PI / self.h;
        const POINTS: usize = 800;
        let w_lo: f64 = 1e-3;
        let ws: Vec<f64> = (0..=POINTS)
            .map(|k| {
                let s = k as f64 / POINTS as f64;
                w_lo * (nyquist * (1.0 - 1e-9) / w_lo).powf(s)
            })
            .collect();
        let ls: Vec<Complex<f64>> = ws.iter().map(|&w| l_of(w)).collect();
        let mut gain_db = f64::INFINITY;
        let mut phase_deg = f64::INFINITY;
        let mut delay_s = f64::INFINITY;
        let mut crossover = f64::NAN;
        for k in 0..POINTS {
            let (l0, l1) = (ls[k], ls[k + 1]);
            // Gain crossover |L| = 1.
            let (m0, m1) = (l0.norm() - 1.0, l1.norm() - 1.0);
            if m0 == 0.0 || m0 * m1 < 0.0 {
                let w = bisect(ws[k], ws[k + 1], |w| l_of(w).norm() - 1.0);
                // Phase margin: the angle from -1 to L.
                let pm = (-l_of(w)).arg().to_degrees().abs();
                if pm < phase_deg {
                    phase_deg = pm;
                    crossover = w;
                }
                delay_s = delay_s.min(pm.to_radians() / w);
            }
            // Phase crossover: L on the negative real axis.
            if l0.im * l1.im < 0.0 {
                let w = bisect(ws[k], ws[k + 1], |w| l_of(w).im);
                let l = l_of(w);
                if l.re < 0.0 {
                    gain_db = gain_db.min((20.0 * l.norm().log10()).abs());
                }
            }
        }
        // At 0 and at the Nyquist frequency L is real (at 0 infinite if the loop integrates).
        for l in [l_of(0.0), l_of(nyquist)] {
            if l.re < 0.0 && l.norm().is_finite() {
                gain_db = gain_db.min((20.0 * l.norm().log10()).abs());
            }
        }
        Some(Margins {
            stable: radius < 1.0,
            gain_db,
            phase_deg,
            delay_s,
            crossover,
            spectral_radius: radius,
        })
    }

    /// Gains that give the delayed loop (`delay` samples) the `desired` discrete poles, the
    /// remaining ones free. None if the equations are singular.
    pub fn place(&self, desired: &[Complex<f64>], delay: usize) -> Option<Vec<f64>> {
        self.place_with(&self.placement_basis(delay)?, desired)
    }

    /// The closed-loop characteristic polynomial of the loop with `delay` samples as an
    /// affine function of the gains, c = a0 + sum F_i n_i: what [`SampledLoop::place`] solves
    /// with. It depends on the model only, so a search over many targets computes it once.
    pub fn placement_basis(&self, delay: usize) -> Option<PlacementBasis> {
        let m = self.gain_count();
        let zero = vec![0.0; m];
        let a0 = char_poly(&self.closed_loop(&zero, 1.0, delay))?;
        let cols = (0..m)
            .map(|i| {
                let mut e = zero.clone();
                e[i] = 1.0;
                let ci = char_poly(&self.closed_loop(&e, 1.0, delay))?;
                Some(ci.iter().zip(&a0).map(|(x, y)| x - y).collect())
            })
            .collect::<Option<_>>()?;
        Some(PlacementBasis { a0, cols })
    }

    /// [`SampledLoop::place`] on a precomputed [`SampledLoop::placement_basis`].
    pub fn place_with(&self, basis: &PlacementBasis, desired: &[Complex<f64>]) -> Option<Vec<f64>> {
        let m = self.gain_count();
        let big = self.n() + self.n_i() + 1;
        if desired.len() != m || m > big || basis.cols.len() != m {
            return None;
        }
        let (a0, cols) = (&basis.a0, &basis.cols);
        let d = poly_from_roots(desired);
        let free = big - m;
        // c(z) = a0 + sum F_i n_i = D(z) P(z), P monic of degree `free`: coefficients of
        // z^{big-1} .. z^0 (the leading 1 matches).
        let mut mat = DMatrix::zeros(big, m + free);
        let mut rhs = DVector::zeros(big);
        for row in 0..big {
            let power = row + 1; // coefficient index (0 = z^big)
            for (i, col) in cols.iter().enumerate() {
                mat[(row, i)] = col[power];
            }
            // D P = sum_l D_l P_{power - l}, P_0 = 1.
            let mut known = 0.0;
            for (l, dl) in d.iter().enumerate() {
                if l > power {
                    break;
                }
                let j = power - l;
                if j == 0 {
                    known += dl;
                } else if j <= free {
                    mat[(row, m + j - 1)] -= dl;
                }
            }
            rhs[row] = known - a0[power];
        }
        let x = mat.lu().solve(&rhs)?;
        let f: Vec<f64> = x.iter().take(m).copied().collect();
        f.iter().all(|v| v.is_finite()).then_some(f)
    }
}

fn horner(p: &[f64], z: Complex<f64>) -> Complex<f64> {
    p.iter().fold(Complex::new(0.0, 0.0), |acc, &c| acc * z + c)
}

/// Root of g in [a, b] (g changes sign there), to 1e-10 of the interval.
fn bisect(mut a: f64, mut b: f64, g: impl Fn(f64) -> f64) -> f64 {
    let ga = g(a);
    for _ in 0..40 {
        let m = 0.5 * (a + b);
        if (g(m) < 0.0) == (ga < 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Largest |eigenvalue| (NaN if the eigenvalues cannot be computed: never "< 1").
pub fn spectral_radius(t: &DMatrix<f64>) -> f64 {
    eigenvalues(t).map_or(f64::NAN, |ev| {
        ev.iter().map(|z| z.norm()).fold(0.0, f64::max)
    })
}

/// Monic polynomial (highest power first) with the given roots (conjugate pairs -> real).
pub fn poly_from_roots(roots: &[Complex<f64>]) -> Vec<f64> {
    let mut c = vec![Complex::new(1.0, 0.0)];
    for r in roots {
        let mut next = vec![Complex::new(0.0, 0.0); c.len() + 1];
        for (i, ci) in c.iter().enumerate() {
            next[i] += ci;
            next[i + 1] -= ci * r;
        }
        c = next;
    }
    c.iter().map(|z| z.re).collect()
}

/// Characteristic polynomial det(zI - T), highest power first.
/// None if the eigenvalues cannot be computed ([`crate::eigen`]).
pub fn char_poly(t: &DMatrix<f64>) -> Option<Vec<f64>> {
    Some(poly_from_roots(&eigenvalues(t)?))
}

/// Continuous targets mapped to the z-plane: a pair (omega, zeta) or a real pole -sigma.
fn pair(omega: f64, zeta: f64, h: f64) -> [Complex<f64>; 2] {
    let wd = omega * (1.0 - zeta * zeta).max(0.0).sqrt();
    let s = Complex::new(-zeta * omega, wd);
    [s * h, s.conj() * h].map(|x| x.exp())
}

fn real(sigma: f64, h: f64) -> Complex<f64> {
    Complex::new((-sigma * h).exp(), 0.0)
}

/// Euler-state indices (linearize::STATE_LABELS).
const IX_Y: usize = 1;
const IX_Z: usize = 2;
const IX_PHI: usize = 3;
const IX_THETA: usize = 4;
const IX_PSI: usize = 5;
const IX_V: usize = 7;
const IX_W: usize = 8;
const IX_P: usize = 9;
const IX_Q: usize = 10;
const IX_R: usize = 11;

/// Which loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Loop {
    /// [phi p] from delta_a (mixed by kappa); y = [phi, p].
    Roll,
    /// [w q theta z] from delta_s (each plane); y = [theta, q, z, w_r],
    /// integrator on z.
    Depth,
    /// [v r psi y] from delta_r (each rudder); y = [psi, r, y, v_r], integrator on y (the
    /// cross-track error on a north leg).
    Track,
}

pub const LOOPS: [Loop; 3] = [Loop::Roll, Loop::Depth, Loop::Track];

/// The sampled model of `which` at sample time h from the linearisation.
pub fn sampled_loop(lin: &Linearization, which: Loop, kappa: f64, h: f64) -> SampledLoop {
    let (idx, b): (Vec<usize>, DVector<f64>) = match which {
        Loop::Roll => {
            let idx = vec![IX_PHI, IX_P];
            let b = DVector::from_iterator(
                2,
                idx.iter().map(|&r| {
                    kappa * (lin.b[(r, 1)] - lin.b[(r, 2)]) / 2.0
                        + (1.0 - kappa) * (lin.b[(r, 3)] - lin.b[(r, 4)]) / 2.0
                }),
            );
            (idx, b)
        }
        Loop::Depth => {
            let idx = vec![IX_W, IX_Q, IX_THETA, IX_Z];
            let b = DVector::from_iterator(4, idx.iter().map(|&r| lin.b[(r, 1)] + lin.b[(r, 2)]));
            (idx, b)
        }
        Loop::Track => {
            let idx = vec![IX_V, IX_R, IX_PSI, IX_Y];
            let b = DVector::from_iterator(4, idx.iter().map(|&r| lin.b[(r, 3)] + lin.b[(r, 4)]));
            (idx, b)
        }
    };
    let n = idx.len();
    let a = DMatrix::from_fn(n, n, |i, j| lin.a[(idx[i], idx[j])]);
    let unit = |k: usize| DVector::from_fn(n, |i, _| if i == k { 1.0 } else { 0.0 });
    let rows: Vec<DVector<f64>> = match which {
        Loop::Roll => vec![unit(0), unit(1)],
        // angle, measured rate, outer position, its rate (a row of A: z' = w - U theta, ...).
        // angle, measured rate, outer position, and the body velocity through the water
        // (w_r, v_r): the plant measures them, and the angle is fed back on its own, so the
        // outer reference (theta_ref, psi_ref) holds only position and integral and its limit
        // bounds the attitude in large manoeuvres.
        Loop::Depth | Loop::Track => vec![unit(2), unit(1), unit(3), unit(0)],
    };
    let c = DMatrix::from_fn(rows.len(), n, |i, j| rows[i][j]);
    let c_i = match which {
        Loop::Roll => None,
        _ => Some(unit(3)),
    };
    SampledLoop::new(&a, &b, c, c_i, h)
}

/// Desired continuous poles of `which` for the inner bandwidth omega (rad/s), damping zeta,
/// mapped to the z-plane. Cascades: the outer pair at `outer` omega (damping 0.9) and the
/// integrator pole at outer omega / 5, so the inner loop stays the fastest; one real pole at
/// extra omega for the controller memory.
pub fn targets(
    which: Loop,
    omega: f64,
    zeta: f64,
    outer: f64,
    extra: f64,
    h: f64,
) -> Vec<Complex<f64>> {
    let mut p = pair(omega, zeta, h).to_vec();
    // The controller memory's pole, at extra * omega (infinite: z = 0).
    p.push(real(extra * omega, h));
    if which != Loop::Roll {
        p.extend(pair(outer * omega, 0.9, h));
        p.push(real(outer * omega / 5.0, h));
    }
    p
}

/// One loop's design result.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopDesign {
    pub which: Loop,
    pub omega: f64,
    pub zeta: f64,
    /// u = F . y (and f_i xi last), see [`Loop`].
    pub f: Vec<f64>,
    /// With the one-sample delay (Jacobi coupling) and without (Gauss-Seidel, in-process).
    pub delayed: Margins,
    pub direct: Margins,
}

/// The margins the design asks for (a little headroom over the 6 dB / 40 deg targets).
pub const DESIGN_GAIN_DB: f64 = 6.5;
pub const DESIGN_PHASE_DEG: f64 = 42.0;

/// Bandwidth range searched per loop, rad/s (the top is the continuous-time design of
/// docs/autopilot-design.md: faster loops gain nothing but fin activity).
fn omega_range(which: Loop) -> (f64, f64) {
    match which {
        Loop::Roll => (1.0, 8.0),
        Loop::Depth | Loop::Track => (0.8, 4.0),
    }
}

/// Ratios (to omega) of the controller memory's pole searched (infinite: z = 0).
const EXTRAS: [f64; 2] = [1.5, f64::INFINITY];

/// Designs `which` for sample time h: the fastest target of the family (bandwidth, damping,
/// outer-loop ratio, memory pole; poles placed for the delayed loop) whose margins meet
/// the design values with and without the one-sample delay; if none does, the one with the
/// best worst-case margin ratio.
pub fn design_loop(lin: &Linearization, which: Loop, kappa: f64, h: f64) -> Option<LoopDesign> {
    let model = sampled_loop(lin, which, kappa, h);
    if !model
        .phi
        .iter()
        .chain(model.gamma.iter())
        .all(|x| x.is_finite())
    {
        return None;
    }
    let (lo, hi) = omega_range(which);
    const N_OMEGA: usize = 10;
    let zetas: &[f64] = match which {
        Loop::Roll => &[0.3, 0.45, 0.6, 0.75, 0.9],
        _ => &[0.7, 0.9, 1.2],
    };
    let outers: &[f64] = match which {
        Loop::Roll => &[0.0],
        _ => &[0.12, 0.2],
    };
    let placed_for = 1;
    let basis = model.placement_basis(placed_for)?;
    let mut best: Option<(bool, f64, LoopDesign)> = None;
    for k in 0..N_OMEGA {
        // Bandwidths are searched fastest first and a feasible key grows with omega by more
        // (>= 150 per step of the grid) than the margin term (<= 10) can add, so once a level
        // has a feasible design no slower level can win: stop there (same result, a tenth of
        // the work when the fastest bandwidth is feasible).
        if best.as_ref().is_some_and(|(ok, _, _)| *ok) {
            break;
        }
        let omega = hi * (lo / hi).powf(k as f64 / (N_OMEGA - 1) as f64);
        for &zeta in zetas {
            for (&outer, &extra) in outers
                .iter()
                .flat_map(|o| EXTRAS.iter().map(move |e| (o, e)))
            {
                {
                    let desired = targets(which, omega, zeta, outer, extra, h);
                    let Some(f) = model.place_with(&basis, &desired) else {
                        continue;
                    };
                    // Unstable either way: no frequency responses needed.
                    let Some(delayed) = model.margins_if_stable(&f, 1) else {
                        continue;
                    };
                    let worst = |m: &Margins| {
                        (m.gain_db / DESIGN_GAIN_DB).min(m.phase_deg / DESIGN_PHASE_DEG)
                    };
                    // The delayed loop's score bounds the candidate's: skip the second
                    // frequency response when even that bound cannot beat the best so far.
                    let bound = worst(&delayed);
                    let hopeless = !bound.is_nan()
                        && best.as_ref().is_some_and(|(bok, bkey, _)| {
                            if *bok {
                                bound < 1.0 || omega * 1e3 + bound.min(10.0) <= *bkey
                            } else {
                                bound < 1.0 && bound <= *bkey
                            }
                        });
                    if hopeless {
                        continue;
                    }
                    let Some(direct) = model.margins_if_stable(&f, 0) else {
                        continue;
                    };
                    let score = bound.min(worst(&direct));
                    let ok = score >= 1.0;
                    // Feasible beats infeasible; among feasible, the fastest and then the best
                    // margins; among infeasible, the best margins.
                    let key = if ok {
                        omega * 1e3 + score.min(10.0)
                    } else {
                        score
                    };
                    let better = match &best {
                        None => true,
                        Some((bok, bkey, _)) => (ok && !bok) || (ok == *bok && key > *bkey),
                    };
                    if better {
                        best = Some((
                            ok,
                            key,
                            LoopDesign {
                                which,
                                omega,
                                zeta,
                                f,
                                delayed,
                                direct,
                            },
                        ));
                    }
                }
            }
        }
    }
    best.map(|(_, _, d)| d)
}
/// The loop gains of `base` designed for sample time h (s) on the linearisation `lin` at the
/// design speed (every other field kept), with the three loop designs. SMC: gamma1 = 1,
/// gamma2 = K_pp / K_dp, Phi = gamma3 / K_dp, so that inside the boundary layer the sliding
/// law is the designed linear law.
pub fn design_gains(
    base: &Gains,
    lin: &Linearization,
    h: f64,
) -> Result<(Gains, [LoopDesign; 3]), ModelError> {
    if !(h > 0.0 && h.is_finite()) {
        return Err(ModelError::input("sample time", "must be finite and > 0"));
    }
    let get = |which| {
        design_loop(lin, which, base.kappa, h).ok_or_else(|| {
            ModelError::input(
                "sample time",
                format!("no stable {which:?} design at {h} s"),
            )
        })
    };
    let (roll, depth, track) = (get(Loop::Roll)?, get(Loop::Depth)?, get(Loop::Track)?);
    let mut g = *base;
    let f = &roll.f;
    g.k_pphi = -f[0];
    g.k_dphi = -f[1];
    g.k_ma = f[2];
    let f = &depth.f;
    g.k_pp = f[0];
    g.k_dp = f[1];
    g.k_pd = -f[2] / f[0];
    g.k_w = f[3];
    g.k_id = -f[4] / f[0];
    g.k_ms = f[5];
    let f = &track.f;
    g.k_ppsi = f[0];
    g.k_dpsi = f[1];
    g.k_py = f[2] / f[0];
    g.k_v = f[3];
    g.k_iy = f[4] / f[0];
    g.k_mr = f[5];
    for (smc, kp, kd) in [
        (&mut g.smc_pitch, g.k_pp, g.k_dp),
        (&mut g.smc_yaw, g.k_ppsi, g.k_dpsi),
    ] {
        smc.gamma1 = 1.0;
        smc.gamma2 = kp / kd;
        smc.phi = smc.gamma3 / kd;
    }
    Ok((g, [roll, depth, track]))
}

/// `g` with every gain that [`design_gains`] writes set to zero: what a design reads of its
/// base.
pub fn unlooped(g: &Gains) -> Gains {
    let mut g = *g;
    for k in [
        &mut g.k_pphi,
        &mut g.k_dphi,
        &mut g.k_ma,
        &mut g.k_pp,
        &mut g.k_dp,
        &mut g.k_pd,
        &mut g.k_w,
        &mut g.k_id,
        &mut g.k_ms,
        &mut g.k_ppsi,
        &mut g.k_dpsi,
        &mut g.k_py,
        &mut g.k_v,
        &mut g.k_iy,
        &mut g.k_mr,
        &mut g.smc_pitch.gamma1,
        &mut g.smc_pitch.gamma2,
        &mut g.smc_pitch.phi,
        &mut g.smc_yaw.gamma1,
        &mut g.smc_yaw.gamma2,
        &mut g.smc_yaw.phi,
    ] {
        *k = 0.0;
    }
    g
}

/// Feedback vector F of `which` (as [`SampledLoop`] uses it) from the gains: the inverse of
/// [`design_gains`]' mapping, so a test can compute the margins of any gain set.
pub fn feedback_of(g: &Gains, which: Loop) -> Vec<f64> {
    match which {
        Loop::Roll => vec![-g.k_pphi, -g.k_dphi, g.k_ma],
        Loop::Depth => vec![
            g.k_pp,
            g.k_dp,
            -g.k_pd * g.k_pp,
            g.k_w,
            -g.k_id * g.k_pp,
            g.k_ms,
        ],
        Loop::Track => vec![
            g.k_ppsi,
            g.k_dpsi,
            g.k_py * g.k_ppsi,
            g.k_v,
            g.k_iy * g.k_ppsi,
            g.k_mr,
        ],
    }
}

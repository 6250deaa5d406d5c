//! The linearized elastic-joint model around q₀ (docs/model.md §4): state space, numeric
//! frequency response and poles.

use super::{C64, LtiError, Poly, Rational};
use crate::dynamics::Drive;
use nalgebra::DMatrix;

/// Which output of the linearized model (docs/model.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Output {
    /// Link positions q.
    Q,
    /// Link velocities q̇ (s·G_q).
    Qd,
    /// Motor positions θ, link side.
    Theta,
    /// Motor velocities θ̇ (s·G_θ).
    Thetad,
}

/// ẋ = A x + B τ_m, y = C x with x = [q, q̇, θ, θ̇] (deviations around q₀).
#[derive(Debug, Clone)]
pub struct StateSpace {
    pub n: usize,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    physical: Option<Physical>,
}

/// The constants A was built from.
#[derive(Debug, Clone)]
struct Physical {
    m: DMatrix<f64>,
    b: Vec<f64>,
    k: Vec<f64>,
    dml: Vec<f64>,
    dl: Vec<f64>,
    dm: Vec<f64>,
    kr: Vec<f64>,
    /// ∂g/∂q at q₀ (zero until [`StateSpace::with_gravity_stiffness`]).
    kg: DMatrix<f64>,
    /// The motors add g(q)/k_r of the measured q ([`StateSpace::with_gravity_compensation`]).
    compensated: bool,
}

impl StateSpace {
    /// From M(q₀) (n×n, row-major) and the drives of the n joints.
    pub fn new(
        m: &DMatrix<f64>,
        b: &[f64],
        k: &[f64],
        dml: &[f64],
        dl: &[f64],
        dm: &[f64],
        kr: &[f64],
    ) -> Result<Self, LtiError> {
        let n = m.nrows();
        let minv = m
            .clone()
            .cholesky()
            .ok_or(LtiError::MassMatrixNotPositiveDefinite)?
            .inverse();
        let mut a = DMatrix::zeros(4 * n, 4 * n);
        let mut bin = DMatrix::zeros(4 * n, n);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            a[(2 * n + i, 3 * n + i)] = 1.0;
            for j in 0..n {
                a[(n + i, j)] = -minv[(i, j)] * k[j];
                a[(n + i, n + j)] = -minv[(i, j)] * (dl[j] + dml[j]);
                a[(n + i, 2 * n + j)] = minv[(i, j)] * k[j];
                a[(n + i, 3 * n + j)] = minv[(i, j)] * dml[j];
            }
            a[(3 * n + i, i)] = k[i] / b[i];
            a[(3 * n + i, n + i)] = dml[i] / b[i];
            a[(3 * n + i, 2 * n + i)] = -k[i] / b[i];
            a[(3 * n + i, 3 * n + i)] = -(dm[i] + dml[i]) / b[i];
            bin[(3 * n + i, i)] = kr[i] / b[i];
        }
        let physical = Physical {
            m: m.clone(),
            b: b.to_vec(),
            k: k.to_vec(),
            dml: dml.to_vec(),
            dl: dl.to_vec(),
            dm: dm.to_vec(),
            kr: kr.to_vec(),
            kg: DMatrix::zeros(n, n),
            compensated: false,
        };
        Ok(StateSpace {
            n,
            a,
            b: bin,
            physical: Some(physical),
        })
    }

    /// The model of a generated robot's drive at M(q₀).
    pub fn of_drive<const N: usize>(m: &[[f64; N]; N], d: &Drive<N>) -> Result<Self, LtiError> {
        let mm = DMatrix::from_fn(N, N, |i, j| m[i][j]);
        Self::new(
            &mm,
            &d.rotor_inertia,
            &d.stiffness,
            &d.transmission_damping,
            &d.link_damping,
            &d.motor_damping,
            &d.gear_ratio,
        )
    }

    /// The gravity stiffness K_g = ∂g/∂q(q₀) (n×n) in the link equations: linearized about
    /// the equilibrium at q₀ (spring deflection K(θ₀ − q₀) = g(q₀)), M δq̈ + (K + K_g) δq −
    /// K δθ + … = 0 (docs/model.md §4). Zero where gravity acts along the joint axes.
    pub fn with_gravity_stiffness(mut self, kg: &DMatrix<f64>) -> Result<Self, LtiError> {
        let n = self.n;
        let p = self.physical.as_mut().ok_or(LtiError::NoPhysicalConstants)?;
        let minv =
            p.m.clone()
                .cholesky()
                .ok_or(LtiError::MassMatrixNotPositiveDefinite)?
                .inverse();
        let mk = &minv * kg;
        for i in 0..n {
            for j in 0..n {
                self.a[(n + i, j)] -= mk[(i, j)];
            }
        }
        p.kg = kg.clone();
        Ok(self)
    }

    /// The motors add the gravity torque of the measured link positions, τ_m = c + K_r⁻¹ g(q):
    /// linearized, K_g δq enters the motor equations, B δθ̈ + K(δθ − δq) + … = K_r δc + K_g δq
    /// (docs/model.md §4), and the rigid mode is back at s = 0 however gravity loads the arm.
    pub fn with_gravity_compensation(mut self) -> Result<Self, LtiError> {
        let n = self.n;
        let p = self.physical.as_mut().ok_or(LtiError::NoPhysicalConstants)?;
        if !p.compensated {
            for i in 0..n {
                for j in 0..n {
                    self.a[(3 * n + i, j)] += p.kg[(i, j)] / p.b[i];
                }
            }
            p.compensated = true;
        }
        Ok(self)
    }

    /// Whether [`StateSpace::with_gravity_compensation`] was applied.
    pub fn gravity_compensated(&self) -> bool {
        self.physical.as_ref().is_some_and(|p| p.compensated)
    }

    /// The whole arm linearized at `q0`: M(q₀), the drives and ∂g/∂q(q₀), every axis.
    pub fn of_robot<R: crate::ElasticDynamics<N>, const N: usize>(robot: &R, q0: &[f64; N]) -> Result<Self, LtiError> {
        Self::of_dynamics(robot, robot.drive(), q0)
    }

    /// The same for rigid dynamics and a drive given apart (a perturbed plant).
    pub fn of_dynamics<R: crate::RigidDynamics<N>, const N: usize>(
        dynamics: &R,
        drive: &Drive<N>,
        q0: &[f64; N],
    ) -> Result<Self, LtiError> {
        let kg = dynamics.gravity_stiffness(q0);
        Self::of_drive(&dynamics.mass_matrix(q0), drive)?
            .with_gravity_stiffness(&DMatrix::from_fn(N, N, |i, j| kg[i][j]))
    }

    /// The pair (i, j) with the other joints locked: the 2×2 block of M and the two drives.
    pub fn pair_of_drive<const N: usize>(
        m: &[[f64; N]; N],
        d: &Drive<N>,
        i: usize,
        j: usize,
    ) -> Result<Self, LtiError> {
        let idx = [i, j];
        let mm = DMatrix::from_fn(2, 2, |r, c| m[idx[r]][idx[c]]);
        let pick = |v: &[f64; N]| [v[i], v[j]];
        Self::new(
            &mm,
            &pick(&d.rotor_inertia),
            &pick(&d.stiffness),
            &pick(&d.transmission_damping),
            &pick(&d.link_damping),
            &pick(&d.motor_damping),
            &pick(&d.gear_ratio),
        )
    }

    /// Axis `i` alone, the other links held at q₀ (δq_j = 0): the 1-axis model with M_ii(q₀),
    /// its drive and K_g,ii. Its G_q is 1/[G_q⁻¹]_ii (docs/decouplers.md, "All n axes").
    pub fn axis_alone(&self, i: usize) -> Result<StateSpace, LtiError> {
        let p = self.physical.as_ref().ok_or(LtiError::NoPhysicalConstants)?;
        let one = |v: &[f64]| [v[i]];
        let m = DMatrix::from_element(1, 1, p.m[(i, i)]);
        StateSpace::new(
            &m,
            &one(&p.b),
            &one(&p.k),
            &one(&p.dml),
            &one(&p.dl),
            &one(&p.dm),
            &one(&p.kr),
        )?
        .with_gravity_stiffness(&DMatrix::from_element(1, 1, p.kg[(i, i)]))
        .and_then(|a| {
            if p.compensated {
                a.with_gravity_compensation()
            } else {
                Ok(a)
            }
        })
    }

    /// G_q of axis `i` alone (see [`StateSpace::axis_alone`]) in closed form:
    /// k_r (d_ml s + k) / [(b s² + (d_m + d_ml) s + k)(m_ii s² + (d_l + d_ml) s + k + k_g,ii) − (d_ml s + k)²
    /// − c k_g,ii (d_ml s + k)], c = 1 with gravity compensation, else 0.
    pub fn axis_alone_transfer(&self, i: usize) -> Result<Rational, LtiError> {
        let p = self.physical.as_ref().ok_or(LtiError::NoPhysicalConstants)?;
        let e = Poly::new(&[p.dml[i], p.k[i]]);
        let zm = Poly::new(&[p.b[i], p.dm[i] + p.dml[i], p.k[i]]);
        let zl = Poly::new(&[p.m[(i, i)], p.dl[i] + p.dml[i], p.k[i] + p.kg[(i, i)]]);
        let mut den = zm.mul(&zl).add(&e.mul(&e).scale(-1.0));
        if p.compensated {
            den = den.add(&e.scale(-p.kg[(i, i)]));
            // k (k + k_g) − k² − k_g k: the rigid mode at s = 0 exactly, not its round-off.
            let mut c = den.coeffs().to_vec();
            if let Some(last) = c.last_mut() {
                *last = 0.0;
            }
            den = Poly::new(&c);
        }
        Ok(Rational::new(e.scale(p.kr[i]), den))
    }

    /// G_q⁻¹(s) = K_r⁻¹ [Z_m E⁻¹ Z_l − E − c K_g] (n×n, docs/model.md §4; c = 1 with gravity
    /// compensation): only M(q₀) and K_g couple the axes, the rest is diagonal. A third path
    /// to G_q(jω), without A.
    pub fn inverse_q(&self, s: C64) -> Result<DMatrix<C64>, LtiError> {
        let p = self.physical.as_ref().ok_or(LtiError::NoPhysicalConstants)?;
        let n = self.n;
        Ok(DMatrix::from_fn(n, n, |i, j| {
            let e = s * p.dml[i] + p.k[i];
            let zm = s * s * p.b[i] + s * (p.dm[i] + p.dml[i]) + p.k[i];
            let mut zl = C64::new(p.m[(i, j)], 0.0) * s * s + p.kg[(i, j)];
            if i == j {
                zl += s * (p.dl[i] + p.dml[i]) + p.k[i];
            }
            let mut v = zm / e * zl;
            if i == j {
                v -= e;
            }
            if p.compensated {
                v -= p.kg[(i, j)];
            }
            v / p.kr[i]
        }))
    }

    pub fn c(&self, out: Output) -> DMatrix<f64> {
        let n = self.n;
        let block = match out {
            Output::Q => 0,
            Output::Qd => 1,
            Output::Theta => 2,
            Output::Thetad => 3,
        };
        DMatrix::from_fn(n, 4 * n, |r, c| if c == block * n + r { 1.0 } else { 0.0 })
    }

    /// Diagonal balancing T (x = T x̃): velocities scaled by each joint's natural frequency.
    fn balancing(&self) -> Vec<f64> {
        let n = self.n;
        let mut t = vec![1.0; 4 * n];
        for i in 0..n {
            t[n + i] = self.a[(n + i, i)].abs().sqrt().max(1.0);
            t[3 * n + i] = self.a[(3 * n + i, 2 * n + i)].abs().sqrt().max(1.0);
        }
        t
    }

    /// G(jω) = C (jωI − A)⁻¹ B by a complex LU solve (of the balanced system, refined).
    pub fn freq_response(&self, out: Output, omega: f64) -> Result<DMatrix<C64>, LtiError> {
        let n4 = 4 * self.n;
        let s = C64::new(0.0, omega);
        let t = self.balancing();
        // T⁻¹(sI − A)T x̃ = T⁻¹B.
        let lhs = DMatrix::from_fn(n4, n4, |r, c| {
            let id = if r == c { s } else { C64::new(0.0, 0.0) };
            id - C64::new(self.a[(r, c)] * t[c] / t[r], 0.0)
        });
        let rhs = DMatrix::from_fn(n4, self.n, |r, c| C64::new(self.b[(r, c)] / t[r], 0.0));
        let lu = lhs.clone().lu();
        let singular = || LtiError::Singular {
            matrix: "sI − A",
            omega,
        };
        let mut x = lu.solve(&rhs).ok_or_else(singular)?;
        // Iterative refinement with the residual in double-double: near the pole at s = 0 the
        // system's condition grows as 1/ω, and a working-precision residual cannot fix that.
        for _ in 0..3 {
            let r = residual_dd(&rhs, &lhs, &x);
            x += lu.solve(&r).ok_or_else(singular)?;
        }
        let x = DMatrix::from_fn(n4, self.n, |r, c| x[(r, c)] * t[r]);
        Ok(self.c(out).map(|x| C64::new(x, 0.0)) * x)
    }

    /// G(jω) from the second-order equations, [Z_l −E; −E Z_m] [Q; Θ] = [0; K_r] τ_m:
    /// far better conditioned than sI − A near the pole at s = 0 (a second numeric path).
    pub fn freq_response_impedance(&self, out: Output, omega: f64) -> Result<DMatrix<C64>, LtiError> {
        let n = self.n;
        let s = C64::new(0.0, omega);
        let p = self.physical.as_ref().ok_or(LtiError::NoPhysicalConstants)?;
        let mut z = DMatrix::<C64>::zeros(2 * n, 2 * n);
        for i in 0..n {
            for j in 0..n {
                let mut v = C64::new(p.m[(i, j)], 0.0) * s * s + p.kg[(i, j)];
                if i == j {
                    v += s * (p.dl[i] + p.dml[i]) + p.k[i];
                    z[(n + i, n + i)] = s * s * p.b[i] + s * (p.dm[i] + p.dml[i]) + p.k[i];
                    z[(i, n + i)] = -(s * p.dml[i] + p.k[i]);
                    z[(n + i, i)] = -(s * p.dml[i] + p.k[i]);
                }
                z[(i, j)] = v;
                if p.compensated {
                    z[(n + i, j)] -= p.kg[(i, j)];
                }
            }
        }
        let mut rhs = DMatrix::<C64>::zeros(2 * n, n);
        for i in 0..n {
            rhs[(n + i, i)] = C64::new(p.kr[i], 0.0);
        }
        let x = z.lu().solve(&rhs).ok_or(LtiError::Singular {
            matrix: "the impedance matrix",
            omega,
        })?;
        let (row0, scale) = match out {
            Output::Q => (0, C64::new(1.0, 0.0)),
            Output::Qd => (0, s),
            Output::Theta => (n, C64::new(1.0, 0.0)),
            Output::Thetad => (n, s),
        };
        Ok(x.rows(row0, n).map(|v| v * scale))
    }

    pub fn poles(&self) -> Vec<C64> {
        self.a.complex_eigenvalues().iter().copied().collect()
    }
}

/// Error-free product: a·b = p + e exactly.
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// Error-free sum: a + b = s + e exactly.
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// A double-double accumulator.
#[derive(Clone, Copy, Default)]
struct Dd {
    hi: f64,
    lo: f64,
}

impl Dd {
    fn add(&mut self, x: f64) {
        let (s, e) = two_sum(self.hi, x);
        self.hi = s;
        self.lo += e;
    }
    fn add_prod(&mut self, a: f64, b: f64) {
        let (p, e) = two_prod(a, b);
        self.add(p);
        self.lo += e;
    }
    fn value(self) -> f64 {
        self.hi + self.lo
    }
}

/// b − A x with every product exact and sums compensated.
fn residual_dd(b: &DMatrix<C64>, a: &DMatrix<C64>, x: &DMatrix<C64>) -> DMatrix<C64> {
    DMatrix::from_fn(b.nrows(), b.ncols(), |r, c| {
        let (mut re, mut im) = (Dd::default(), Dd::default());
        re.add(b[(r, c)].re);
        im.add(b[(r, c)].im);
        for k in 0..a.ncols() {
            let (ar, ai, xr, xi) = (a[(r, k)].re, a[(r, k)].im, x[(k, c)].re, x[(k, c)].im);
            re.add_prod(-ar, xr);
            re.add_prod(ai, xi);
            im.add_prod(-ar, xi);
            im.add_prod(-ai, xr);
        }
        C64::new(re.value(), im.value())
    })
}

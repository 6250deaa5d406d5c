//! The linearized elastic-joint model around q₀ (SPEC-NOTES §4): state space, numeric
//! frequency response and poles, and the closed-form 2×2 transfer matrix.

use crate::dynamics::Drive;
use nalgebra::{Complex, DMatrix};

pub type C64 = Complex<f64>;

/// Largest polynomial degree + 1 the closed forms need (den of degree 7 for a pair, plus s factors).
pub const POLY_CAP: usize = 16;

/// A polynomial in s, descending powers, fixed capacity (no heap).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Poly {
    c: [f64; POLY_CAP],
    len: usize,
}

impl Poly {
    /// From descending coefficients; leading zeros are dropped.
    pub fn new(coeffs: &[f64]) -> Self {
        let first = coeffs
            .iter()
            .position(|x| *x != 0.0)
            .unwrap_or(coeffs.len().saturating_sub(1));
        let tail = &coeffs[first.min(coeffs.len())..];
        assert!(
            tail.len() <= POLY_CAP,
            "polynomial of degree {} exceeds the capacity",
            tail.len()
        );
        let mut c = [0.0; POLY_CAP];
        c[..tail.len()].copy_from_slice(tail);
        Poly {
            c,
            len: tail.len().max(1),
        }
    }

    pub fn coeffs(&self) -> &[f64] {
        &self.c[..self.len]
    }

    pub fn degree(&self) -> usize {
        self.len - 1
    }

    pub fn is_zero(&self) -> bool {
        self.coeffs().iter().all(|x| *x == 0.0)
    }

    pub fn eval(&self, s: C64) -> C64 {
        self.coeffs().iter().fold(C64::new(0.0, 0.0), |acc, c| acc * s + c)
    }

    /// p(s) as `(m, k)` with p(s) = m·sᵏ and m of moderate size, so that no power of s
    /// under- or overflows: for |s| ≤ 1, k is the order of p's zero at 0 and m = p(s)/sᵏ by
    /// Horner; for |s| > 1, k is the degree and m = Σ cᵢ (1/s)ⁱ.
    pub fn eval_scaled(&self, s: C64) -> (C64, i32) {
        let c = self.coeffs();
        let zero = C64::new(0.0, 0.0);
        if s.norm() <= 1.0 {
            let low = c.iter().rposition(|x| *x != 0.0).unwrap_or(0);
            let m = c[..=low].iter().fold(zero, |acc, x| acc * s + x);
            (m, (c.len() - 1 - low) as i32)
        } else {
            let r = s.norm();
            let z = C64::new(s.re / r / r, -s.im / r / r);
            let m = c.iter().rev().fold(zero, |acc, x| acc * z + x);
            (m, (c.len() - 1) as i32)
        }
    }

    pub fn mul(&self, o: &Poly) -> Poly {
        let mut c = [0.0; POLY_CAP];
        for (i, a) in self.coeffs().iter().enumerate() {
            for (j, b) in o.coeffs().iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        Poly::new(&c[..self.len + o.len - 1])
    }

    pub fn add(&self, o: &Poly) -> Poly {
        let n = self.len.max(o.len);
        let mut c = [0.0; POLY_CAP];
        for (k, a) in self.coeffs().iter().enumerate() {
            c[n - self.len + k] += a;
        }
        for (k, b) in o.coeffs().iter().enumerate() {
            c[n - o.len + k] += b;
        }
        Poly::new(&c[..n])
    }

    pub fn scale(&self, k: f64) -> Poly {
        let mut p = *self;
        p.c.iter_mut().for_each(|x| *x *= k);
        p
    }

    /// Multiplied by s.
    pub fn times_s(&self) -> Poly {
        let mut c = [0.0; POLY_CAP];
        c[..self.len].copy_from_slice(self.coeffs());
        Poly::new(&c[..self.len + 1])
    }

    /// Quotient and remainder of self / d (long division; d must not be zero).
    pub fn div_rem(&self, d: &Poly) -> (Poly, Poly) {
        let (a, b) = (self.coeffs(), d.coeffs());
        if b.len() > a.len() || d.is_zero() {
            return (Poly::new(&[0.0]), *self);
        }
        let mut r = [0.0; POLY_CAP];
        r[..a.len()].copy_from_slice(a);
        let nq = a.len() - b.len() + 1;
        let mut q = [0.0; POLY_CAP];
        for k in 0..nq {
            let f = r[k] / b[0];
            q[k] = f;
            for (j, bj) in b.iter().enumerate() {
                r[k + j] -= f * bj;
            }
            r[k] = 0.0;
        }
        (Poly::new(&q[..nq]), Poly::new(&r[nq..a.len()]))
    }

    /// Roots (eigenvalues of the companion matrix).
    pub fn roots(&self) -> Vec<C64> {
        let c = self.coeffs();
        let d = self.degree();
        if d == 0 {
            return Vec::new();
        }
        let mut comp = DMatrix::<f64>::zeros(d, d);
        for j in 0..d {
            comp[(0, j)] = -c[j + 1] / c[0];
        }
        for i in 1..d {
            comp[(i, i - 1)] = 1.0;
        }
        comp.complex_eigenvalues().iter().copied().collect()
    }
}

/// Exact zero-order-hold discretization of ẋ = A x + B u over h: exp([A B; 0 0] h) = [Φ Γ; 0 I].
/// The one discretization of flexjoint (the LTI experiments and the tuner's step responses).
pub fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut aug = DMatrix::<f64>::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(a);
    aug.view_mut((0, n), (n, m)).copy_from(b);
    let e = (aug * h).exp();
    (
        e.view((0, 0), (n, n)).clone_owned(),
        e.view((0, n), (n, m)).clone_owned(),
    )
}

/// Phases in degrees, unwrapped along their order (each within 180° of the one before).
pub fn unwrap_degrees(phases: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for mut p in phases {
        if let Some(prev) = out.last() {
            p += 360.0 * ((prev - p) / 360.0).round();
        }
        out.push(p);
    }
    out
}

/// a / b without intermediate over- or underflow (Smith, 1962).
pub fn smith_div(a: C64, b: C64) -> C64 {
    if b.re.abs() >= b.im.abs() {
        let r = b.im / b.re;
        let den = b.re + b.im * r;
        C64::new((a.re + a.im * r) / den, (a.im - a.re * r) / den)
    } else {
        let r = b.re / b.im;
        let den = b.re * r + b.im;
        C64::new((a.re * r + a.im) / den, (a.im * r - a.re) / den)
    }
}

/// x·sᵏ one factor at a time: the magnitude moves monotonically from |x| to |x||s|ᵏ, so
/// nothing overflows that the result does not.
fn times_power(mut x: C64, s: C64, k: i32) -> C64 {
    for _ in 0..k.max(0) {
        x *= s;
    }
    for _ in 0..(-k).max(0) {
        x = smith_div(x, s);
    }
    x
}

/// A 2×2 transfer matrix G_ij(s) = num[i][j](s) / den(s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tf2 {
    pub den: Poly,
    pub num: [[Poly; 2]; 2],
}

impl Tf2 {
    /// From a generated closed form (arrays of descending coefficients).
    pub fn from_arrays<const D: usize, const K: usize>(den: &[f64; D], num: &[[[f64; K]; 2]; 2]) -> Self {
        Tf2 {
            den: Poly::new(den),
            num: std::array::from_fn(|i| std::array::from_fn(|j| Poly::new(&num[i][j]))),
        }
    }

    /// From a generated pair's run-time-length coefficients.
    pub fn from_coefficients(c: &flexjoint_generated::TransferCoefficients) -> Self {
        Tf2 {
            den: Poly::new(&c.den[..c.den_len]),
            num: std::array::from_fn(|i| std::array::from_fn(|j| Poly::new(&c.num[i][j][..c.num_len]))),
        }
    }

    /// G(s), finite wherever the true value is representable: powers of s are factored out
    /// ([`Poly::eval_scaled`]) and the quotient taken by Smith's algorithm, so that
    /// ω = 1e-200 or 1e30 rad/s neither under- nor overflows on the way.
    pub fn eval(&self, s: C64) -> [[C64; 2]; 2] {
        let (d, kd) = self.den.eval_scaled(s);
        std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let (n, kn) = self.num[i][j].eval_scaled(s);
                times_power(smith_div(n, d), s, kn - kd)
            })
        })
    }

    /// s·G (the velocity outputs), with a common factor s of numerators and denominator
    /// cancelled (G has a pole at 0, so s·G is the lower-order form).
    pub fn derivative(&self) -> Tf2 {
        let num = self.num.map(|r| r.map(|p| p.times_s()));
        let ends_in_zero = |p: &Poly| p.coeffs().last() == Some(&0.0) && p.degree() > 0;
        if ends_in_zero(&self.den) && num.iter().flatten().all(|p| ends_in_zero(p) || p.is_zero()) {
            let drop_s = |p: &Poly| {
                if p.is_zero() {
                    *p
                } else {
                    Poly::new(&p.coeffs()[..p.coeffs().len() - 1])
                }
            };
            Tf2 {
                den: drop_s(&self.den),
                num: num.map(|r| r.map(|p| drop_s(&p))),
            }
        } else {
            Tf2 { den: self.den, num }
        }
    }
}

/// Which output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    Q,
    Qd,
    Theta,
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
    ) -> Result<Self, String> {
        let n = m.nrows();
        let minv = m.clone().cholesky().ok_or("M(q0) is not positive definite")?.inverse();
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
        };
        Ok(StateSpace {
            n,
            a,
            b: bin,
            physical: Some(physical),
        })
    }

    /// The model of a generated robot's drive at M(q₀).
    pub fn of_drive<const N: usize>(m: &[[f64; N]; N], d: &Drive<N>) -> Result<Self, String> {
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

    /// The pair (i, j) with the other joints locked: the 2×2 block of M and the two drives.
    pub fn pair_of_drive<const N: usize>(m: &[[f64; N]; N], d: &Drive<N>, i: usize, j: usize) -> Result<Self, String> {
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
    pub fn freq_response(&self, out: Output, omega: f64) -> Result<DMatrix<C64>, String> {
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
        let singular = || format!("sI − A is singular at ω = {omega} rad/s (a pole on the axis)");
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
    pub fn freq_response_impedance(&self, out: Output, omega: f64) -> Result<DMatrix<C64>, String> {
        let n = self.n;
        let s = C64::new(0.0, omega);
        let p = self.physical.as_ref().ok_or("no physical constants")?;
        let mut z = DMatrix::<C64>::zeros(2 * n, 2 * n);
        for i in 0..n {
            for j in 0..n {
                let mut v = C64::new(p.m[(i, j)], 0.0) * s * s;
                if i == j {
                    v += s * (p.dl[i] + p.dml[i]) + p.k[i];
                    z[(n + i, n + i)] = s * s * p.b[i] + s * (p.dm[i] + p.dml[i]) + p.k[i];
                    z[(i, n + i)] = -(s * p.dml[i] + p.k[i]);
                    z[(n + i, i)] = -(s * p.dml[i] + p.k[i]);
                }
                z[(i, j)] = v;
            }
        }
        let mut rhs = DMatrix::<C64>::zeros(2 * n, n);
        for i in 0..n {
            rhs[(n + i, i)] = C64::new(p.kr[i], 0.0);
        }
        let x = z
            .lu()
            .solve(&rhs)
            .ok_or_else(|| format!("the impedance matrix is singular at ω = {omega} rad/s"))?;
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

//! The dynamics interface of flexjoint: the table of quantities ([`QuantityKind`]), the
//! trait every backend implements ([`RigidDynamics`], [`ElasticDynamics`]: generated
//! code, the run-time backend, the numeric reference, joint-pair views), and the
//! feedback-linearization laws written once over it. `no_std`, allocation-free; generated
//! crates depend on it (through `flexjoint-generated`, which re-exports it).
#![no_std]
#![warn(missing_docs)]
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)]

pub mod quantity;
pub use quantity::{ARG_NAMES, Combined, Layout, QuantityKind};

/// sin/cos for generated code: libm's, with and without `std` (its `sincos` reduces the
/// argument once for both, and is faster here than the platform's; the run-time backend
/// calls the same, so compiled and run-time values agree to the bit).
pub mod math {
    /// (sin x, cos x).
    #[inline(always)]
    pub fn sin_cos(x: f64) -> (f64, f64) {
        libm::sincos(x)
    }

    /// sin x.
    #[inline(always)]
    pub fn sin(x: f64) -> f64 {
        libm::sincos(x).0
    }

    /// cos x.
    #[inline(always)]
    pub fn cos(x: f64) -> f64 {
        libm::sincos(x).1
    }
}

pub mod decoupler;
pub use decoupler::{DecouplerCoefficients, DecouplerStructure, ProperFraction, SimplifiedVariant};
pub mod elastic;
pub use elastic::{Drive, ElasticDynamics, LawError, LawOutput};
pub mod stages;
pub use stages::{LawStages, RateStages};

/// The Christoffel symbols (2.22) from N calls of `mass_matrix_dot`: Ṁ is linear in q̇, so
/// Ṁ(q, e_m) = ∂M/∂q_m, and c_ijk = ½(∂m_ij/∂q_k + ∂m_ik/∂q_j − ∂m_jk/∂q_i). Generated code
/// calls it above `CHRISTOFFEL_TABLE_MAX_JOINTS` joints, where the table is not emitted
/// (docs/scaling.md). One N×N temporary beside the result.
pub fn christoffel_from_mass_matrix_dot<const N: usize>(
    q: &[f64; N],
    mass_matrix_dot: impl Fn(&[f64; N], &[f64; N]) -> [[f64; N]; N],
) -> [[[f64; N]; N]; N] {
    let mut c = [[[0.0; N]; N]; N];
    for m in 0..N {
        let mut e = [0.0; N];
        if let Some(x) = e.get_mut(m) {
            *x = 1.0;
        }
        let d = mass_matrix_dot(q, &e);
        // ∂M/∂q_m enters c_ijm (as ∂m_ij/∂q_k), c_imk (as ∂m_ik/∂q_j) and c_mjk (as −∂m_jk/∂q_i).
        for (ci, di) in c.iter_mut().zip(&d) {
            for (cij, &dij) in ci.iter_mut().zip(di) {
                if let Some(x) = cij.get_mut(m) {
                    *x += 0.5 * dij;
                }
            }
            if let Some(cim) = ci.get_mut(m) {
                for (x, &dik) in cim.iter_mut().zip(di) {
                    *x += 0.5 * dik;
                }
            }
        }
        if let Some(cm) = c.get_mut(m) {
            for (cmj, dj) in cm.iter_mut().zip(&d) {
                for (x, &djk) in cmj.iter_mut().zip(dj) {
                    *x -= 0.5 * djk;
                }
            }
        }
    }
    c
}

/// A closed-form 2×2 transfer matrix G_ij(s) = num[i][j](s) / den(s): descending powers
/// of s, den monic, numerators padded to one length (docs/model.md §4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairTransfer<const D: usize, const K: usize> {
    /// The common denominator, monic.
    pub den: [f64; D],
    /// The numerators, `[i][j]`.
    pub num: [[[f64; K]; 2]; 2],
}

/// Capacity of [`TransferCoefficients`].
pub const TRANSFER_CAPACITY: usize = 16;

/// A pair's transfer matrix with run-time lengths (for choosing the pair at run time).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransferCoefficients {
    /// The common denominator (its first `den_len` entries), monic.
    pub den: [f64; TRANSFER_CAPACITY],
    /// Coefficients of the denominator.
    pub den_len: usize,
    /// The numerators, `[i][j]` (their first `num_len` entries).
    pub num: [[[f64; TRANSFER_CAPACITY]; 2]; 2],
    /// Coefficients of each numerator.
    pub num_len: usize,
}

impl<const D: usize, const K: usize> From<PairTransfer<D, K>> for TransferCoefficients {
    fn from(t: PairTransfer<D, K>) -> Self {
        let mut out = TransferCoefficients {
            den: [0.0; TRANSFER_CAPACITY],
            den_len: D,
            num: [[[0.0; TRANSFER_CAPACITY]; 2]; 2],
            num_len: K,
        };
        for (o, v) in out.den.iter_mut().zip(&t.den) {
            *o = *v;
        }
        for (orow, trow) in out.num.iter_mut().zip(&t.num) {
            for (o, tn) in orow.iter_mut().zip(trow) {
                for (a, b) in o.iter_mut().zip(tn) {
                    *a = *b;
                }
            }
        }
        out.cancel_common_s();
        out
    }
}

impl TransferCoefficients {
    /// Cancels the power of s that divides the denominator and every non-zero numerator
    /// exactly. A gravity-loaded pair's closed form keeps such a factor where its gravity
    /// stiffness vanishes (det P(0) = det K · det K_g = 0, docs/model.md §4); the other
    /// forms have none left, so they are unchanged.
    pub fn cancel_common_s(&mut self) {
        let trailing = |c: &[f64]| c.iter().rev().take_while(|x| **x == 0.0).count();
        let den = self.den.get(..self.den_len).unwrap_or(&self.den);
        let mut k = trailing(den).min(den.len().saturating_sub(1));
        for row in &self.num {
            for n in row {
                let n = n.get(..self.num_len).unwrap_or(n);
                if n.iter().any(|x| *x != 0.0) {
                    k = k.min(trailing(n));
                }
            }
        }
        k = k.min(self.num_len.saturating_sub(1));
        self.den_len -= k;
        self.num_len -= k;
    }
}

/// Why a backend did not evaluate a quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EvalError {
    /// This backend does not compute it (the numeric reference has no Christoffel symbols,
    /// a diagnostic plant model only M, n and U).
    Unavailable(QuantityKind),
    /// The call gave `arguments` joint vectors or an output of `outputs` numbers; the
    /// quantity takes [`QuantityKind::arguments`] and [`QuantityKind::outputs`].
    Shape {
        /// The quantity asked for.
        quantity: QuantityKind,
        /// Joint vectors given.
        arguments: usize,
        /// Numbers of room given for the outputs.
        outputs: usize,
    },
    /// The run-time backend could not run its program (its register file was in use).
    NotRun(QuantityKind),
}

impl core::fmt::Display for EvalError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EvalError::Unavailable(k) => write!(f, "{}: not computed by this backend", k.name()),
            EvalError::Shape {
                quantity,
                arguments,
                outputs,
            } => write!(
                f,
                "{}: called with {arguments} joint vectors and {outputs} outputs; it takes {}",
                quantity.name(),
                quantity.arguments()
            ),
            EvalError::NotRun(k) => write!(f, "{}: the run-time program did not run", k.name()),
        }
    }
}

impl core::error::Error for EvalError {}

/// Checks a call's shape against the table; `Ok` when `args` and `out` fit `quantity`.
#[inline]
pub fn check_shape<const N: usize>(quantity: QuantityKind, args: &[&[f64; N]], out: &[f64]) -> Result<(), EvalError> {
    if args.len() == quantity.arguments() && out.len() == quantity.outputs(N) {
        Ok(())
    } else {
        Err(EvalError::Shape {
            quantity,
            arguments: args.len(),
            outputs: out.len(),
        })
    }
}

/// Rigid-body dynamics of an `N`-joint robot (docs/model.md §2): every quantity of the
/// table [`QuantityKind`], from generated code (a zero-sized robot type), the run-time
/// backend (derived programs), the numeric reference (CRBA, RNEA) or a view of another
/// robot (a joint pair).
///
/// A backend implements one entry point, [`RigidDynamics::evaluate`]; the typed methods
/// are provided on top of it (generated code overrides them with direct calls). Arguments
/// are joint positions `q`, velocities `qd`, accelerations `qdd`, jerks `qddd` and snaps
/// `qdddd` in model order; SI units. A quantity a backend does not provide reads NaN in
/// the typed methods (every consumer refuses non-finite values); [`RigidDynamics::provides`]
/// says which it does.
pub trait RigidDynamics<const N: usize> {
    /// The robot's name.
    fn name(&self) -> &str;
    /// Joint names, in model order.
    fn joint_names(&self) -> [&str; N];
    /// Writes `quantity` at the joint vectors `args` (as many as it takes, in order) into
    /// `out` (its [`QuantityKind::outputs`] numbers, in [`Layout`] order).
    fn evaluate(&self, quantity: QuantityKind, args: &[&[f64; N]], out: &mut [f64]) -> Result<(), EvalError>;
    /// Whether [`RigidDynamics::evaluate`] computes `quantity` (all of them by default).
    fn provides(&self, quantity: QuantityKind) -> bool {
        let _ = quantity;
        true
    }
    /// Solves M(q) x = b (LDLᵀ, [`solve_ldlt`]); `None` when M is not positive definite.
    fn solve_mass_matrix(&self, m: &[[f64; N]; N], b: &[f64; N]) -> Option<[f64; N]> {
        solve_ldlt(m, b)
    }

    /// M(q) (2.10).
    #[inline(always)]
    fn mass_matrix(&self, q: &[f64; N]) -> [[f64; N]; N] {
        let mut m = [[f64::NAN; N]; N];
        read(self, QuantityKind::MassMatrix, &[q], m.as_flattened_mut());
        m
    }
    /// M(q) and n(q, q̇) in one pass ([`Combined::MassMatrixAndBias`]): generated code and the
    /// run-time backend share the kinematics of the two; elsewhere the two calls.
    #[inline(always)]
    fn mass_matrix_and_bias(&self, q: &[f64; N], qd: &[f64; N]) -> ([[f64; N]; N], [f64; N]) {
        (self.mass_matrix(q), self.nonlinear_effects(q, qd))
    }
    /// The relative-degree-3 laws' stages ([`stages::rate_stages`]): M and n at (q, q̇),
    /// q̈ = `accel(M, n)`, then Ṁ q̈ + ṅ. Generated code and the run-time backend run them as
    /// one staged program sharing the kinematics, sin and cos; elsewhere the quantities apart.
    #[inline(always)]
    fn law_stages_rate(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        accel: impl FnOnce(&[[f64; N]; N], &[f64; N]) -> Result<[f64; N], LawError>,
    ) -> Result<RateStages<N>, LawError> {
        stages::rate_stages_apart(self, q, qd, accel)
    }
    /// The relative-degree-4 laws' stages ([`stages::law_stages`]): those of
    /// [`RigidDynamics::law_stages_rate`], then (q⁽³⁾, q⁽⁴⁾) = `jerk(M, q̈, Ṁ q̈ + ṅ)` and
    /// d²/dt² τ, in one staged program where generated.
    #[inline(always)]
    fn law_stages(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        accel: impl FnOnce(&[[f64; N]; N], &[f64; N]) -> Result<[f64; N], LawError>,
        jerk: impl FnOnce(&[[f64; N]; N], &[f64; N], &[f64; N]) -> Result<([f64; N], [f64; N]), LawError>,
    ) -> Result<LawStages<N>, LawError> {
        stages::law_stages_apart(self, q, qd, accel, jerk)
    }
    /// c_ijk (2.22), `[i][j][k]`.
    #[inline(always)]
    fn christoffel(&self, q: &[f64; N]) -> [[[f64; N]; N]; N] {
        let mut c = [[[f64::NAN; N]; N]; N];
        read(
            self,
            QuantityKind::Christoffel,
            &[q],
            c.as_flattened_mut().as_flattened_mut(),
        );
        c
    }
    /// C(q, q̇), C_ij = Σ_k c_ijk q̇_k.
    #[inline(always)]
    fn coriolis_matrix(&self, q: &[f64; N], qd: &[f64; N]) -> [[f64; N]; N] {
        let mut m = [[f64::NAN; N]; N];
        read(self, QuantityKind::CoriolisMatrix, &[q, qd], m.as_flattened_mut());
        m
    }
    /// g(q) = ∂U/∂q.
    #[inline(always)]
    fn gravity_torque(&self, q: &[f64; N]) -> [f64; N] {
        let mut g = [f64::NAN; N];
        read(self, QuantityKind::GravityTorque, &[q], &mut g);
        g
    }
    /// ∂g/∂q, the gravity stiffness (symmetric).
    #[inline(always)]
    fn gravity_stiffness(&self, q: &[f64; N]) -> [[f64; N]; N] {
        let mut k = [[f64::NAN; N]; N];
        read(self, QuantityKind::GravityStiffness, &[q], k.as_flattened_mut());
        k
    }
    /// U(q).
    #[inline(always)]
    fn potential_energy(&self, q: &[f64; N]) -> f64 {
        let mut u = [f64::NAN];
        read(self, QuantityKind::PotentialEnergy, &[q], &mut u);
        let [u] = u;
        u
    }
    /// n = C q̇ + g.
    #[inline(always)]
    fn nonlinear_effects(&self, q: &[f64; N], qd: &[f64; N]) -> [f64; N] {
        let mut n = [f64::NAN; N];
        read(self, QuantityKind::NonlinearEffects, &[q, qd], &mut n);
        n
    }
    /// Ṁ.
    #[inline(always)]
    fn mass_matrix_dot(&self, q: &[f64; N], qd: &[f64; N]) -> [[f64; N]; N] {
        let mut m = [[f64::NAN; N]; N];
        read(self, QuantityKind::MassMatrixDot, &[q, qd], m.as_flattened_mut());
        m
    }
    /// M̈.
    #[inline(always)]
    fn mass_matrix_ddot(&self, q: &[f64; N], qd: &[f64; N], qdd: &[f64; N]) -> [[f64; N]; N] {
        let mut m = [[f64::NAN; N]; N];
        read(self, QuantityKind::MassMatrixDdot, &[q, qd, qdd], m.as_flattened_mut());
        m
    }
    /// ṅ.
    #[inline(always)]
    fn nonlinear_effects_dot(&self, q: &[f64; N], qd: &[f64; N], qdd: &[f64; N]) -> [f64; N] {
        let mut n = [f64::NAN; N];
        read(self, QuantityKind::NonlinearEffectsDot, &[q, qd, qdd], &mut n);
        n
    }
    /// n̈.
    #[inline(always)]
    fn nonlinear_effects_ddot(&self, q: &[f64; N], qd: &[f64; N], qdd: &[f64; N], qddd: &[f64; N]) -> [f64; N] {
        let mut n = [f64::NAN; N];
        read(self, QuantityKind::NonlinearEffectsDdot, &[q, qd, qdd, qddd], &mut n);
        n
    }
    /// C(q, q̇) v, without the C table.
    #[inline(always)]
    fn coriolis_product(&self, q: &[f64; N], qd: &[f64; N], v: &[f64; N]) -> [f64; N] {
        let mut t = [f64::NAN; N];
        read(self, QuantityKind::CoriolisProduct, &[q, qd, v], &mut t);
        t
    }
    /// d/dt [M q̈ + n] = Ṁ q̈ + M q⁽³⁾ + ṅ, in one recursion.
    #[inline(always)]
    fn inverse_dynamics_dot(&self, q: &[f64; N], qd: &[f64; N], qdd: &[f64; N], qddd: &[f64; N]) -> [f64; N] {
        let mut t = [f64::NAN; N];
        read(self, QuantityKind::InverseDynamicsDot, &[q, qd, qdd, qddd], &mut t);
        t
    }
    /// d²/dt² [M q̈ + n] = M̈ q̈ + 2 Ṁ q⁽³⁾ + M q⁽⁴⁾ + n̈, the bracket of law (3.8), in one
    /// recursion.
    #[inline(always)]
    fn inverse_dynamics_ddot(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        qdd: &[f64; N],
        qddd: &[f64; N],
        qdddd: &[f64; N],
    ) -> [f64; N] {
        let mut t = [f64::NAN; N];
        read(
            self,
            QuantityKind::InverseDynamicsDdot,
            &[q, qd, qdd, qddd, qdddd],
            &mut t,
        );
        t
    }
}

/// Evaluates into `out`, leaving it NaN when the backend did not (the typed methods' rule).
#[inline(always)]
fn read<R: RigidDynamics<N> + ?Sized, const N: usize>(r: &R, k: QuantityKind, args: &[&[f64; N]], out: &mut [f64]) {
    if r.evaluate(k, args, out).is_err() {
        out.fill(f64::NAN);
    }
}

/// A reference to a robot is that robot (so controllers can borrow a run-time backend).
impl<T: RigidDynamics<N> + ?Sized, const N: usize> RigidDynamics<N> for &T {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn joint_names(&self) -> [&str; N] {
        (**self).joint_names()
    }
    #[inline(always)]
    fn evaluate(&self, quantity: QuantityKind, args: &[&[f64; N]], out: &mut [f64]) -> Result<(), EvalError> {
        (**self).evaluate(quantity, args, out)
    }
    fn provides(&self, quantity: QuantityKind) -> bool {
        (**self).provides(quantity)
    }
    fn solve_mass_matrix(&self, m: &[[f64; N]; N], b: &[f64; N]) -> Option<[f64; N]> {
        (**self).solve_mass_matrix(m, b)
    }
    #[inline(always)]
    fn mass_matrix_and_bias(&self, q: &[f64; N], qd: &[f64; N]) -> ([[f64; N]; N], [f64; N]) {
        (**self).mass_matrix_and_bias(q, qd)
    }
    #[inline(always)]
    fn law_stages_rate(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        accel: impl FnOnce(&[[f64; N]; N], &[f64; N]) -> Result<[f64; N], LawError>,
    ) -> Result<RateStages<N>, LawError> {
        (**self).law_stages_rate(q, qd, accel)
    }
    #[inline(always)]
    fn law_stages(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        accel: impl FnOnce(&[[f64; N]; N], &[f64; N]) -> Result<[f64; N], LawError>,
        jerk: impl FnOnce(&[[f64; N]; N], &[f64; N], &[f64; N]) -> Result<([f64; N], [f64; N]), LawError>,
    ) -> Result<LawStages<N>, LawError> {
        (**self).law_stages(q, qd, accel, jerk)
    }
}

impl<T: ElasticDynamics<N> + ?Sized, const N: usize> ElasticDynamics<N> for &T {
    fn drive(&self) -> &Drive<N> {
        (**self).drive()
    }
    fn transfer_pair(&self, q: &[f64; N], i: usize, j: usize, theta: bool) -> Option<TransferCoefficients> {
        (**self).transfer_pair(q, i, j, theta)
    }
    fn decoupler_pair(
        &self,
        q: &[f64; N],
        i: usize,
        j: usize,
        structure: DecouplerStructure,
    ) -> Option<DecouplerCoefficients> {
        (**self).decoupler_pair(q, i, j, structure)
    }
}

/// A pivot below this fraction of its diagonal entry means M is not positive definite.
pub const PIVOT_TOLERANCE: f64 = 1e-12;

/// Solves M x = b by LDLᵀ (M symmetric; the upper triangle is read); `None` when a pivot is
/// not positive (M not positive definite, or not finite). The reference of the unrolled
/// solve the generator emits for each robot (`solve_mass_matrix`), same operations in the
/// same order; the run-time backend uses it.
pub fn solve_ldlt<const N: usize>(m: &[[f64; N]; N], b: &[f64; N]) -> Option<[f64; N]> {
    let mut l = [[0.0; N]; N];
    let mut d = [0.0; N];
    for j in 0..N {
        let mut dj = m.get(j)?.get(j).copied()?;
        for k in 0..j {
            let ljk = *l.get(j)?.get(k)?;
            dj -= ljk * ljk * d.get(k)?;
        }
        let mjj = *m.get(j)?.get(j)?;
        if dj <= PIVOT_TOLERANCE * mjj || dj.is_nan() {
            return None;
        }
        *d.get_mut(j)? = dj;
        for i in (j + 1)..N {
            let mut lij = *m.get(j)?.get(i)?;
            for k in 0..j {
                lij -= l.get(i)?.get(k)? * l.get(j)?.get(k)? * d.get(k)?;
            }
            *l.get_mut(i)?.get_mut(j)? = lij / dj;
        }
    }
    let mut y = [0.0; N];
    for i in 0..N {
        let mut yi = *b.get(i)?;
        for k in 0..i {
            yi -= l.get(i)?.get(k)? * y.get(k)?;
        }
        *y.get_mut(i)? = yi;
    }
    let mut x = [0.0; N];
    for i in (0..N).rev() {
        let mut xi = y.get(i)? / d.get(i)?;
        for k in (i + 1)..N {
            xi -= l.get(k)?.get(i)? * x.get(k)?;
        }
        *x.get_mut(i)? = xi;
    }
    Some(x)
}

/// Copies a quantity's `values` into `out` (the generated `evaluate`'s last step).
#[inline]
pub fn write_outputs(quantity: QuantityKind, out: &mut [f64], values: &[f64]) -> Result<(), EvalError> {
    if out.len() != values.len() {
        return Err(EvalError::Shape {
            quantity,
            arguments: quantity.arguments(),
            outputs: out.len(),
        });
    }
    out.copy_from_slice(values);
    Ok(())
}

/// The error of a call no arm of an `evaluate` took: the wrong shape, else a quantity the
/// backend does not compute.
pub fn not_evaluated<const N: usize>(quantity: QuantityKind, args: &[&[f64; N]], out: &[f64]) -> EvalError {
    match check_shape(quantity, args, out) {
        Ok(()) => EvalError::Unavailable(quantity),
        Err(e) => e,
    }
}

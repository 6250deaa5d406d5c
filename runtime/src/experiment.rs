//! LTI decoupling experiments: the linearized plant and a decoupler joined into one linear
//! system, discretized exactly for the control period (ZOH on the controller output c), and
//! closed by two decentralized PIDs — so the continuous-time cancellation of G·D is kept.

use crate::decouple::axes::AxesDecoupler;
use crate::decouple::{Decoupler, Realization};
use crate::lti::{LtiError, Output, StateSpace, zoh};
use crate::pid::{AxisController, AxisLoop};
use crate::trajectory::Profiled;
use nalgebra::{DMatrix, DVector, Matrix2};

/// ẋ = A x + B c + B_w w, y = C x: plant (first 4n states) and decoupler blocks joined; `cv`
/// gives the velocity of a position output (the cascade loops' inner measurement; zero
/// otherwise). The motor torque is u = U_x x + U_c c + w, w the actuator's saturation
/// (sat(u) − u, zero while the limits are inactive).
#[derive(Debug, Clone)]
pub struct Joined {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub bw: DMatrix<f64>,
    pub ux: DMatrix<f64>,
    pub uc: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub cv: DMatrix<f64>,
    /// A decoupler is joined (saturation then keeps the command's direction).
    pub decoupled: bool,
}

/// Joins a 2-joint plant and a realized decoupler; `out` selects the measured output.
pub fn join(ss: &StateSpace, real: &Realization, out: Output) -> Result<Joined, LtiError> {
    if ss.n != 2 {
        return Err(LtiError::NotAPair { joints: ss.n });
    }
    let np = 8;
    let blocks = real.blocks();
    let orders: Vec<usize> = blocks.iter().map(|b| b.order()).collect();
    let n = np + orders.iter().sum::<usize>();
    let offs: Vec<usize> = orders
        .iter()
        .scan(np, |o, k| {
            let r = *o;
            *o += k;
            Some(r)
        })
        .collect();
    let mats: Vec<_> = blocks.iter().map(|s| s.matrices()).collect();
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut b = DMatrix::<f64>::zeros(n, 2);
    let mut bw = DMatrix::<f64>::zeros(n, 2);
    bw.view_mut((0, 0), (np, 2)).copy_from(&ss.b);
    a.view_mut((0, 0), (np, np)).copy_from(&ss.a);
    // The plant input u = Ux x + Uc c.
    let mut ux = DMatrix::<f64>::zeros(2, n);
    let mut uc = DMatrix::<f64>::zeros(2, 2);
    match &real.design() {
        Decoupler::None => uc = DMatrix::identity(2, 2),
        Decoupler::Constant(d) | Decoupler::Svd { pre: d, .. } => uc = DMatrix::from_fn(2, 2, |i, j| d[i][j]),
        Decoupler::Dynamic(_) => {
            for (e, (am, bm, cm, dm)) in mats.iter().enumerate() {
                let (i, j, o, k) = (e / 2, e % 2, offs[e], orders[e]);
                a.view_mut((o, o), (k, k)).copy_from(am);
                for r in 0..k {
                    b[(o + r, j)] += bm[r];
                    ux[(i, o + r)] += cm[r];
                }
                uc[(i, j)] += dm;
            }
        }
        Decoupler::Inverted { .. } => {
            // [1 d12; d21 1] u = c − [C₁ x₁; C₂ x₂]; block 1 (G12/G11) is driven by u₂, block 2 by u₁.
            let (d12, d21) = (mats[0].3, mats[1].3);
            let linv = Matrix2::new(1.0, d12, d21, 1.0)
                .try_inverse()
                .ok_or(LtiError::IllPosedInvertedLoop)?;
            let l = DMatrix::from_fn(2, 2, |i, j| linv[(i, j)]);
            let mut cx = DMatrix::<f64>::zeros(2, n);
            for (e, m) in mats.iter().enumerate() {
                for r in 0..orders[e] {
                    cx[(e, offs[e] + r)] = m.2[r];
                }
            }
            ux = -(&l * &cx);
            uc = l;
            for (e, m) in mats.iter().enumerate() {
                let (o, k) = (offs[e], orders[e]);
                a.view_mut((o, o), (k, k)).copy_from(&m.0);
                let drive = 1 - e;
                for r in 0..k {
                    for col in 0..n {
                        a[(o + r, col)] += m.1[r] * ux[(drive, col)];
                    }
                    for col in 0..2 {
                        b[(o + r, col)] += m.1[r] * uc[(drive, col)];
                    }
                    // The loop filters see the torque applied, saturated or not.
                    bw[(o + r, drive)] += m.1[r];
                }
            }
        }
    }
    let ax = &ss.b * &ux;
    let bc = &ss.b * &uc;
    for r in 0..np {
        for col in 0..n {
            a[(r, col)] += ax[(r, col)];
        }
        for col in 0..2 {
            b[(r, col)] += bc[(r, col)];
        }
    }
    let widen = |cp: DMatrix<f64>| DMatrix::from_fn(2, n, |i, j| if j < np { cp[(i, j)] } else { 0.0 });
    let cv = match out {
        Output::Q => widen(ss.c(Output::Qd)),
        Output::Theta => widen(ss.c(Output::Thetad)),
        Output::Qd | Output::Thetad => DMatrix::zeros(2, n),
    };
    Ok(Joined {
        a,
        b,
        bw,
        ux,
        uc,
        c: widen(ss.c(out)),
        cv,
        decoupled: real.decouples(),
    })
}

/// Joins the whole arm's plant and an n×n decoupler (docs/decouplers.md, "All n axes"):
/// states [plant x (4n); decoupler ξ], u = U_ξ ξ + U_c c + w.
pub fn join_axes(ss: &StateSpace, d: &AxesDecoupler, out: Output) -> Joined {
    let (n, np) = (ss.n, 4 * ss.n);
    let blk = &d.block;
    let nd = blk.order();
    let total = np + nd;
    let mut a = DMatrix::<f64>::zeros(total, total);
    a.view_mut((0, 0), (np, np)).copy_from(&ss.a);
    a.view_mut((0, np), (np, nd)).copy_from(&(&ss.b * &blk.ux));
    a.view_mut((np, np), (nd, nd)).copy_from(&blk.a);
    let mut b = DMatrix::<f64>::zeros(total, n);
    b.view_mut((0, 0), (np, n)).copy_from(&(&ss.b * &blk.uc));
    b.view_mut((np, 0), (nd, n)).copy_from(&blk.b);
    let mut bw = DMatrix::<f64>::zeros(total, n);
    bw.view_mut((0, 0), (np, n)).copy_from(&ss.b);
    bw.view_mut((np, 0), (nd, n)).copy_from(&blk.bw);
    let mut ux = DMatrix::<f64>::zeros(n, total);
    ux.view_mut((0, np), (n, nd)).copy_from(&blk.ux);
    let widen = |cp: DMatrix<f64>| DMatrix::from_fn(n, total, |i, j| if j < np { cp[(i, j)] } else { 0.0 });
    let cv = match out {
        Output::Q => widen(ss.c(Output::Qd)),
        Output::Theta => widen(ss.c(Output::Thetad)),
        Output::Qd | Output::Thetad => DMatrix::zeros(n, total),
    };
    Joined {
        a,
        b,
        bw,
        ux,
        uc: blk.uc.clone(),
        c: widen(ss.c(out)),
        cv,
        decoupled: d.kind.is_some(),
    }
}

/// The joined system sampled with a zero-order hold on c and w: x⁺ = Φ x + Γ c + Γ_w w,
/// exactly while w = 0.
#[derive(Debug, Clone)]
pub struct Sampled {
    pub phi: DMatrix<f64>,
    pub gamma: DMatrix<f64>,
    pub gamma_w: DMatrix<f64>,
    pub ux: DMatrix<f64>,
    pub uc: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub cv: DMatrix<f64>,
    pub period: f64,
    pub decoupled: bool,
}

impl Joined {
    /// Exact ZOH discretization: exp([A B; 0 0] h) = [Φ Γ; 0 I], and Γ_w likewise.
    pub fn sample(&self, period: f64) -> Sampled {
        let (phi, gamma) = zoh(&self.a, &self.b, period);
        Sampled {
            phi,
            gamma,
            gamma_w: zoh(&self.a, &self.bw, period).1,
            ux: self.ux.clone(),
            uc: self.uc.clone(),
            c: self.c.clone(),
            cv: self.cv.clone(),
            period,
            decoupled: self.decoupled,
        }
    }
}

/// A sampled closed-loop run: the outputs y and the motor torques u applied, per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Response<const N: usize = 2> {
    pub t: Vec<f64>,
    pub y: Vec<[f64; N]>,
    pub u: Vec<[f64; N]>,
}

impl<const N: usize> Default for Response<N> {
    fn default() -> Self {
        Response {
            t: Vec::new(),
            y: Vec::new(),
            u: Vec::new(),
        }
    }
}

/// A reference or measurement in the loops' coordinates: `post · v` (Uᵀ v for SVD), or `v`.
pub fn post_map<const N: usize>(post: Option<&[[f64; N]; N]>, v: [f64; N]) -> [f64; N] {
    match post {
        Some(p) => std::array::from_fn(|i| (0..N).fold(0.0, |acc, j| acc + p[i][j] * v[j])),
        None => v,
    }
}

/// Closed-loop run: N decentralized loops at the sampling period on the joined system,
/// tracking `reference` (a step, ramp or sine per joint). `post` maps references and
/// measurements into the controller's coordinates (Uᵀ for SVD). The motor torques are
/// clamped to ±`limit` at each sample and held (for a dynamic decoupler u drifts within the
/// period; the clamp acts at the samples). A clamp conditions the loop (Hanus et al. 1987):
/// the controller outputs that realize the applied torques, c_r = U_c⁻¹(sat(u) − U_x x), drive
/// the decoupler's states and the PIDs' integrals, so that no filter or integral runs on
/// torque that was never applied. While no limit acts the run is the linear one, bit for bit.
/// With `noise`, the loops read y plus one draw of it per sample (the response records y).
pub fn step_response<const N: usize>(
    s: &Sampled,
    loops: [AxisLoop; N],
    post: Option<[[f64; N]; N]>,
    reference: &Profiled<N>,
    t_end: f64,
    limit: [f64; N],
    mut noise: Option<&mut dyn FnMut() -> [f64; N]>,
) -> Response<N> {
    let period = s.period;
    let n = s.phi.nrows();
    let mut ctrl = loops.map(|l| AxisController::new(l, period, f64::INFINITY));
    let map = |v: [f64; N]| post_map(post.as_ref(), v);
    let uc_inv = s.uc.clone().try_inverse();
    let mut x = DVector::<f64>::zeros(n);
    let steps = (t_end / period).round() as usize;
    let mut out = Response {
        t: Vec::with_capacity(steps + 1),
        y: Vec::with_capacity(steps + 1),
        u: Vec::with_capacity(steps + 1),
    };
    // Buffers reused every sample: the products are nalgebra's `mul_to`, the very kernels of
    // `&A * &x`, so the run is the same to the bit without an allocation per sample.
    let (mut y, mut yv) = (DVector::<f64>::zeros(N), DVector::<f64>::zeros(N));
    let (mut c, mut ux, mut fc) = (
        DVector::<f64>::zeros(N),
        DVector::<f64>::zeros(N),
        DVector::<f64>::zeros(N),
    );
    let (mut next, mut gc) = (DVector::<f64>::zeros(n), DVector::<f64>::zeros(n));
    for k in 0..=steps {
        let t = k as f64 * period;
        s.c.mul_to(&x, &mut y);
        s.cv.mul_to(&x, &mut yv);
        let yk: [f64; N] = std::array::from_fn(|i| y[i]);
        let measured = match noise.as_mut() {
            Some(draw) => {
                let n = draw();
                std::array::from_fn(|i| yk[i] + n[i])
            }
            None => yk,
        };
        let r = reference.value(t);
        let (rm, ym, yvm) = (map(r), map(measured), map(std::array::from_fn(|i| yv[i])));
        for i in 0..N {
            c[i] = ctrl[i].output(rm[i], ym[i], yvm[i]);
        }
        s.ux.mul_to(&x, &mut ux);
        s.uc.mul_to(&c, &mut fc);
        let u: [f64; N] = std::array::from_fn(|i| ux[i] + fc[i]);
        out.t.push(t);
        out.y.push(yk);
        if (0..N).all(|i| u[i].abs() <= limit[i]) {
            out.u.push(u);
            for (a, ci) in ctrl.iter_mut().zip(c.iter()) {
                a.condition(*ci);
            }
            s.phi.mul_to(&x, &mut next);
            s.gamma.mul_to(&c, &mut gc);
            next += &gc;
            std::mem::swap(&mut x, &mut next);
            continue;
        }
        // A decoupler keeps the command's direction (see Realization::saturate): c scaled by
        // the largest α that fits, so that the joined system stays decoupled.
        let alpha = if s.decoupled {
            crate::decouple::direction_scale(std::array::from_fn(|i| ux[i]), std::array::from_fn(|i| fc[i]), limit)
        } else {
            None
        };
        if let Some(alpha) = alpha {
            let c_r = &c * alpha;
            let v = &ux + &s.uc * &c_r;
            out.u.push(std::array::from_fn(|i| v[i].clamp(-limit[i], limit[i])));
            for (a, ci) in ctrl.iter_mut().zip(c_r.iter()) {
                a.condition(*ci);
            }
            x = &s.phi * &x + &s.gamma * &c_r;
            continue;
        }
        let applied: [f64; N] = std::array::from_fn(|i| u[i].clamp(-limit[i], limit[i]));
        out.u.push(applied);
        // Conditioned: c_r realizes the applied torques (U_c is the decoupler's direct
        // feedthrough, invertible for every realizable structure; if not, the loops hold).
        let c_r = match &uc_inv {
            Some(inv) => {
                let v = inv * DVector::from_fn(N, |i, _| applied[i] - ux[i]);
                for (a, ci) in ctrl.iter_mut().zip(v.iter()) {
                    a.condition(*ci);
                }
                v
            }
            None => {
                ctrl.iter_mut().for_each(AxisController::hold);
                c.clone()
            }
        };
        // The plant receives exactly the applied torques (w is round-off once conditioned).
        let w = DVector::from_fn(N, |i, _| applied[i] - (ux[i] + (&s.uc * &c_r)[i]));
        x = &s.phi * &x + &s.gamma * &c_r + &s.gamma_w * &w;
    }
    out
}

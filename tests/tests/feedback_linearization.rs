//! Feedback linearization on its matching plant (issue 4): exact q⁽⁴⁾ = v / q⁽³⁾ = v,
//! the thesis's misprints do not linearize, designed tracking, internal dynamics,
//! robustness to model errors, energy conservation.

use flexjoint_cli::robot::builtin_descriptions_dir;
use flexjoint_codegen::RobotModel;
use flexjoint_generated::{ElasticDynamics, LawOutput};
use flexjoint_runtime::control::Law;
use flexjoint_runtime::dynamics::Numeric;
use flexjoint_runtime::integrate::{Tolerance, dopri45};
use flexjoint_runtime::outer::{chain_control, chain_gains};
use flexjoint_runtime::plant::{Model, Plant, State};
use flexjoint_runtime::sim::Failure;
use flexjoint_runtime::trajectory::{Reference, SumOfSines};
use flexjoint_tests::Rng;

const TIGHT: Tolerance = Tolerance {
    rtol: 1e-12,
    atol: 1e-14,
    max_steps: 2_000_000,
};

fn matching_plant(law: Law) -> Model {
    match law {
        Law::Elastic => Model::Elastic,
        Law::DirectDamped => Model::DirectDamped,
        Law::RelativeDamped => Model::RelativeDamped,
        Law::Ejm => Model::Industrial,
    }
}

/// A law variant under test: τ from the state, given a fixed v.
type LawFn<const N: usize> = dyn Fn(&State<N>, &[f64; N]) -> LawOutput<N>;

fn correct<R: ElasticDynamics<N> + Default, const N: usize>(law: Law) -> Box<LawFn<N>> {
    Box::new(move |x, v| law.torque(&R::default(), x, |_, _| *v, false).expect("law evaluates"))
}

/// Worst relative error |mean q⁽ʳ⁾ over [0, T] − v| / |v| over random states, where the
/// mean is read off the integrated closed loop: 4!(q(T) − cubic Taylor)/T⁴ (r = 4), or 3!(…)/T³.
///
/// Integration in the plant's own coordinates has an absolute noise floor on q⁽ʳ⁾ set by the
/// conditioning K/m (about 1 rad/s⁴ on ur5, whose wrists have K/I ≈ 1e8 s⁻², tens of rad/s⁴
/// with its link damping): `v_scale` makes |v| large enough that the relative check
/// measures the law and not that floor (ur5: ×3000, horizon 0.01 s; at ×1000 one of 50 direct-damped states reads 1.07e-6). That it is a floor and
/// not a law error: it falls as 1/|v| and with the horizon, the 2-axis robots meet 1e-6 at
/// ordinary |v|, and the rigid inputs agree entrywise across two independent derivations.
fn exactness<R: ElasticDynamics<N> + Default, const N: usize>(
    law: Law,
    tau: &LawFn<N>,
    states: usize,
    seed: u64,
    v_scale: f64,
) -> f64 {
    exactness_abs::<R, N>(law, tau, states, seed, v_scale, false).0
}

/// (worst relative error, worst absolute error) of the mean q⁽ʳ⁾ against v.
fn exactness_abs<R: ElasticDynamics<N> + Default, const N: usize>(
    law: Law,
    tau: &LawFn<N>,
    states: usize,
    seed: u64,
    v_scale: f64,
    motor_friction: bool,
) -> (f64, f64) {
    let mut plant = Plant::new(R::default(), *R::default().drive(), matching_plant(law));
    plant.motor_friction = motor_friction;
    let mut rng = Rng::new(seed);
    let r = law.relative_degree();
    // The horizon: long enough for the v-term to dominate, short enough to stay near x0.
    let t_end = if v_scale > 1.0 { 0.01 } else { 0.02 };
    let mut worst = 0.0f64;
    let mut worst_abs = 0.0f64;
    for _ in 0..states {
        let q: [f64; N] = rng.array(-2.0, 2.0);
        let x0 = State {
            q,
            qd: rng.array(-1.0, 1.0),
            theta: std::array::from_fn(|i| q[i] + rng.uniform(-0.01, 0.01)),
            thetad: rng.array(-1.0, 1.0),
        };
        let v: [f64; N] = std::array::from_fn(|_| {
            v_scale * rng.uniform(2e3, 2e4) * if rng.uniform(0.0, 1.0) < 0.5 { -1.0 } else { 1.0 }
        });
        let out0 = tau(&x0, &v);
        let mut f = |_t: f64, x: &State<N>| {
            let u = tau(x, &v).tau;
            plant.derivative(x, &u).map_err(|e| Failure::plant(e, x))
        };
        let mut h = 1e-5;
        let (x, _) = dopri45(&mut f, &x0, 0.0, t_end, &mut h, &TIGHT).expect("integrates");
        let fact = if r == 4 { 24.0 } else { 6.0 };
        for (i, vi) in v.iter().enumerate() {
            let t = t_end;
            let mut taylor = x0.q[i] + x0.qd[i] * t + out0.qdd[i] * t * t / 2.0;
            if r == 4 {
                taylor += out0.q3[i] * t.powi(3) / 6.0;
            }
            let mean = fact * (x.q[i] - taylor) / t.powi(r as i32);
            worst = worst.max((mean - vi).abs() / vi.abs());
            worst_abs = worst_abs.max((mean - vi).abs());
        }
    }
    (worst, worst_abs)
}

macro_rules! exactness_tests {
    ($($robot:ident: $n:literal, $v_scale:literal),*) => {$(
        mod $robot {
            use super::*;
            type R = flexjoint_generated::$robot::Robot;
            #[test]
            fn every_law_linearizes_its_plant_exactly() {
                for law in [Law::Elastic, Law::DirectDamped, Law::RelativeDamped, Law::Ejm] {
                    let states = 50;
                    let e = exactness::<R, $n>(law, &*correct::<R, $n>(law), states, 11, $v_scale);
                    assert!(e <= 1e-6, "{}: {law:?}: relative error of q^(r) = v is {e:e}", stringify!($robot));
                }
            }
        }
    )*};
}

exactness_tests!(scara2: 2, 1.0, rr_vertical: 2, 1.0, ur5: 6, 3000.0);

#[test]
fn ur5_exactness_at_fifty_states_and_its_noise_floor() {
    type R = flexjoint_generated::ur5::Robot;
    let e = exactness::<R, 6>(Law::Elastic, &*correct::<R, 6>(Law::Elastic), 50, 12, 1000.0);
    assert!(e <= 1e-6, "ur5 elastic: {e:e}");
    // At |v| ≈ 1e4 the same runs hit the absolute floor, a few rad/s⁴, and no more.
    let (rel, abs) = exactness_abs::<R, 6>(Law::Elastic, &*correct::<R, 6>(Law::Elastic), 20, 13, 1.0, false);
    assert!(
        abs <= 10.0,
        "ur5 elastic at ordinary v: absolute error {abs} rad/s⁴ (relative {rel:e})"
    );
}

#[test]
fn ejm_friction_feedforward_cancels_the_plants_friction() {
    type R = flexjoint_generated::scara2::Robot;
    let with_ff = |x: &State<2>, v: &[f64; 2]| Law::Ejm.torque(&R::default(), x, |_, _| *v, true).unwrap();
    let without = |x: &State<2>, v: &[f64; 2]| Law::Ejm.torque(&R::default(), x, |_, _| *v, false).unwrap();
    let (good, _) = exactness_abs::<R, 2>(Law::Ejm, &with_ff, 30, 14, 1.0, true);
    let (bad, _) = exactness_abs::<R, 2>(Law::Ejm, &without, 30, 14, 1.0, true);
    assert!(good <= 1e-6, "with feedforward: {good:e}");
    assert!(bad > 1e-4, "without feedforward the friction must show: {bad:e}");
}

/// The elastic law with q⁽³⁾ as the thesis's misprinted (3.12): M⁻¹[K(θ − q) − Ṁ q̈ − ṅ].
fn misprint_312<R: ElasticDynamics<N> + Default, const N: usize>(x: &State<N>, v: &[f64; N]) -> LawOutput<N> {
    let k = R::default().drive().stiffness;
    let good = Law::Elastic.torque(&R::default(), x, |_, _| *v, false).unwrap();
    let m = R::default().mass_matrix(&x.q);
    let md = R::default().mass_matrix_dot(&x.q, &x.qd);
    let nd = R::default().nonlinear_effects_dot(&x.q, &x.qd, &good.qdd);
    let rhs: [f64; N] = std::array::from_fn(|i| {
        k[i] * (x.theta[i] - x.q[i]) - (0..N).map(|j| md[i][j] * good.qdd[j]).sum::<f64>() - nd[i]
    });
    let q3 = R::default().solve_mass_matrix(&m, &rhs).unwrap();
    LawOutput {
        tau: R::default().elastic_law(&x.q, &x.qd, &good.qdd, &q3, v),
        qdd: good.qdd,
        q3,
    }
}

#[test]
fn misprinted_laws_do_not_linearize() {
    type R = flexjoint_generated::rr_vertical::Robot;
    const N: usize = 2;
    let misprint_312 = misprint_312::<R, N>;
    let good = exactness::<R, N>(Law::Elastic, &*correct::<R, N>(Law::Elastic), 10, 21, 1.0);
    let bad = exactness::<R, N>(Law::Elastic, &misprint_312, 10, 21, 1.0);
    assert!(good <= 1e-6, "corrected (3.12): {good:e}");
    assert!(bad > 1e-2, "misprinted (3.12) must not linearize, error only {bad:e}");

    // (3.24) as printed: n̈ where d²(n + D_l q̇)/dt² is needed, i.e. without B K⁻¹ D_l q⁽³⁾.
    let misprint_324 = |x: &State<N>, v: &[f64; N]| -> LawOutput<N> {
        let mut out = Law::DirectDamped.torque(&R::default(), x, |_, _| *v, false).unwrap();
        for i in 0..N {
            out.tau[i] -= R::default().drive().rotor_inertia[i] / R::default().drive().stiffness[i]
                * R::default().drive().link_damping[i]
                * out.q3[i];
        }
        out
    };
    let good = exactness::<R, N>(Law::DirectDamped, &*correct::<R, N>(Law::DirectDamped), 10, 22, 1.0);
    let bad = exactness::<R, N>(Law::DirectDamped, &misprint_324, 10, 22, 1.0);
    assert!(good <= 1e-6, "corrected (3.24): {good:e}");
    assert!(bad > 1e-3, "misprinted (3.24) must not linearize, error only {bad:e}");
}

fn reference<const N: usize>() -> SumOfSines<N> {
    SumOfSines {
        offset: [0.2; N],
        terms: vec![
            ([0.5; N], 1.3, 0.0),
            (std::array::from_fn(|i| 0.2 * (i as f64 + 1.0)), 2.9, 0.7),
        ],
    }
}

/// Predicted error of q⁽⁴⁾ + α₃q⁽³⁾ + … = 0 (or order 3) from its initial derivatives, by
/// a fine RK4 on the companion system (independent of the plant).
fn predicted_error(gains: &[f64], e0: &[f64], t: f64) -> f64 {
    let r = gains.len();
    let mut y = e0.to_vec();
    let steps = 20_000;
    let h = t / steps as f64;
    let f = |y: &[f64]| -> Vec<f64> {
        let mut d: Vec<f64> = y[1..].to_vec();
        d.push(-(0..r).map(|k| gains[k] * y[k]).sum::<f64>());
        d
    };
    for _ in 0..steps {
        let k1 = f(&y);
        let y2: Vec<f64> = y.iter().zip(&k1).map(|(a, b)| a + h / 2.0 * b).collect();
        let k2 = f(&y2);
        let y3: Vec<f64> = y.iter().zip(&k2).map(|(a, b)| a + h / 2.0 * b).collect();
        let k3 = f(&y3);
        let y4: Vec<f64> = y.iter().zip(&k3).map(|(a, b)| a + h * b).collect();
        let k4 = f(&y4);
        for i in 0..r {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    y[0]
}

/// Tracks the reference from an initial offset; returns (worst |e − predicted| over the
/// run, |e| at the end) for joint 1, or `None` when the closed loop could not be integrated.
fn tracking<R: ElasticDynamics<N> + Default, const N: usize>(
    law: Law,
    tau: &LawFn<N>,
    poles: &[f64],
    t_end: f64,
) -> Option<(f64, f64)> {
    let mut plant = Plant::new(R::default(), *R::default().drive(), matching_plant(law));
    plant.motor_friction = false;
    let gains = chain_gains(poles).unwrap();
    let yd = reference::<N>();
    let mut x0 = State::at_rest(yd.eval(0.0)[0]);
    x0.q[0] += 1e-3;
    x0.theta[0] += 1e-3;
    let control = |t: f64, x: &State<N>| -> LawOutput<N> {
        let r = yd.eval(t);
        // v from the state's own q̈, q⁽³⁾ (first pass with v = 0 gives them).
        let probe = tau(x, &[0.0; N]);
        let v = chain_control(&gains, &r, &[x.q, x.qd, probe.qdd, probe.q3]);
        tau(x, &v)
    };
    let out0 = tau(&x0, &[0.0; N]);
    let r0 = yd.eval(0.0);
    let e0 = [
        x0.q[0] - r0[0][0],
        x0.qd[0] - r0[1][0],
        out0.qdd[0] - r0[2][0],
        out0.q3[0] - r0[3][0],
    ];
    let mut f = |t: f64, x: &State<N>| {
        plant
            .derivative(x, &control(t, x).tau)
            .map_err(|e| Failure::plant(e, x))
    };
    let mut x = x0;
    let mut h = 1e-4;
    let mut worst = 0.0f64;
    let n_checks = 10;
    for k in 1..=n_checks {
        let (t0, t1) = (
            (k - 1) as f64 * t_end / n_checks as f64,
            k as f64 * t_end / n_checks as f64,
        );
        x = dopri45(&mut f, &x, t0, t1, &mut h, &TIGHT).ok()?.0;
        let e = x.q[0] - yd.eval(t1)[0][0];
        let pred = predicted_error(&gains, &e0[..law.relative_degree()], t1);
        worst = worst.max((e - pred).abs());
    }
    Some((worst, (x.q[0] - yd.eval(t_end)[0][0]).abs()))
}

#[test]
fn tracking_error_decays_at_the_designed_rate() {
    type R = flexjoint_generated::scara2::Robot;
    let poles = [-10.0, -12.0, -14.0, -16.0];
    let (dev, end) = tracking::<R, 2>(Law::Elastic, &*correct::<R, 2>(Law::Elastic), &poles, 3.0).expect("integrates");
    assert!(dev <= 1e-8, "error deviates from the designed e(t) by {dev:e}");
    assert!(end <= 1e-6, "tracking error after the transient {end:e} rad");
    let (dev, end) =
        tracking::<R, 2>(Law::Ejm, &*correct::<R, 2>(Law::Ejm), &[-10.0, -12.0, -14.0], 3.0).expect("integrates");
    assert!(dev <= 1e-8 && end <= 1e-6, "ejm: deviation {dev:e}, final {end:e}");
}

#[test]
fn misprinted_312_does_not_track() {
    type R = flexjoint_generated::scara2::Robot;
    const N: usize = 2;
    let misprint = misprint_312::<R, N>;
    let poles = [-10.0, -12.0, -14.0, -16.0];
    // The same closed loop as the designed one, with the misprinted q⁽³⁾: it errs or diverges.
    if let Some((dev, end)) = tracking::<R, N>(Law::Elastic, &misprint, &poles, 1.0) {
        assert!(
            dev > 1e-4 || end > 1e-4,
            "misprint tracked: deviation {dev:e}, final {end:e}"
        );
    }
}

#[test]
fn relative_damped_internal_dynamics_stay_bounded() {
    type R = flexjoint_generated::scara2::Robot;
    const N: usize = 2;
    let plant = Plant::new(R::default(), *R::default().drive(), Model::RelativeDamped);
    let gains = chain_gains(&[-10.0, -12.0, -14.0]).unwrap();
    let yd = reference::<N>();
    let x0 = State::at_rest(yd.eval(0.0)[0]);
    let mut f = |t: f64, x: &State<N>| {
        let r = yd.eval(t);
        let out = Law::RelativeDamped
            .torque(
                &R::default(),
                x,
                |qdd, _| chain_control(&gains, &r, &[x.q, x.qd, *qdd, [0.0; N]]),
                false,
            )
            .map_err(|e| Failure::Control(e.into()))?;
        plant.derivative(x, &out.tau).map_err(|e| Failure::plant(e, x))
    };
    let mut x = x0;
    let mut h = 1e-4;
    let mut peak = Vec::new();
    for k in 0..10 {
        let mut p = 0.0f64;
        for s in 0..20 {
            let t0 = k as f64 + s as f64 * 0.05;
            x = dopri45(&mut f, &x, t0, t0 + 0.05, &mut h, &Tolerance::default())
                .expect("integrates")
                .0;
            p = p.max(
                (0..N)
                    .map(|i| (x.theta[i] - x.q[i]).abs().max(x.thetad[i].abs()))
                    .fold(0.0, f64::max),
            );
        }
        peak.push(p);
    }
    // The internal state (θ − q, θ̇) stays of the size the reference demands and does not grow.
    let (early, late) = (
        peak[2..5].iter().cloned().fold(0.0, f64::max),
        peak[7..].iter().cloned().fold(0.0, f64::max),
    );
    assert!(late.is_finite() && late < 10.0, "internal state peak {late}");
    assert!(late <= 1.5 * early, "internal dynamics grow: {early} → {late}");
}

#[test]
fn ten_percent_model_errors_keep_the_loop_stable() {
    type R = flexjoint_generated::scara2::Robot;
    const N: usize = 2;
    // The plant: the numeric reference on a model with masses and stiffness off by ±10 %.
    let mut model = RobotModel::load_dir(&builtin_descriptions_dir().join("scara2")).unwrap();
    for (k, j) in model.joints.iter_mut().enumerate() {
        let f = if k == 0 { 1.1 } else { 0.9 };
        j.body.mass *= f;
        j.body.inertia *= f;
    }
    let mut drive = *R::default().drive();
    drive.stiffness = [drive.stiffness[0] * 0.9, drive.stiffness[1] * 1.1];
    let plant = Plant::new(Numeric::new(model), drive, Model::Elastic);
    // A 10 % stiffness error leaves ≈ 0.1 K/m ≈ 7.5e3 s⁻² of spring uncancelled (≈ 87 rad/s):
    // the outer loop must be faster than that. Measured: poles near 8 or 20 rad/s diverge,
    // near 40 rad/s track within 8e-2 rad, near 60, 80, 100, 150 rad/s within 1.5e-2,
    // 3.7e-3, 9.2e-4, 4.4e-4 rad.
    let p = 80.0;
    let gains = chain_gains(&[-p, -1.1 * p, -1.2 * p, -1.3 * p]).unwrap();
    let yd = reference::<N>();
    let x0 = State::at_rest(yd.eval(0.0)[0]);
    let mut f = |t: f64, x: &State<N>| {
        let r = yd.eval(t);
        let out = Law::Elastic
            .torque(
                &R::default(),
                x,
                |qdd, q3| chain_control(&gains, &r, &[x.q, x.qd, *qdd, *q3]),
                false,
            )
            .map_err(|e| Failure::Control(e.into()))?;
        plant.derivative(x, &out.tau).map_err(|e| Failure::plant(e, x))
    };
    let mut x = x0;
    let mut h = 1e-4;
    let mut worst_late = 0.0f64;
    for k in 0..80 {
        let t0 = k as f64 * 0.05;
        x = dopri45(&mut f, &x, t0, t0 + 0.05, &mut h, &Tolerance::default())
            .expect("stays integrable")
            .0;
        if t0 >= 2.0 {
            let r = yd.eval(t0 + 0.05)[0];
            worst_late = worst_late.max((0..N).map(|i| (x.q[i] - r[i]).abs()).fold(0.0, f64::max));
        }
    }
    println!(
        "scara2, elastic law, poles -80…-104, masses ±10 %, stiffness ∓10 %: max tracking error over 2–4 s = {worst_late:.3e} rad"
    );
    assert!(
        worst_late < 1e-2,
        "tracking error {worst_late} rad: the loop is not robust"
    );
}

#[test]
fn undamped_elastic_plant_conserves_energy() {
    fn check<R: ElasticDynamics<N> + Default, const N: usize>(name: &str) {
        let plant = Plant::new(R::default(), *R::default().drive(), Model::Elastic);
        let mut rng = Rng::new(31);
        let q: [f64; N] = rng.array(-1.0, 1.0);
        let x0 = State {
            q,
            qd: rng.array(-1.0, 1.0),
            theta: std::array::from_fn(|i| q[i] + 0.01),
            thetad: rng.array(-1.0, 1.0),
        };
        let e0 = plant.energy(&x0);
        let mut f = |_t: f64, x: &State<N>| plant.derivative(x, &[0.0; N]).map_err(|e| Failure::plant(e, x));
        let mut h = 1e-4;
        let (x, _) = dopri45(&mut f, &x0, 0.0, 0.5, &mut h, &TIGHT).unwrap();
        let drift = (plant.energy(&x) - e0).abs() / e0.abs().max(1.0);
        // rtol 1e-12 per step over thousands of steps (ur5's wrists are stiff): 1e-7 is the budget.
        assert!(drift < 1e-7, "{name}: energy drift {drift:e}");
    }
    check::<flexjoint_generated::scara2::Robot, 2>("scara2");
    check::<flexjoint_generated::rr_vertical::Robot, 2>("rr_vertical");
    check::<flexjoint_generated::ur5::Robot, 6>("ur5");
}

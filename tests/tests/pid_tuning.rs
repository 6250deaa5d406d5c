//! Decentralized PID: tuning to the thesis's specifications, checked by running the discrete
//! controller on the plant, and a clear error when a specification cannot be met.

use flexjoint_runtime::lti::{Rational, Siso, Tf2};
use flexjoint_runtime::metrics::step_metrics;
use flexjoint_runtime::pid::{Pid, PidGains};
use flexjoint_runtime::tune::{Spec, TuningError, tune};

fn diagonal(theta: bool, i: usize) -> Rational {
    let q0 = [0.0, 0.0];
    let tf = if theta {
        let t = flexjoint_generated::scara2::transfer_theta(&q0);
        Tf2::from_arrays(&t.den, &t.num)
    } else {
        let t = flexjoint_generated::scara2::transfer_q(&q0);
        Tf2::from_arrays(&t.den, &t.num)
    };
    Rational::new(tf.num[i][i], tf.den)
}

/// The discrete PID at 1 kHz (zero-order hold) on the plant, unit step: (overshoot %, settling).
fn discrete_run(g: &Rational, gains: PidGains, t_end: f64) -> (f64, Option<f64>) {
    let h = 1e-3;
    let mut plant = Siso::new(g);
    let mut pid = Pid::new(gains, h, f64::INFINITY);
    let (mut t, mut y) = (Vec::new(), Vec::new());
    let steps = (t_end / h) as usize;
    for k in 0..=steps {
        let yk = plant.output(0.0);
        t.push(k as f64 * h);
        y.push(yk);
        let u = pid.step(1.0, yk);
        plant.advance(u, h);
    }
    let m = step_metrics(&t, &y, 1.0, 0.0, 0.02);
    (100.0 * m.overshoot.max(0.0), m.settling_time)
}

#[test]
fn joint_loops_meet_the_thesis_specification() {
    let joint = Spec {
        overshoot_percent: 5.0,
        settling_time: 3.0,
    };
    for i in 0..2 {
        let g = diagonal(false, i);
        let tuned = tune(&g, joint).unwrap_or_else(|e| panic!("axis {}: {e}", i + 1));
        assert!(
            tuned.overshoot_percent <= 5.0 && tuned.settling_time <= 3.0,
            "{tuned:?}"
        );
        // The discrete controller at 1 kHz on the same plant, over a long window, behaves as designed.
        let (os, st) = discrete_run(&g, tuned.gains, 12.0);
        assert!(
            os <= 5.0 * 1.1 + 0.05,
            "axis {}: discrete overshoot {os} % vs design {}",
            i + 1,
            tuned.overshoot_percent
        );
        let st = st.expect("settles");
        assert!(
            st <= 3.0 * 1.1,
            "axis {}: discrete settling {st} s vs design {}",
            i + 1,
            tuned.settling_time
        );
    }
}

#[test]
fn the_thesis_motor_specification_is_reported_unmeetable_for_a_single_pid_on_scara2() {
    // The motor drags the slow link through the spring: θ keeps a slow tail that a single PID
    // on G_θ,11 cannot remove within 0.1 s (a cascade structure is the remedy).
    let e = tune(
        &diagonal(true, 0),
        Spec {
            overshoot_percent: 1.5,
            settling_time: 0.1,
        },
    )
    .unwrap_err();
    assert!(matches!(e, TuningError::Unmeetable { .. }), "{e:?}");
    assert!(
        e.to_string()
            .contains("cannot meet overshoot ≤ 1.5 % and settling ≤ 0.1 s"),
        "{e}"
    );
}

#[test]
fn an_unmeetable_specification_is_a_clear_error() {
    let g = diagonal(false, 0);
    let e = tune(
        &g,
        Spec {
            overshoot_percent: 0.1,
            settling_time: 0.002,
        },
    )
    .unwrap_err();
    match &e {
        TuningError::Unmeetable {
            best_overshoot_percent, ..
        } => assert!(best_overshoot_percent.is_finite()),
        other => panic!("{other:?}"),
    }
    let text = e.to_string();
    assert!(
        text.starts_with("cannot meet overshoot ≤ 0.1 % and settling ≤ 0.002 s: the best stable design reaches"),
        "{text}"
    );
}

#[test]
fn saturation_and_anti_windup() {
    let gains = PidGains {
        kp: 10.0,
        ki: 50.0,
        kd: 0.0,
        tau: 0.001,
        b: 1.0,
    };
    let mut pid = Pid::new(gains, 1e-3, 1.0);
    for _ in 0..2000 {
        assert!(pid.step(1.0, 0.0).abs() <= 1.0);
    }
    // After two saturated seconds the integral has not wound up: a reversed error unsaturates at once.
    let u = pid.step(0.0, 0.2);
    assert!(u < 0.0, "the output follows the reversed error immediately: {u}");
}

#[test]
fn margins_match_the_textbook_loops() {
    use flexjoint_runtime::lti::Poly;
    use flexjoint_runtime::lti::margins;
    // L = 1 / (s (s + 1)): |L| = 1 at ω² = (√5 − 1)/2, PM = 90° − atan ω; no phase crossover.
    let l = Rational::new(Poly::new(&[1.0]), Poly::new(&[1.0, 1.0, 0.0]));
    let m = margins(&l);
    let wc = ((5f64.sqrt() - 1.0) / 2.0).sqrt();
    let pm = 90.0 - wc.atan().to_degrees();
    assert!((m.phase_deg - pm).abs() < 0.05, "{m:?} vs {pm}");
    assert!(m.gain_db.is_infinite());
    // L = k / (s + 1)³: −180° at ω = √3 where |L| = k/8, so GM = 20 log₁₀(8/k).
    let k = 2.0;
    let l = Rational::new(Poly::new(&[k]), Poly::new(&[1.0, 3.0, 3.0, 1.0]));
    let m = margins(&l);
    let gm = 20.0 * (8.0 / k).log10();
    assert!((m.gain_db - gm).abs() < 0.05, "{m:?} vs {gm}");
    // |L| = 1 where (1 + ω²)^{3/2} = 2: ω = √(2^{2/3} − 1); PM = 180° − 3 atan ω.
    let w = (2f64.powf(2.0 / 3.0) - 1.0).sqrt();
    let pm = 180.0 - 3.0 * w.atan().to_degrees();
    assert!((m.phase_deg - pm).abs() < 0.05, "{m:?} vs {pm}");
}

#[test]
fn the_derivative_acts_on_the_measurement_and_b_weights_the_reference() {
    let gains = PidGains {
        kp: 2.0,
        ki: 3.0,
        kd: 50.0,
        tau: 0.01,
        b: 0.25,
    };
    let h = 1e-3;
    let mut pid = Pid::new(gains, h, f64::INFINITY);
    // A reference step with the measurement at rest: no derivative kick, b Kp r + Ki r h.
    let u = pid.step(1.0, 0.0);
    assert!((u - (0.25 * 2.0 + 3.0 * h)).abs() < 1e-15, "{u}");
    // A measurement step with the reference at rest: the filtered derivative of −y,
    // −Kd (y/h) h/(τ + h), beside −Kp y and the integral.
    let mut pid = Pid::new(gains, h, f64::INFINITY);
    pid.step(0.0, 0.0);
    let u = pid.step(0.0, 1.0);
    let expected = -2.0 - 3.0 * h - 50.0 * (1.0 / h) * h / (0.01 + h);
    assert!((u - expected).abs() < 1e-12, "{u} vs {expected}");
}

#[test]
fn the_discrete_two_degree_of_freedom_loop_follows_its_continuous_closed_loop() {
    // G = 1/(s (s + 1)) under a PID with b = 0.5: the sampled loop at 1 kHz against the exact
    // step of F G / (1 + C G), sampled on the same grid (a ZOH costs half a period of delay).
    use flexjoint_runtime::lti::Poly;
    use flexjoint_runtime::tune::closed_loop_step;
    let g = Rational::new(Poly::new(&[1.0]), Poly::new(&[1.0, 1.0, 0.0]));
    let gains = PidGains {
        kp: 4.0,
        ki: 2.0,
        kd: 1.5,
        tau: 0.02,
        b: 0.5,
    };
    let (tc, yc) = closed_loop_step(&gains.closed_loop(&g), 6.0).expect("stable");
    let h = 1e-3;
    let mut plant = Siso::new(&g);
    let mut pid = Pid::new(gains, h, f64::INFINITY);
    let mut worst: f64 = 0.0;
    let mut k = 0;
    for (t, y) in tc.iter().zip(&yc) {
        while (k as f64) * h < *t - 1e-12 {
            let u = pid.step(1.0, plant.output(0.0));
            plant.advance(u, h);
            k += 1;
        }
        worst = worst.max((plant.output(0.0) - y).abs());
    }
    assert!(worst < 5e-3, "discrete vs continuous: {worst}");
    // The weight matters: b = 1 gives a different response.
    let full = PidGains { b: 1.0, ..gains };
    let (_, y1) = closed_loop_step(&full.closed_loop(&g), 6.0).expect("stable");
    let peak = |y: &[f64]| y.iter().copied().fold(0.0, f64::max);
    assert!(peak(&y1) > peak(&yc) + 0.05, "{} vs {}", peak(&y1), peak(&yc));
}

#[test]
fn a_held_integral_does_not_wind_up() {
    // While an actuator behind a decoupler saturates, the loops hold their integrals.
    let gains = PidGains {
        kp: 2.0,
        ki: 50.0,
        kd: 0.0,
        tau: 0.001,
        b: 1.0,
    };
    let (mut held, mut free) = (
        Pid::new(gains, 1e-3, f64::INFINITY),
        Pid::new(gains, 1e-3, f64::INFINITY),
    );
    for _ in 0..1000 {
        held.step_held(1.0, 0.0, true);
        free.step_held(1.0, 0.0, false);
    }
    assert_eq!(held.step(0.0, 0.0), 0.0);
    let wound = free.step(0.0, 0.0);
    assert!((wound - 50.0).abs() < 1e-9, "{wound}");
}

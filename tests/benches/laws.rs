//! Feedback-linearization laws (state form, with the outer loop) and one RK4 step of the
//! industrial plant (5.1). `cargo bench -p flexjoint-tests --bench laws`

use flexjoint_generated::ElasticDynamics;
use flexjoint_runtime::control::Law;
use flexjoint_runtime::integrate::rk4_step;
use flexjoint_runtime::outer::chain_control;
use flexjoint_runtime::plant::{Model, Plant, State};
use std::hint::black_box;

fn main() {
    divan::main();
}

const STATES: usize = 64;

fn states<const N: usize>() -> Vec<State<N>> {
    let mut rng = flexjoint_runtime::sample::XorShift::new(0x9E37_79B9_7F4A_7C15u64, -1.0, 1.0);
    let mut next = move || rng.next_value();
    (0..STATES)
        .map(|_| {
            let q: [f64; N] = std::array::from_fn(|_| next());
            State {
                q,
                qd: std::array::from_fn(|_| next()),
                theta: std::array::from_fn(|i| q[i] + 0.01 * next()),
                thetad: std::array::from_fn(|_| next()),
            }
        })
        .collect()
}

fn law<R: ElasticDynamics<N> + Default, const N: usize>(b: divan::Bencher, law: Law) {
    law_on(b, law, &R::default());
}

fn law_on<R: ElasticDynamics<N>, const N: usize>(b: divan::Bencher, law: Law, robot: &R) {
    let s = states::<N>();
    let gains = [24.0, 50.0, 35.0, 10.0];
    let g = &gains[..law.relative_degree()];
    let yd = [[0.1; N]; 5];
    b.counter(divan::counter::ItemsCount::new(STATES)).bench_local(|| {
        for x in &s {
            let x = black_box(x);
            black_box(
                law.torque(
                    robot,
                    x,
                    |qdd, q3| chain_control(g, &yd, &[x.q, x.qd, *qdd, *q3]),
                    false,
                )
                .ok(),
            );
        }
    });
}

fn rk4<R: ElasticDynamics<N> + Default, const N: usize>(b: divan::Bencher) {
    let plant = Plant::new(R::default(), *R::default().drive(), Model::Industrial);
    let s = states::<N>();
    let u = [1.0; N];
    b.counter(divan::counter::ItemsCount::new(STATES)).bench_local(|| {
        for x in &s {
            let mut f = |y: &State<N>| plant.derivative(y, &u);
            black_box(rk4_step(&mut f, black_box(x), 2.5e-4).ok());
        }
    });
}

macro_rules! robot {
    ($($robot:ident: $n:literal),*) => {$(
        mod $robot {
            use super::*;
            type R = flexjoint_generated::$robot::Robot;
            #[divan::bench]
            fn elastic(b: divan::Bencher) { law::<R, $n>(b, Law::Elastic) }
            #[divan::bench]
            fn direct_damped(b: divan::Bencher) { law::<R, $n>(b, Law::DirectDamped) }
            #[divan::bench]
            fn relative_damped(b: divan::Bencher) { law::<R, $n>(b, Law::RelativeDamped) }
            #[divan::bench]
            fn ejm(b: divan::Bencher) { law::<R, $n>(b, Law::Ejm) }
            #[divan::bench]
            fn rk4_step_industrial(b: divan::Bencher) { rk4::<R, $n>(b) }
        }
    )*};
}

robot!(scara2: 2, rr_vertical: 2, ur5: 6);

/// The law on a joint pair seen through `PairRobot` (the study's view, every quantity the
/// full robot's pair block), against the same law on the robot itself above.
mod pair_view {
    use super::*;
    use flexjoint_runtime::pair::PairRobot;
    #[divan::bench]
    fn ejm_scara2(b: divan::Bencher) {
        let r = flexjoint_generated::scara2::Robot;
        law_on(b, Law::Ejm, &PairRobot::new(&r, 0, 1, [0.0; 2]).unwrap());
    }
    #[divan::bench]
    fn elastic_scara2(b: divan::Bencher) {
        let r = flexjoint_generated::scara2::Robot;
        law_on(b, Law::Elastic, &PairRobot::new(&r, 0, 1, [0.0; 2]).unwrap());
    }
    #[divan::bench]
    fn ejm_ur5_joints_2_3(b: divan::Bencher) {
        let r = flexjoint_generated::ur5::Robot;
        law_on(b, Law::Ejm, &PairRobot::new(&r, 1, 2, [0.0; 6]).unwrap());
    }
}

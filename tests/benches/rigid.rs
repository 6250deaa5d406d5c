//! Generated rigid dynamics vs the numeric reference (RNEA, CRBA) in the same run.
//! `cargo bench -p flexjoint-tests --bench rigid`

use flexjoint_cli::robot::builtin_descriptions_dir;
use flexjoint_codegen::RobotModel;
use flexjoint_generated::RigidDynamics;
use flexjoint_runtime::{crba, rnea};
use std::hint::black_box;

fn main() {
    divan::main();
}

const STATES: usize = 64;

/// Deterministic pseudo-random states, made before timing.
fn states<const N: usize>() -> Vec<[[f64; N]; 4]> {
    let mut rng = flexjoint_runtime::sample::XorShift::new(0x2545_F491_4F6C_DD1Du64, -2.0, 2.0);
    (0..STATES).map(|_| std::array::from_fn(|_| rng.array())).collect()
}

macro_rules! robot_benches {
    ($($robot:ident: $n:literal),*) => {$(
        mod $robot {
            use super::*;
            type R = flexjoint_generated::$robot::Robot;

            fn model() -> RobotModel {
                RobotModel::load_dir(&builtin_descriptions_dir().join(stringify!($robot))).unwrap()
            }

            #[divan::bench]
            fn mass_matrix(b: divan::Bencher) {
                let s = states::<$n>();
                b.counter(divan::counter::ItemsCount::new(STATES)).bench_local(|| for x in &s { black_box(R::default().mass_matrix(black_box(&x[0]))); });
            }
            #[divan::bench]
            fn gravity_torque(b: divan::Bencher) {
                let s = states::<$n>();
                b.counter(divan::counter::ItemsCount::new(STATES)).bench_local(|| for x in &s { black_box(R::default().gravity_torque(black_box(&x[0]))); });
            }
            #[divan::bench]
            fn nonlinear_effects(b: divan::Bencher) {
                let s = states::<$n>();
                b.counter(divan::counter::ItemsCount::new(STATES)).bench_local(|| for x in &s { black_box(R::default().nonlinear_effects(black_box(&x[0]), &x[1])); });
            }
            #[divan::bench]
            fn coriolis_matrix(b: divan::Bencher) {
                let s = states::<$n>();
                b.counter(divan::counter::ItemsCount::new(STATES)).bench_local(|| for x in &s { black_box(R::default().coriolis_matrix(black_box(&x[0]), &x[1])); });
            }
            #[divan::bench]
            fn christoffel(b: divan::Bencher) {
                let s = states::<$n>();
                b.counter(divan::counter::ItemsCount::new(STATES)).bench_local(|| for x in &s { black_box(R::default().christoffel(black_box(&x[0]))); });
            }
            #[divan::bench]
            fn mass_matrix_dot(b: divan::Bencher) {
                let s = states::<$n>();
                b.counter(divan::counter::ItemsCount::new(STATES)).bench_local(|| for x in &s { black_box(R::default().mass_matrix_dot(black_box(&x[0]), &x[1])); });
            }
            #[divan::bench]
            fn mass_matrix_ddot(b: divan::Bencher) {
                let s = states::<$n>();
                b.counter(divan::counter::ItemsCount::new(STATES)).bench_local(|| for x in &s { black_box(R::default().mass_matrix_ddot(black_box(&x[0]), &x[1], &x[2])); });
            }
            #[divan::bench]
            fn nonlinear_effects_dot(b: divan::Bencher) {
                let s = states::<$n>();
                b.counter(divan::counter::ItemsCount::new(STATES)).bench_local(|| for x in &s { black_box(R::default().nonlinear_effects_dot(black_box(&x[0]), &x[1], &x[2])); });
            }
            #[divan::bench]
            fn nonlinear_effects_ddot(b: divan::Bencher) {
                let s = states::<$n>();
                b.counter(divan::counter::ItemsCount::new(STATES)).bench_local(|| for x in &s { black_box(R::default().nonlinear_effects_ddot(black_box(&x[0]), &x[1], &x[2], &x[3])); });
            }
            #[divan::bench]
            fn numeric_crba(b: divan::Bencher) {
                let m = model();
                let mut d = crba::CrbaData::new(&m);
                let s = states::<$n>();
                b.counter(divan::counter::ItemsCount::new(STATES)).bench_local(|| for x in &s { black_box(crba::crba(&m, &mut d, black_box(&x[0]))[(0, 0)]); });
            }
            #[divan::bench]
            fn numeric_rnea_nonlinear(b: divan::Bencher) {
                let m = model();
                let mut d = rnea::RneaData::new(&m);
                let s = states::<$n>();
                let zero = [0.0; $n];
                b.counter(divan::counter::ItemsCount::new(STATES)).bench_local(|| for x in &s { black_box(rnea::rnea(&m, &mut d, black_box(&x[0]), &x[1], &zero)[0]); });
            }
            #[divan::bench]
            fn numeric_rnea_gravity(b: divan::Bencher) {
                let m = model();
                let mut d = rnea::RneaData::new(&m);
                let s = states::<$n>();
                let zero = [0.0; $n];
                b.counter(divan::counter::ItemsCount::new(STATES)).bench_local(|| for x in &s { black_box(rnea::rnea(&m, &mut d, black_box(&x[0]), &zero, &zero)[0]); });
            }
        }
    )*};
}

robot_benches!(scara2: 2, rr_vertical: 2, scara4: 4, ur5: 6);

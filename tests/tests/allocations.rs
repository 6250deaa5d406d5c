//! No heap allocation in generated functions, the laws, the study's controllers, or a plant RK4 step (a counting
//! global allocator; this file is its own test binary, so nothing else runs in it).

use flexjoint_generated::ElasticDynamics;
use flexjoint_runtime::control::Law;
use flexjoint_runtime::decouple::{Decoupler, Kind, Realization, Variant};
use flexjoint_runtime::integrate::rk4_step;
use flexjoint_runtime::lti::Tf2;
use flexjoint_runtime::outer::chain_control;
use flexjoint_runtime::plant::{Model, Plant, State};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    f();
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

fn every_function<R: ElasticDynamics<N>, const N: usize>(robot: &R) -> f64 {
    let q = [0.3; N];
    let x = State {
        q,
        qd: [0.2; N],
        theta: [0.31; N],
        thetad: [0.1; N],
    };
    let mut acc = robot.mass_matrix(&q)[0][0] + robot.christoffel(&q)[0][0][0] + robot.coriolis_matrix(&q, &q)[0][0];
    acc += robot.gravity_torque(&q)[0] + robot.potential_energy(&q) + robot.nonlinear_effects(&q, &q)[0];
    acc += robot.mass_matrix_dot(&q, &q)[0][0] + robot.mass_matrix_ddot(&q, &q, &q)[0][0];
    acc += robot.nonlinear_effects_dot(&q, &q, &q)[0] + robot.nonlinear_effects_ddot(&q, &q, &q, &q)[0];
    acc += robot.coriolis_product(&q, &q, &q)[0] + robot.inverse_dynamics_dot(&q, &q, &q, &q)[0];
    acc += robot.inverse_dynamics_ddot(&q, &q, &q, &q, &q)[0];
    let (m, n) = robot.mass_matrix_and_bias(&q, &q);
    acc += m[0][0] + n[0];
    let st = robot.law_stages(&q, &q, |_, _| Ok(q), |_, _, _| Ok((q, q))).unwrap();
    acc += st.torque_acceleration[0] + robot.law_stages_rate(&q, &q, |_, _| Ok(q)).unwrap().torque_rate[0];
    acc += robot
        .solve_mass_matrix(&robot.mass_matrix(&q), &q)
        .map_or(0.0, |v| v[0]);
    let gains = [1.0, 2.0, 3.0, 4.0];
    let yd = [[0.1; N]; 5];
    for law in [Law::Elastic, Law::DirectDamped, Law::RelativeDamped, Law::Ejm] {
        let g = &gains[..law.relative_degree()];
        let out = law
            .torque(
                robot,
                &x,
                |qdd, q3| chain_control(g, &yd, &[x.q, x.qd, *qdd, *q3]),
                true,
            )
            .unwrap();
        acc += out.tau[0];
    }
    acc += robot.elastic_law(&q, &q, &q, &q, &q)[0] + robot.direct_damped_law(&q, &q, &q, &q, &q)[0];
    acc += robot.relative_damped_law(&q, &q, &q, &q, &q).unwrap()[0] + robot.ejm_law(&q, &q, &q, &q, &q).unwrap()[0];
    for i in 0..N {
        for j in (i + 1)..N {
            acc += robot.transfer_pair(&q, i, j, true).map_or(0.0, |c| c.den[0]);
            for s in flexjoint_generated::DecouplerStructure::ALL {
                acc += robot
                    .decoupler_pair(&q, i, j, s)
                    .map_or(0.0, |c| c.entries[0][1].feedthrough);
            }
        }
    }
    acc
}

fn control_and_plant_step<R: ElasticDynamics<N> + Default, const N: usize>(plant: &Plant<R, N>) -> f64 {
    let x = State {
        q: [0.3; N],
        qd: [0.2; N],
        theta: [0.31; N],
        thetad: [0.1; N],
    };
    let gains = [6.0, 11.0, 6.0];
    let yd = [[0.1; N]; 5];
    let u = Law::Ejm
        .torque(
            &R::default(),
            &x,
            |qdd, _| chain_control(&gains, &yd, &[x.q, x.qd, *qdd, [0.0; N]]),
            true,
        )
        .unwrap()
        .tau;
    let mut f = |s: &State<N>| plant.derivative(s, &u);
    rk4_step(&mut f, &x, 1e-4).unwrap().q[0]
}

/// One decoupled cycle on a ur5 axis pair (joints 2 and 3, the others locked): LPV refresh
/// from the closed-form decoupler at the current q, decoupler output and state update, plant
/// RK4 step.
fn decoupled_cycle_ur5(plant: &Plant<flexjoint_generated::ur5::Robot, 6>, real: &mut Realization) -> f64 {
    let x = State {
        q: [0.1, -0.4, 0.8, 0.3, -1.2, 0.5],
        qd: [0.0; 6],
        theta: [0.1, -0.39, 0.79, 0.3, -1.2, 0.5],
        thetad: [0.0; 6],
    };
    real.refresh(&Decoupler::from_closed_form(&flexjoint_generated::ur5::lpv_inverted_1_2(&x.q)).unwrap());
    let c = [0.5 * (-0.3 - x.q[1]), 0.4 * (0.9 - x.q[2])];
    let u = real.output(c);
    real.advance(c, 1e-3);
    let tau = [0.0, 101.0 * u[0], 101.0 * u[1], 0.0, 0.0, 0.0];
    let mut f = |s: &State<6>| plant.derivative(s, &tau);
    rk4_step(&mut f, &x, 2.5e-4).unwrap().q[0]
}

/// One full decoupled control cycle on scara2 by the numeric re-design (the path of robots
/// without closed-form decouplers): the transfer closed form at the current q, the inverted
/// decoupler's formulas, decoupler output and state update, plant RK4 step.
fn decoupled_cycle(plant: &Plant<flexjoint_generated::scara2::Robot, 2>, real: &mut Realization) -> f64 {
    let x = State {
        q: [0.3, -0.6],
        qd: [0.2, 0.1],
        theta: [0.31, -0.59],
        thetad: [0.0; 2],
    };
    let t = flexjoint_generated::scara2::transfer_q(&x.q);
    let g = Tf2::from_arrays(&t.den, &t.num);
    real.refresh(&Decoupler::formulas(Kind::Inverted, &g).unwrap());
    let c = [0.5 * (1.0 - x.q[0]), 0.4 * (0.0 - x.q[1])];
    let u = real.output(c);
    real.advance(c, 1e-3);
    let tau = [100.0 * u[0], 80.0 * u[1]];
    let mut f = |s: &State<2>| plant.derivative(s, &tau);
    rk4_step(&mut f, &x, 2.5e-4).unwrap().q[0]
}

/// The study's nonlinear-experiment controllers on scara2, and a few states to run them on.
fn study_controllers() -> (
    Vec<flexjoint_study::sampled::NonlinearController<'static, flexjoint_generated::scara2::Robot>>,
    Vec<State<2>>,
) {
    use flexjoint_study::sampled::NonlinearController;
    use flexjoint_study::{Scheme, StudyConfig, loops};
    let tr = flexjoint_study::Transfers::new(&flexjoint_generated::scara2::Robot).unwrap();
    let cfg = StudyConfig::quick();
    let designs = loops::design_all(&tr, &cfg).unwrap();
    let v = Scheme::ALL
        .iter()
        .map(|&scheme| {
            // Limited actuators: the conditioned saturation is on the hot path too.
            NonlinearController::new(
                flexjoint_generated::scara2::Robot,
                scheme,
                1,
                1.0,
                &designs,
                &tr,
                &cfg,
                flexjoint_study::Actuators::Limited,
            )
            .unwrap()
        })
        .collect();
    let states = (0..5)
        .map(|k| {
            let a = k as f64 * 0.3;
            State {
                q: [a.sin(), -0.5 * a],
                qd: [0.2, a.cos()],
                theta: [a.sin() + 1e-3, -0.5 * a],
                thetad: [0.2, a.cos()],
            }
        })
        .collect();
    (v, states)
}

#[test]
fn hot_paths_do_not_allocate() {
    let p2 = Plant::new(
        flexjoint_generated::scara2::Robot,
        *flexjoint_generated::scara2::Robot.drive(),
        Model::Industrial,
    );
    let p6 = Plant::new(
        flexjoint_generated::ur5::Robot,
        *flexjoint_generated::ur5::Robot.drive(),
        Model::Industrial,
    );
    let g0 = {
        let t = flexjoint_generated::scara2::transfer_q(&[0.3, -0.6]);
        Tf2::from_arrays(&t.den, &t.num)
    };
    let mut real = Realization::new(Decoupler::design(Kind::Inverted, &g0).unwrap());
    let g6 = {
        // A pose where the pair hangs (∂g/∂q block positive definite): the inverted decoupler
        // is realizable (with a link above its joint it divides by a right-half-plane zero).
        let t = flexjoint_generated::ur5::transfer_q_1_2(&[0.1, 1.2, 0.8, 0.3, -1.2, 0.5]);
        Tf2::from_arrays(&t.den, &t.num)
    };
    let mut real6 = Realization::new(Decoupler::design(Kind::Inverted, &g6).unwrap());
    // A fixed design.
    let mut fixed = Realization::new(Decoupler::design(Kind::Simplified(Variant::V1), &g0).unwrap());
    // The run-time backend (derived outside the count) runs from its preallocated registers.
    let load = |name: &str| {
        flexjoint_codegen::RobotModel::load_dir(&flexjoint_cli::robot::builtin_descriptions_dir().join(name)).unwrap()
    };
    let runtime2 = flexjoint_runtime::program::InterpretedElastic::<2>::new(&load("scara2")).unwrap();
    let runtime6 = flexjoint_runtime::program::InterpretedElastic::<6>::new(&load("ur5")).unwrap();
    // The study's controllers (designed outside the count): LPV decoupled PIDs and the FL law.
    let (mut study_controllers, states) = study_controllers();
    let mut sink = 0.0;
    let n = count(|| {
        for c in study_controllers.iter_mut() {
            for (k, x) in states.iter().enumerate() {
                let u = flexjoint_runtime::sim::Controller::control(c, k as f64 * 1e-3, x).unwrap();
                sink += u[0] + u[1];
            }
        }
        sink += decoupled_cycle(&p2, &mut real);
        for k in 0..4 {
            let c = [0.1 * k as f64, -0.2];
            sink += fixed.output(c)[0];
            fixed.advance(c, 1e-3);
        }
        sink += decoupled_cycle_ur5(&p6, &mut real6);
        sink += every_function(&flexjoint_generated::scara2::Robot);
        sink += every_function(&flexjoint_generated::ur5::Robot);
        sink += every_function(&runtime2);
        sink += every_function(&runtime6);
        sink += control_and_plant_step(&p2);
        sink += control_and_plant_step(&p6);
    });
    assert!(sink.is_finite());
    assert_eq!(n, 0, "{n} heap allocations");
    // The counter works: a Vec is counted.
    assert!(count(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1);
}

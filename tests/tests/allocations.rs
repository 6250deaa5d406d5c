//! No heap allocation in generated functions, the laws, or a plant RK4 step (a counting
//! global allocator; this file is its own test binary, so nothing else runs in it).

use flexjoint_generated::ElasticDynamics;
use flexjoint_runtime::control::Law;
use flexjoint_runtime::dynamics::{Drive, Generated};
use flexjoint_runtime::integrate::rk4_step;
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

fn every_function<R: ElasticDynamics<N>, const N: usize>() -> f64 {
    let q = [0.3; N];
    let x = State {
        q,
        qd: [0.2; N],
        theta: [0.31; N],
        thetad: [0.1; N],
    };
    let mut acc = R::mass_matrix(&q)[0][0] + R::christoffel(&q)[0][0][0] + R::coriolis_matrix(&q, &q)[0][0];
    acc += R::gravity_torque(&q)[0] + R::potential_energy(&q) + R::nonlinear_effects(&q, &q)[0];
    acc += R::mass_matrix_dot(&q, &q)[0][0] + R::mass_matrix_ddot(&q, &q, &q)[0][0];
    acc += R::nonlinear_effects_dot(&q, &q, &q)[0] + R::nonlinear_effects_ddot(&q, &q, &q, &q)[0];
    acc += R::solve_mass_matrix(&R::mass_matrix(&q), &q).map_or(0.0, |v| v[0]);
    let gains = [1.0, 2.0, 3.0, 4.0];
    let yd = [[0.1; N]; 5];
    for law in [Law::Elastic, Law::DirectDamped, Law::RelativeDamped, Law::Ejm] {
        let g = &gains[..law.relative_degree()];
        let out = law
            .torque::<R, N>(&x, |qdd, q3| chain_control(g, &yd, &[x.q, x.qd, *qdd, *q3]), true)
            .unwrap();
        acc += out.tau[0];
    }
    acc += R::elastic_law(&q, &q, &q, &q, &q)[0] + R::direct_damped_law(&q, &q, &q, &q, &q)[0];
    acc += R::relative_damped_law(&q, &q, &q, &q, &q).unwrap()[0] + R::ejm_law(&q, &q, &q, &q, &q).unwrap()[0];
    acc
}

fn control_and_plant_step<R: ElasticDynamics<N>, const N: usize>(plant: &Plant<Generated<R>, N>) -> f64 {
    let x = State {
        q: [0.3; N],
        qd: [0.2; N],
        theta: [0.31; N],
        thetad: [0.1; N],
    };
    let gains = [6.0, 11.0, 6.0];
    let yd = [[0.1; N]; 5];
    let u = Law::Ejm
        .torque::<R, N>(
            &x,
            |qdd, _| chain_control(&gains, &yd, &[x.q, x.qd, *qdd, [0.0; N]]),
            true,
        )
        .unwrap()
        .tau;
    let mut f = |s: &State<N>| plant.derivative(s, &u);
    rk4_step(&mut f, &x, 1e-4).unwrap().q[0]
}

#[test]
fn hot_paths_do_not_allocate() {
    let p2 = Plant::new(
        Generated::<flexjoint_generated::scara2::Robot>::new(),
        Drive::of::<flexjoint_generated::scara2::Robot>(),
        Model::Industrial,
    );
    let p6 = Plant::new(
        Generated::<flexjoint_generated::ur5::Robot>::new(),
        Drive::of::<flexjoint_generated::ur5::Robot>(),
        Model::Industrial,
    );
    let mut sink = 0.0;
    let n = count(|| {
        sink += every_function::<flexjoint_generated::scara2::Robot, 2>();
        sink += every_function::<flexjoint_generated::ur5::Robot, 6>();
        sink += control_and_plant_step(&p2);
        sink += control_and_plant_step(&p6);
    });
    assert!(sink.is_finite());
    assert_eq!(n, 0, "{n} heap allocations");
    // The counter works: a Vec is counted.
    assert!(count(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1);
}

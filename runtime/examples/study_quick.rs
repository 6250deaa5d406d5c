use flexjoint_runtime::linear::{Output, Tf2};
use flexjoint_runtime::study::{self, Experiment, StudyConfig, Transfers};
fn main() {
    let tr = Transfers {
        q: |q| {
            let t = flexjoint_generated::scara2::transfer_q(q);
            Tf2::from_arrays(&t.den, &t.num)
        },
        theta: |q| {
            let t = flexjoint_generated::scara2::transfer_theta(q);
            Tf2::from_arrays(&t.den, &t.num)
        },
    };
    let quick = std::env::args().nth(1).is_some();
    let cfg = if quick {
        StudyConfig::quick()
    } else {
        StudyConfig::thesis()
    };
    let t0 = std::time::Instant::now();
    let r = study::run::<flexjoint_generated::scara2::Robot>(tr, &cfg, &mut |s, d, t| {
        if d == t {
            eprintln!("{s} done {:.1}s", t0.elapsed().as_secs_f64())
        }
    })
    .unwrap();
    for row in &r.tuning {
        println!(
            "tune {:?} {:?} ax{} meets {} os {:.2} st {:.3}",
            row.output, row.system, row.axis, row.meets, row.achieved.overshoot_percent, row.achieved.settling_time
        );
    }
    for row in r
        .rows
        .iter()
        .filter(|r| r.target == 1.0 || r.experiment == Experiment::Lpv)
    {
        if row.experiment == Experiment::Lti && row.output != Output::Q && row.output != Output::Theta {
            continue;
        }
        println!(
            "{} {:?} {} moved{} ax{} ref{} rmse {:.4e} os {:.4e} st {:?}",
            row.experiment.name(),
            row.output,
            row.system,
            row.moved_axis,
            row.axis,
            row.reference,
            row.metrics.rmse,
            row.metrics.overshoot,
            row.metrics.settling_time
        );
    }
    println!("{:?}", r.costs);
    println!("total {:.1}s", t0.elapsed().as_secs_f64());
}

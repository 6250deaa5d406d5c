use flexjoint_runtime::linear::Output;
use flexjoint_runtime::linear::Tf2;
use flexjoint_runtime::pid::{Spec, tune_cascade};
use flexjoint_runtime::study::systems::{System, Transfers, decoupler, diagonal};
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
    let args: Vec<f64> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    let (vos, vst, qvst) = (args[0], args[1], args[2]);
    for out in [Output::Q, Output::Theta, Output::Qd, Output::Thetad] {
        let base = match out {
            Output::Qd => Output::Q,
            Output::Thetad => Output::Theta,
            o => o,
        };
        let vel = base != out;
        let g = tr.of(base, &[0.0, 0.0]);
        for sys in System::ALL {
            let d = match decoupler(sys, &g, 1.0, 10.0) {
                Ok(d) => d,
                Err(e) => {
                    println!("{out:?} {sys:?} design {e}");
                    continue;
                }
            };
            let diag = diagonal(sys, &d, &g).map(|r| if vel { flexjoint_runtime::pid::times_s(&r) } else { r });
            for (i, gi) in diag.iter().enumerate() {
                let r = match out {
                    Output::Q => flexjoint_runtime::pid::tune_below(
                        gi,
                        Spec {
                            overshoot_percent: 5.0,
                            settling_time: 3.0,
                        },
                        args[3],
                    )
                    .map(|t| format!("{:.2}% {:.3}s", t.overshoot_percent, t.settling_time)),
                    Output::Theta => tune_cascade(
                        gi,
                        Spec {
                            overshoot_percent: vos,
                            settling_time: vst,
                        },
                        Spec {
                            overshoot_percent: 1.5,
                            settling_time: 0.1,
                        },
                        args[3],
                    )
                    .map(|t| {
                        format!(
                            "{:.2}% {:.3}s {} (v {:.2}% {:.3}s {})",
                            t.position.overshoot_percent,
                            t.position.settling_time,
                            t.position_meets,
                            t.velocity.overshoot_percent,
                            t.velocity.settling_time,
                            t.velocity_meets
                        )
                    }),
                    Output::Qd => flexjoint_runtime::pid::tune_below(
                        gi,
                        Spec {
                            overshoot_percent: vos,
                            settling_time: qvst,
                        },
                        args[3],
                    )
                    .map(|t| format!("{:.2}% {:.3}s", t.overshoot_percent, t.settling_time)),
                    Output::Thetad => flexjoint_runtime::pid::tune_below(
                        gi,
                        Spec {
                            overshoot_percent: vos,
                            settling_time: vst,
                        },
                        args[3],
                    )
                    .map(|t| format!("{:.2}% {:.3}s", t.overshoot_percent, t.settling_time)),
                };
                println!(
                    "{out:?} {sys:?} axis{} deg {}/{}: {}",
                    i + 1,
                    gi.num.degree(),
                    gi.den.degree(),
                    r.map_err(|e| e.to_string()).unwrap_or_else(|e| e)
                );
            }
        }
    }
}

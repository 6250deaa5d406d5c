//! The run-time backend: a robot description that has no compiled code runs through the
//! generator's own derivation and lowering, executed by [`Tape`]s into one preallocated
//! register file. Same expressions, same constants, same operation order as the generated
//! code, so a built-in robot gives the compiled code's numbers; nothing is allocated per call.

use flexjoint_generated::{
    ARG_NAMES, Combined, DecouplerCoefficients, DecouplerStructure, Drive, ElasticDynamics, EvalError, LawError,
    LawStages, ProperFraction, QuantityKind, RateStages, RigidDynamics, TRANSFER_CAPACITY, TransferCoefficients,
    check_shape,
};
use flexjoint_model::RobotModel;
use flexjoint_symbolic::decoupler::LPV_CLOSED_FORM_MAX_JOINTS;
use flexjoint_symbolic::dynamics::DeriveError;
use flexjoint_symbolic::dynamics::LAW_STAGE_ORDERS;
use flexjoint_symbolic::lower::{Leaf, Program};
use flexjoint_symbolic::tape::Tape;
use flexjoint_symbolic::transfer::{PairTransfer, gravity_loads_pair};
use std::cell::RefCell;

/// Most joints the run-time backend is compiled for (each joint count is its own
/// monomorphized code); larger robots run by joint pair (`--pair`) or on the numeric backend.
pub const MAX_RUNTIME_JOINTS: usize = 12;

/// The drive constants of a model's table; an error when it has none or its size is not N.
pub fn drive_of_model<const N: usize>(model: &RobotModel) -> Result<Drive<N>, BackendError> {
    let ts = (model.transmissions.as_deref()).ok_or_else(|| BackendError::NoTable(model.name.clone()))?;
    if ts.len() != N {
        return Err(BackendError::JointCount {
            robot: model.name.clone(),
            joints: ts.len(),
            expected: N,
        });
    }
    let f = |g: &dyn Fn(&flexjoint_model::Transmission) -> f64| std::array::from_fn(|i| g(&ts[i]));
    Ok(Drive {
        gear_ratio: f(&|t| t.gear_ratio),
        rotor_inertia: f(&|t| t.reflected_rotor_inertia()),
        stiffness: f(&|t| t.stiffness),
        transmission_damping: f(&|t| t.transmission_damping),
        link_damping: f(&|t| t.link_damping),
        motor_damping: f(&|t| t.reflected_motor_damping()),
        torque_constant: f(&|t| t.torque_constant),
        friction_max: f(&|t| t.friction_max),
        friction_speed: f(&|t| t.friction_speed),
        motor_torque_limit: model
            .motor_torque_limits()
            .and_then(|v| v.try_into().ok())
            .unwrap_or([f64::INFINITY; N]),
        current_bandwidth: f(&|t| t.current_bandwidth()),
        encoder_counts: f(&|t| t.encoder_resolution()),
    })
}

/// Why a model cannot run on the run-time backend.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BackendError {
    #[error(transparent)]
    Derive(#[from] DeriveError),
    #[error("robot '{robot}' has {joints} joints; this command was built for {expected}")]
    JointCount {
        robot: String,
        joints: usize,
        expected: usize,
    },
    #[error("robot '{0}' has no transmission table (transmissions.toml); elastic quantities need one")]
    NoTable(String),
    #[error("robot '{robot}', joints {i} and {j}: {source}")]
    Transfer {
        robot: String,
        i: usize,
        j: usize,
        source: flexjoint_symbolic::transfer::TransferError,
    },
    #[error("robot '{robot}', joints {i} and {j}: transfer degree {degree} above the capacity {TRANSFER_CAPACITY}")]
    TransferDegree {
        robot: String,
        i: usize,
        j: usize,
        degree: usize,
    },
}

/// The rigid dynamics of any model, run from derived programs.
#[derive(Debug)]
pub struct Interpreted<const N: usize> {
    name: String,
    joint_names: Vec<String>,
    tapes: Vec<(QuantityKind, Tape)>,
    regs: RefCell<Vec<f64>>,
    /// The outputs of the lowered ∂g/∂q: which entries are identically zero.
    gravity_stiffness: Vec<Leaf>,
    /// M(q) and n(q, q̇) in one program, and the room its outputs are written to.
    mass_and_bias: Option<Tape>,
    combined_out: RefCell<Vec<f64>>,
    /// The laws' stages, as the generated `law_stage_*` compute them.
    law_stages: Option<LawStageTapes>,
}

/// The laws' three stages: each tape computes its stage's outputs and then the values it
/// hands on (written to `carry` at its slots).
#[derive(Debug)]
struct LawStageTapes {
    stages: Vec<(Tape, Vec<usize>)>,
    carry: RefCell<Vec<f64>>,
    out: RefCell<Vec<f64>>,
}

impl<const N: usize> Interpreted<N> {
    /// Derives and lowers every quantity of `model` exactly as the generator does.
    pub fn new(model: &RobotModel) -> Result<Self, BackendError> {
        if model.dof() != N {
            return Err(BackendError::JointCount {
                robot: model.name.clone(),
                joints: model.dof(),
                expected: N,
            });
        }
        let flexjoint_symbolic::dynamics::EntryPoints {
            quantities: lowered,
            combined,
            law_stages,
        } = flexjoint_symbolic::dynamics::lowered_entry_points(model)?;
        let law_stages = law_stages.map(|ls| {
            let stages: Vec<(Tape, Vec<usize>)> = (ls.staged.stages.iter())
                .enumerate()
                .map(|(k, st)| {
                    let mut program = st.program.clone();
                    program.outputs.extend(st.stores.iter().map(|(_, l)| *l));
                    let orders = LAW_STAGE_ORDERS.get(k).map_or(0, |o| *o as usize);
                    let tape = Tape::new(&program, N, orders, ls.staged.carried);
                    (tape, st.stores.iter().map(|(slot, _)| *slot).collect())
                })
                .collect();
            let longest = stages.iter().map(|(t, _)| t.outputs()).max().unwrap_or(0);
            LawStageTapes {
                stages,
                carry: RefCell::new(vec![0.0; ls.staged.carried]),
                out: RefCell::new(vec![0.0; longest]),
            }
        });
        let mass_and_bias = (combined.iter())
            .find(|c| c.combined == Combined::MassMatrixAndBias)
            .map(|c| Tape::new(&c.program, N, c.combined.orders() as usize, 0));
        let gravity_stiffness = (lowered.iter())
            .find(|l| l.kind == QuantityKind::GravityStiffness)
            .map(|l| l.program.outputs.clone())
            .unwrap_or_default();
        let tapes: Vec<(QuantityKind, Tape)> = (lowered.into_iter())
            .map(|l| (l.kind, Tape::new(&l.program, N, l.kind.orders() as usize, 0)))
            .collect();
        let registers = (tapes.iter().map(|(_, t)| t.registers()))
            .chain(mass_and_bias.iter().map(Tape::registers))
            .chain(
                law_stages
                    .iter()
                    .flat_map(|ls| ls.stages.iter().map(|(t, _)| t.registers())),
            )
            .max()
            .unwrap_or(0);
        Ok(Interpreted {
            name: model.name.clone(),
            joint_names: model.driven_joints().map(|j| j.name.clone()).collect(),
            tapes,
            regs: RefCell::new(vec![0.0; registers]),
            gravity_stiffness,
            combined_out: RefCell::new(vec![0.0; Combined::MassMatrixAndBias.outputs(N)]),
            mass_and_bias,
            law_stages,
        })
    }

    /// Runs law stage `stage` on the joint vectors `orders`: `read` gets its outputs, and
    /// the values it hands on are written to `carry`. Does nothing (the caller's outputs stay
    /// NaN, which every consumer refuses) when there is no staged program or the register
    /// file is in use.
    fn law_stage(&self, stage: usize, orders: &[&[f64]], carry: &mut [f64], read: impl FnOnce(&[f64])) {
        let Some(ls) = &self.law_stages else {
            return;
        };
        let (Some((tape, slots)), Ok(mut regs), Ok(mut out)) = (
            ls.stages.get(stage),
            self.regs.try_borrow_mut(),
            ls.out.try_borrow_mut(),
        ) else {
            return;
        };
        let Some(out) = out.get_mut(..tape.outputs()) else {
            return;
        };
        if tape.run(orders, carry, &mut regs, out) {
            let (own, handed) = out.split_at(out.len().saturating_sub(slots.len()));
            for (&slot, &x) in slots.iter().zip(handed) {
                if let Some(c) = carry.get_mut(slot) {
                    *c = x;
                }
            }
            read(own);
        }
    }

    /// The three stage functions over `carry`, as the generated `law_stage_*`.
    #[allow(clippy::type_complexity)]
    fn stage_functions(
        &self,
    ) -> (
        impl FnOnce(&[f64; N], &[f64; N], &mut [f64]) -> ([[f64; N]; N], [f64; N]) + '_,
        impl FnOnce(&[f64; N], &[f64; N], &[f64; N], &mut [f64]) -> [f64; N] + '_,
        impl FnOnce(&[f64; N], &[f64; N], &[f64; N], &[f64; N], &[f64; N], &mut [f64]) -> [f64; N] + '_,
    ) {
        let first = |q: &[f64; N], qd: &[f64; N], carry: &mut [f64]| {
            let (mut m, mut n) = ([[f64::NAN; N]; N], [f64::NAN; N]);
            self.law_stage(0, &[q, qd], carry, |o| {
                let (mo, no) = o.split_at(N * N);
                m.as_flattened_mut().copy_from_slice(mo);
                n.copy_from_slice(no);
            });
            (m, n)
        };
        let second = |q: &[f64; N], qd: &[f64; N], qdd: &[f64; N], carry: &mut [f64]| {
            let mut r = [f64::NAN; N];
            self.law_stage(1, &[q, qd, qdd], carry, |o| r.copy_from_slice(o));
            r
        };
        let third = |q: &[f64; N], qd: &[f64; N], qdd: &[f64; N], q3: &[f64; N], q4: &[f64; N], carry: &mut [f64]| {
            let mut r = [f64::NAN; N];
            self.law_stage(2, &[q, qd, qdd, q3, q4], carry, |o| r.copy_from_slice(o));
            r
        };
        (first, second, third)
    }

    /// Operations per quantity (a size measure, for the bench).
    pub fn operations(&self) -> Vec<(&'static str, usize)> {
        (self.tapes.iter().map(|(k, t)| (k.name(), t.len())))
            .chain(
                self.mass_and_bias
                    .iter()
                    .map(|t| (Combined::MassMatrixAndBias.name(), t.len())),
            )
            .collect()
    }
}

impl<const N: usize> RigidDynamics<N> for Interpreted<N> {
    fn name(&self) -> &str {
        &self.name
    }
    fn joint_names(&self) -> [&str; N] {
        std::array::from_fn(|i| self.joint_names.get(i).map_or("", String::as_str))
    }
    /// The combined program's tape, as the generated `mass_matrix_and_bias` computes it
    /// (NaN, which every consumer refuses, if the register file were in use).
    fn mass_matrix_and_bias(&self, q: &[f64; N], qd: &[f64; N]) -> ([[f64; N]; N], [f64; N]) {
        let mut m = [[f64::NAN; N]; N];
        let mut n = [f64::NAN; N];
        let Some(tape) = &self.mass_and_bias else {
            return (self.mass_matrix(q), self.nonlinear_effects(q, qd));
        };
        if let (Ok(mut regs), Ok(mut out)) = (self.regs.try_borrow_mut(), self.combined_out.try_borrow_mut())
            && tape.run(&[q.as_slice(), qd.as_slice()], &[], &mut regs, &mut out)
        {
            let (mo, no) = out.split_at(N * N);
            m.as_flattened_mut().copy_from_slice(mo);
            n.copy_from_slice(no);
        }
        (m, n)
    }
    /// The staged program's tapes, as the generated `law_stages_rate` (without one, the
    /// quantities apart, as generated code above `LAW_STAGES_MAX_JOINTS`). The carry array
    /// is borrowed for the whole call: a nested call (from `accel`) finds it in use and
    /// computes NaN, which the laws refuse.
    fn law_stages_rate(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        accel: impl FnOnce(&[[f64; N]; N], &[f64; N]) -> Result<[f64; N], LawError>,
    ) -> Result<RateStages<N>, LawError> {
        // Without a staged program, the quantities apart: the generated code's default too.
        let Some(ls) = &self.law_stages else {
            return flexjoint_generated::stages::rate_stages_apart(self, q, qd, accel);
        };
        let mut carry = ls.carry.try_borrow_mut().ok();
        let carry: &mut [f64] = carry.as_deref_mut().map_or(&mut [], |c| c.as_mut_slice());
        let (first, second, _) = self.stage_functions();
        flexjoint_generated::stages::rate_stages(q, qd, accel, carry, first, second)
    }
    /// The staged program's tapes, as the generated `law_stages` (see `law_stages_rate`).
    fn law_stages(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        accel: impl FnOnce(&[[f64; N]; N], &[f64; N]) -> Result<[f64; N], LawError>,
        jerk: impl FnOnce(&[[f64; N]; N], &[f64; N], &[f64; N]) -> Result<([f64; N], [f64; N]), LawError>,
    ) -> Result<LawStages<N>, LawError> {
        let Some(ls) = &self.law_stages else {
            return flexjoint_generated::stages::law_stages_apart(self, q, qd, accel, jerk);
        };
        let mut carry = ls.carry.try_borrow_mut().ok();
        let carry: &mut [f64] = carry.as_deref_mut().map_or(&mut [], |c| c.as_mut_slice());
        let (first, second, third) = self.stage_functions();
        flexjoint_generated::stages::law_stages(q, qd, accel, jerk, carry, first, second, third)
    }
    /// Runs the quantity's tape. Every quantity is derived and the register file is never
    /// borrowed twice (nothing calls back), so this runs; were it not to, the error says so.
    fn evaluate(&self, quantity: QuantityKind, args: &[&[f64; N]], out: &mut [f64]) -> Result<(), EvalError> {
        check_shape(quantity, args, out)?;
        let tape = (self.tapes.iter().find(|(k, _)| *k == quantity)).ok_or(EvalError::Unavailable(quantity))?;
        let mut orders: [&[f64]; ARG_NAMES.len()] = [&[]; ARG_NAMES.len()];
        for (o, a) in orders.iter_mut().zip(args) {
            *o = a.as_slice();
        }
        let mut regs = self.regs.try_borrow_mut().map_err(|_| EvalError::NotRun(quantity))?;
        if tape.1.run(&orders[..args.len()], &[], &mut regs, out) {
            Ok(())
        } else {
            Err(EvalError::NotRun(quantity))
        }
    }
}

/// One pair's closed forms: programs from (m_ii, m_ij, m_jj) to the flat coefficients.
#[derive(Debug)]
struct PairTapes {
    i: usize,
    j: usize,
    /// Gravity loads the pair: the tapes read its block of ∂g/∂q after that of M.
    gravity: bool,
    /// (tape, den length, numerator length) for q and for θ.
    forms: [(Tape, usize, usize); 2],
    /// The decouplers' closed forms: (structure, tape, each entry's order).
    decouplers: Vec<(DecouplerStructure, Tape, [[usize; 2]; 2])>,
}

/// The table as the generated code has it (constants printed as shortest decimals, then
/// read back): what both backends compute with.
pub fn emitted_drive<const N: usize>(model: &RobotModel) -> Result<Drive<N>, BackendError> {
    let mut drive = drive_of_model::<N>(model)?;
    for field in [
        &mut drive.gear_ratio,
        &mut drive.rotor_inertia,
        &mut drive.stiffness,
        &mut drive.transmission_damping,
        &mut drive.link_damping,
        &mut drive.motor_damping,
        &mut drive.torque_constant,
        &mut drive.friction_max,
        &mut drive.friction_speed,
    ] {
        for v in field.iter_mut() {
            *v = flexjoint_symbolic::lower::emitted_value(*v);
        }
    }
    Ok(drive)
}

/// The run-time backend of an elastic robot: rigid programs, the table, and the transfer
/// closed forms of every joint pair.
#[derive(Debug)]
pub struct InterpretedElastic<const N: usize> {
    rigid: Interpreted<N>,
    drive: Drive<N>,
    pairs: Vec<PairTapes>,
    coefficients: RefCell<Vec<f64>>,
}

impl<const N: usize> InterpretedElastic<N> {
    pub fn new(model: &RobotModel) -> Result<Self, BackendError> {
        let rigid = Interpreted::new(model)?;
        let ts = model
            .transmissions
            .as_deref()
            .ok_or_else(|| BackendError::NoTable(model.name.clone()))?;
        let drive = emitted_drive::<N>(model)?;
        let mut pairs = Vec::new();
        let mut registers = rigid.regs.borrow().len();
        let mut longest = 0;
        for i in 0..N {
            for j in (i + 1)..N {
                let gravity = gravity_loads_pair(&rigid.gravity_stiffness, N, i, j);
                let mut pt =
                    PairTransfer::derive([&ts[i], &ts[j]], gravity).map_err(|source| BackendError::Transfer {
                        robot: model.name.clone(),
                        i,
                        j,
                        source,
                    })?;
                let form = |f: &flexjoint_symbolic::transfer::TransferForm| {
                    let (roots, d, k) = f.flat();
                    let tape = Tape::new(&Program::lower(&pt.pool, &roots), N, 0, pt.params.len());
                    (tape, d, k)
                };
                let forms = [form(&pt.q), form(&pt.theta)];
                for (t, d, k) in &forms {
                    if *d > TRANSFER_CAPACITY || *k > TRANSFER_CAPACITY {
                        return Err(BackendError::TransferDegree {
                            robot: model.name.clone(),
                            i,
                            j,
                            degree: (*d).max(*k),
                        });
                    }
                    registers = registers.max(t.registers());
                    longest = longest.max(t.outputs());
                }
                // The generator's rule: every structure that has a closed form for the pair.
                let mut decouplers = Vec::new();
                for structure in DecouplerStructure::ALL {
                    if N > LPV_CLOSED_FORM_MAX_JOINTS {
                        break;
                    }
                    let Ok(form) = flexjoint_symbolic::decoupler::derive(&mut pt, structure) else {
                        continue;
                    };
                    let (roots, orders) = form.flat();
                    let tape = Tape::new(&Program::lower(&pt.pool, &roots), N, 0, pt.params.len());
                    registers = registers.max(tape.registers());
                    longest = longest.max(tape.outputs());
                    decouplers.push((structure, tape, orders));
                }
                pairs.push(PairTapes {
                    i,
                    j,
                    gravity,
                    forms,
                    decouplers,
                });
            }
        }
        rigid.regs.replace(vec![0.0; registers]);
        Ok(InterpretedElastic {
            rigid,
            drive,
            pairs,
            coefficients: RefCell::new(vec![0.0; longest]),
        })
    }
}

impl<const N: usize> InterpretedElastic<N> {
    /// Operations per rigid quantity (a size measure, for the bench).
    pub fn operations(&self) -> Vec<(&'static str, usize)> {
        self.rigid.operations()
    }
}

impl<const N: usize> RigidDynamics<N> for InterpretedElastic<N> {
    fn name(&self) -> &str {
        self.rigid.name()
    }
    fn joint_names(&self) -> [&str; N] {
        self.rigid.joint_names()
    }
    fn evaluate(&self, quantity: QuantityKind, args: &[&[f64; N]], out: &mut [f64]) -> Result<(), EvalError> {
        self.rigid.evaluate(quantity, args, out)
    }
    fn mass_matrix_and_bias(&self, q: &[f64; N], qd: &[f64; N]) -> ([[f64; N]; N], [f64; N]) {
        self.rigid.mass_matrix_and_bias(q, qd)
    }
    fn law_stages_rate(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        accel: impl FnOnce(&[[f64; N]; N], &[f64; N]) -> Result<[f64; N], LawError>,
    ) -> Result<RateStages<N>, LawError> {
        self.rigid.law_stages_rate(q, qd, accel)
    }
    fn law_stages(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        accel: impl FnOnce(&[[f64; N]; N], &[f64; N]) -> Result<[f64; N], LawError>,
        jerk: impl FnOnce(&[[f64; N]; N], &[f64; N], &[f64; N]) -> Result<([f64; N], [f64; N]), LawError>,
    ) -> Result<LawStages<N>, LawError> {
        self.rigid.law_stages(q, qd, accel, jerk)
    }
}

impl<const N: usize> ElasticDynamics<N> for InterpretedElastic<N> {
    fn drive(&self) -> &Drive<N> {
        &self.drive
    }

    fn transfer_pair(&self, q: &[f64; N], i: usize, j: usize, theta: bool) -> Option<TransferCoefficients> {
        let pair = self.pairs.iter().find(|p| p.i == i && p.j == j)?;
        let (tape, d, k) = &pair.forms[usize::from(theta)];
        let mut flat = self.coefficients.try_borrow_mut().ok()?;
        let out = self.run_pair_tape(pair, tape, q, &mut flat)?;
        let mut c = TransferCoefficients {
            den: [0.0; TRANSFER_CAPACITY],
            den_len: *d,
            num: [[[0.0; TRANSFER_CAPACITY]; 2]; 2],
            num_len: *k,
        };
        c.den.get_mut(..*d)?.copy_from_slice(out.get(..*d)?);
        for e in 0..4 {
            let src = out.get(d + e * k..d + (e + 1) * k)?;
            c.num
                .get_mut(e / 2)?
                .get_mut(e % 2)?
                .get_mut(..*k)?
                .copy_from_slice(src);
        }
        c.cancel_common_s();
        Some(c)
    }

    fn decoupler_pair(
        &self,
        q: &[f64; N],
        i: usize,
        j: usize,
        structure: DecouplerStructure,
    ) -> Option<DecouplerCoefficients> {
        let pair = self.pairs.iter().find(|p| p.i == i && p.j == j)?;
        let (_, tape, orders) = pair.decouplers.iter().find(|d| d.0 == structure)?;
        let mut flat = self.coefficients.try_borrow_mut().ok()?;
        let out = self.run_pair_tape(pair, tape, q, &mut flat)?;
        let mut at = 0;
        let mut entry = |k: usize| {
            let f = ProperFraction::new(
                out.get(at..at + k)?,
                out.get(at + k..at + 2 * k)?,
                *out.get(at + 2 * k)?,
            );
            at += 2 * k + 1;
            Some(f)
        };
        let entries = [
            [entry(orders[0][0])?, entry(orders[0][1])?],
            [entry(orders[1][0])?, entry(orders[1][1])?],
        ];
        Some(DecouplerCoefficients { structure, entries })
    }
}

impl<const N: usize> InterpretedElastic<N> {
    /// Runs one of a pair's tapes on its parameters at q (the pair's block of M and, where
    /// gravity loads it, of ∂g/∂q) into `flat`: the outputs, or `None` when the register
    /// file is in use or the tape did not run.
    fn run_pair_tape<'f>(&self, pair: &PairTapes, tape: &Tape, q: &[f64; N], flat: &'f mut [f64]) -> Option<&'f [f64]> {
        let (i, j) = (pair.i, pair.j);
        let block = |m: &[[f64; N]; N]| Some([*m.get(i)?.get(i)?, *m.get(i)?.get(j)?, *m.get(j)?.get(j)?]);
        let mut params = [0.0; 6];
        params[..3].copy_from_slice(&block(&self.mass_matrix(q))?);
        if pair.gravity {
            params[3..].copy_from_slice(&block(&self.gravity_stiffness(q))?);
        }
        let params = &params[..if pair.gravity { 6 } else { 3 }];
        let mut regs = self.rigid.regs.try_borrow_mut().ok()?;
        let out = flat.get_mut(..tape.outputs())?;
        tape.run(&[], params, &mut regs, out).then_some(&*out)
    }
}

//! `flexjoint._flexjoint`: the Python bindings. A robot is resolved and dispatched exactly as
//! the CLI does (`flexjoint_cli::robot`: built-in names or a folder, compiled code or the
//! run-time backend) and kept by value; every quantity and law is evaluated on one state or
//! on a batch (`(..., n)` arrays, one call, the GIL released). `flexjoint/__init__.py` adds
//! the named methods, `Transfer` and the python-control / pandas conversions.

use flexjoint_cli::CliError;
use flexjoint_cli::robot::{Backend, BackendChoice, RobotCommand, dispatch};
use flexjoint_codegen::RobotModel;
use flexjoint_generated::{
    DecouplerCoefficients, DecouplerStructure, ElasticDynamics, LawError, QuantityKind, RigidDynamics,
    TransferCoefficients,
};
use flexjoint_runtime::control::Law;
use flexjoint_runtime::plant::State;
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::sync::Mutex;

/// Runs `f` with the CLI's notes captured; its warnings become Python `UserWarning`s, the
/// rest (which backend ran, what was written) is dropped: the objects say it.
fn quietly<T>(py: Python<'_>, f: impl FnOnce() -> T) -> PyResult<T> {
    let (out, notes) = flexjoint_cli::console::capture_notes(f);
    warn(py, &notes)?;
    Ok(out)
}

/// The CLI's warnings among `notes`, as Python `UserWarning`s.
fn warn(py: Python<'_>, notes: &[String]) -> PyResult<()> {
    for n in notes.iter().filter(|n| n.starts_with("warning")) {
        let text = std::ffi::CString::new(n.replace('\0', " ")).unwrap_or_default();
        PyErr::warn(py, &py.get_type::<pyo3::exceptions::PyUserWarning>(), &text, 1)?;
    }
    Ok(())
}

/// A command-line choice (`--plant`, `--law`, `--decoupler`, …) from its name, or a
/// ValueError naming `what` and the names it takes.
fn choice<T: clap::ValueEnum>(what: &str, text: &str) -> PyResult<T> {
    T::from_str(text, false).map_err(|_| {
        let names: Vec<String> = T::value_variants()
            .iter()
            .filter_map(|v| v.to_possible_value().map(|p| p.get_name().to_string()))
            .collect();
        PyValueError::new_err(format!("{what} '{text}': one of {}", names.join(", ")))
    })
}

/// Numbers as a command-line list (`0.1,0.2`), in their shortest round-trip form.
fn flag_list(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(",")
}

/// A CLI error as the Python exception a user expects, with the CLI's message.
fn py_err(e: CliError) -> PyErr {
    match e {
        CliError::UnknownRobot { .. } => PyFileNotFoundError::new_err(e.to_string()),
        CliError::Model(_) | CliError::Usage(_) | CliError::NoTable { .. } | CliError::Flag(_) => {
            PyValueError::new_err(e.to_string())
        }
        e => PyRuntimeError::new_err(e.to_string()),
    }
}

/// Why one sample of a batch failed.
#[derive(Debug, thiserror::Error)]
enum BatchError {
    #[error("sample {sample}: {quantity}: the arguments do not fit it")]
    Eval { sample: usize, quantity: &'static str },
    #[error("sample {sample}: {source}")]
    Law { sample: usize, source: LawError },
    #[error("robot '{0}' has no transmission table (transmissions.toml): the laws need one")]
    NoTable(String),
}

/// A robot of any joint count behind one interface: flat `f64` slices of `count` samples.
trait Arm: Send + Sync {
    fn evaluate(&self, kind: QuantityKind, args: &[&[f64]], count: usize, out: &mut [f64]) -> Result<(), BatchError>;
    fn law(&self, law: Law, x: [&[f64]; 5], ff: bool, count: usize, out: [&mut [f64]; 3]) -> Result<(), BatchError>;
    fn transfer(&self, q: &[f64], i: usize, j: usize, theta: bool) -> Option<TransferCoefficients>;
    fn decoupler(&self, q: &[f64], i: usize, j: usize, structure: DecouplerStructure) -> Option<DecouplerCoefficients>;
}

/// The value behind a lock, poisoned or not.
fn locked<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The samples' N-vectors of a flat slice.
fn rows<const N: usize>(flat: &[f64]) -> impl Iterator<Item = &[f64; N]> {
    flat.chunks_exact(N).filter_map(|c| c.try_into().ok())
}

struct Rigid<R, const N: usize>(Mutex<R>, String);
struct Elastic<R, const N: usize>(Mutex<R>);

fn evaluate_rows<R: RigidDynamics<N>, const N: usize>(
    r: &R,
    kind: QuantityKind,
    args: &[&[f64]],
    count: usize,
    out: &mut [f64],
) -> Result<(), BatchError> {
    let width = kind.outputs(N);
    let zero = [0.0; N];
    // At most five joint vectors (q … q⁽⁴⁾): no allocation per sample.
    let mut x: [&[f64; N]; 5] = [&zero; 5];
    let k = args.len().min(5);
    for (sample, o) in out.chunks_exact_mut(width).take(count).enumerate() {
        for (slot, a) in x.iter_mut().zip(args) {
            *slot = a
                .get(sample * N..(sample + 1) * N)
                .and_then(|c| c.try_into().ok())
                .ok_or(BatchError::Eval {
                    sample,
                    quantity: kind.name(),
                })?;
        }
        r.evaluate(kind, &x[..k], o).map_err(|_| BatchError::Eval {
            sample,
            quantity: kind.name(),
        })?;
    }
    Ok(())
}

impl<R: RigidDynamics<N> + Send, const N: usize> Arm for Rigid<R, N> {
    fn evaluate(&self, kind: QuantityKind, args: &[&[f64]], count: usize, out: &mut [f64]) -> Result<(), BatchError> {
        let r = locked(&self.0);
        evaluate_rows(&*r, kind, args, count, out)
    }
    fn law(&self, _: Law, _: [&[f64]; 5], _: bool, _: usize, _: [&mut [f64]; 3]) -> Result<(), BatchError> {
        Err(BatchError::NoTable(self.1.clone()))
    }
    fn transfer(&self, _: &[f64], _: usize, _: usize, _: bool) -> Option<TransferCoefficients> {
        None
    }
    fn decoupler(&self, _: &[f64], _: usize, _: usize, _: DecouplerStructure) -> Option<DecouplerCoefficients> {
        None
    }
}

impl<R: ElasticDynamics<N> + Send, const N: usize> Arm for Elastic<R, N> {
    fn evaluate(&self, kind: QuantityKind, args: &[&[f64]], count: usize, out: &mut [f64]) -> Result<(), BatchError> {
        let r = locked(&self.0);
        evaluate_rows(&*r, kind, args, count, out)
    }
    fn law(&self, law: Law, x: [&[f64]; 5], ff: bool, count: usize, out: [&mut [f64]; 3]) -> Result<(), BatchError> {
        let r = locked(&self.0);
        let [q, qd, th, thd, v] = x.map(rows::<N>);
        let [tau, qdd, q3] = out;
        let outs = tau
            .chunks_exact_mut(N)
            .zip(qdd.chunks_exact_mut(N))
            .zip(q3.chunks_exact_mut(N));
        let ins = q.zip(qd).zip(th).zip(thd).zip(v);
        for (sample, (((((q, qd), theta), thetad), v), ((t, a), j))) in ins.zip(outs).take(count).enumerate() {
            let x = State {
                q: *q,
                qd: *qd,
                theta: *theta,
                thetad: *thetad,
            };
            let o = law
                .torque(&*r, &x, |_, _| *v, ff)
                .map_err(|source| BatchError::Law { sample, source })?;
            t.copy_from_slice(&o.tau);
            a.copy_from_slice(&o.qdd);
            j.copy_from_slice(&o.q3);
        }
        Ok(())
    }
    fn transfer(&self, q: &[f64], i: usize, j: usize, theta: bool) -> Option<TransferCoefficients> {
        let q: &[f64; N] = q.try_into().ok()?;
        locked(&self.0).transfer_pair(q, i, j, theta)
    }
    fn decoupler(&self, q: &[f64], i: usize, j: usize, structure: DecouplerStructure) -> Option<DecouplerCoefficients> {
        let q: &[f64; N] = q.try_into().ok()?;
        locked(&self.0).decoupler_pair(q, i, j, structure)
    }
}

/// Keeps the robot `dispatch` hands over.
struct Keep(String);

impl RobotCommand for Keep {
    type Output = (Box<dyn Arm>, Backend);
    fn elastic<R: ElasticDynamics<N>, const N: usize>(self, _: &R, _: Backend) -> Result<Self::Output, CliError> {
        Err(CliError::Usage("internal: a robot by reference".into()))
    }
    fn rigid<R: RigidDynamics<N>, const N: usize>(self, _: &R, _: Backend) -> Result<Self::Output, CliError> {
        Err(CliError::Usage("internal: a robot by reference".into()))
    }
    fn compiled<R: ElasticDynamics<N> + Sync + Send + 'static, const N: usize>(
        self,
        robot: R,
    ) -> Result<Self::Output, CliError> {
        Ok((Box::new(Elastic::<R, N>(Mutex::new(robot))), Backend::Compiled))
    }
    fn elastic_owned<R: ElasticDynamics<N> + Send + 'static, const N: usize>(
        self,
        robot: R,
    ) -> Result<Self::Output, CliError> {
        Ok((Box::new(Elastic::<R, N>(Mutex::new(robot))), Backend::Runtime))
    }
    fn rigid_owned<R: RigidDynamics<N> + Send + 'static, const N: usize>(
        self,
        robot: R,
    ) -> Result<Self::Output, CliError> {
        Ok((Box::new(Rigid::<R, N>(Mutex::new(robot), self.0)), Backend::Runtime))
    }
}

/// A robot description, resolved as `flexjoint --robot` resolves it, on the backend chosen.
#[pyclass(subclass, module = "flexjoint._flexjoint")]
struct Robot {
    arm: Box<dyn Arm>,
    model: RobotModel,
    choice: BackendChoice,
    #[pyo3(get)]
    backend: &'static str,
    #[pyo3(get)]
    source: String,
}

/// A shape as Python writes it: `(3,)`, `(4, 2)`.
fn py_shape(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => format!(
            "({})",
            shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")
        ),
    }
}

/// `(count, leading shape)` of arrays whose last axis is n, all with the same shape.
fn batch_shape(arrays: &[PyReadonlyArrayDyn<f64>], n: usize, names: &[&str]) -> PyResult<(usize, Vec<usize>)> {
    let Some(first) = arrays.first() else {
        return Ok((1, vec![]));
    };
    let shape = first.shape().to_vec();
    for (a, name) in arrays.iter().zip(names) {
        if a.shape() != shape.as_slice() || shape.last() != Some(&n) {
            return Err(PyValueError::new_err(format!(
                "{name}: shape {}; every argument must have shape (..., {n}), all the same",
                py_shape(a.shape())
            )));
        }
    }
    let lead = shape[..shape.len() - 1].to_vec();
    Ok((lead.iter().product(), lead))
}

impl Robot {
    fn n(&self) -> usize {
        self.model.dof()
    }
}

#[pymethods]
impl Robot {
    #[new]
    #[pyo3(signature = (robot, backend = "auto"))]
    fn new(py: Python<'_>, robot: &str, backend: &str) -> PyResult<Self> {
        let choice: BackendChoice = choice("backend", backend)?;
        let args = flexjoint_cli::args::RobotArg {
            robot: Some(robot.into()),
            urdf: None,
            table: None,
        };
        let (model, arm, backend) = quietly(py, || {
            let model = args.load()?;
            let (arm, backend) = dispatch(&model, choice, Keep(model.name.clone()))?;
            Ok::<_, CliError>((model, arm, backend))
        })?
        .map_err(py_err)?;
        Ok(Robot {
            arm,
            choice,
            source: robot.into(),
            backend: backend.as_str(),
            model,
        })
    }

    /// The robot's name (its folder's, else the URDF's).
    #[getter]
    fn name(&self) -> String {
        self.model.name.clone()
    }

    /// The movable joints' names, in joint order.
    #[getter]
    fn joints(&self) -> Vec<String> {
        self.model.joint_names().iter().map(|s| s.to_string()).collect()
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.n()
    }

    /// Whether the description has a transmission table (the elastic quantities).
    #[getter]
    fn elastic(&self) -> bool {
        self.model.transmissions.is_some()
    }

    /// The names of the quantities `evaluate` takes (the generator's table).
    #[staticmethod]
    fn quantities() -> Vec<(&'static str, Vec<&'static str>, &'static str)> {
        QuantityKind::ALL
            .iter()
            .map(|k| (k.name(), k.arg_names().to_vec(), k.doc()))
            .collect()
    }

    /// `quantity` at the joint vectors `args` (each of shape (..., n), the same for all):
    /// one call for the whole batch, the GIL released.
    #[pyo3(signature = (quantity, *args))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        quantity: &str,
        args: Vec<PyReadonlyArrayDyn<'py, f64>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let kind = QuantityKind::ALL
            .into_iter()
            .find(|k| k.name() == quantity)
            .ok_or_else(|| PyValueError::new_err(format!("'{quantity}' is not a quantity")))?;
        let names = kind.arg_names();
        if args.len() != names.len() {
            return Err(PyValueError::new_err(format!(
                "{quantity} takes {} arguments ({}), {} given",
                names.len(),
                names.join(", "),
                args.len()
            )));
        }
        let n = self.n();
        let (count, mut shape) = batch_shape(&args, n, names)?;
        let slices: Vec<&[f64]> = args.iter().map(|a| a.as_slice()).collect::<Result<_, _>>()?;
        let width = kind.outputs(n);
        // The output is bounded before it is allocated (1 GiB of numbers, 8 GiB).
        if count.checked_mul(width).is_none_or(|e| e > 1 << 30) {
            return Err(PyValueError::new_err(format!(
                "{quantity} of {count} samples: {width} numbers each is more than 2^30 numbers; evaluate in smaller batches"
            )));
        }
        let arm = &self.arm;
        let out = py.detach(|| {
            let mut out = vec![0.0; count * width];
            arm.evaluate(kind, &slices, count, &mut out).map(|_| out)
        });
        let out = out.map_err(|e| PyValueError::new_err(e.to_string()))?;
        shape.extend(match kind.layout() {
            flexjoint_generated::Layout::Scalar => vec![],
            flexjoint_generated::Layout::Vector => vec![n],
            flexjoint_generated::Layout::Matrix => vec![n, n],
            flexjoint_generated::Layout::Tensor3 => vec![n, n, n],
        });
        out.into_pyarray(py).reshape(shape)
    }

    /// A feedback-linearization law from the measured state with a given v: (tau, qdd, q3).
    #[pyo3(signature = (law, q, qd, theta, thetad, v, friction_feedforward = false))]
    #[allow(clippy::too_many_arguments, clippy::type_complexity)]
    fn law<'py>(
        &self,
        py: Python<'py>,
        law: &str,
        q: PyReadonlyArrayDyn<'py, f64>,
        qd: PyReadonlyArrayDyn<'py, f64>,
        theta: PyReadonlyArrayDyn<'py, f64>,
        thetad: PyReadonlyArrayDyn<'py, f64>,
        v: PyReadonlyArrayDyn<'py, f64>,
        friction_feedforward: bool,
    ) -> PyResult<(
        Bound<'py, PyArrayDyn<f64>>,
        Bound<'py, PyArrayDyn<f64>>,
        Bound<'py, PyArrayDyn<f64>>,
    )> {
        let law: Law = choice("law", law)?;
        let n = self.n();
        let arrays = [q, qd, theta, thetad, v];
        let (count, shape) = batch_shape(&arrays, n, &["q", "qd", "theta", "thetad", "v"])?;
        let s: Vec<&[f64]> = arrays.iter().map(|a| a.as_slice()).collect::<Result<_, _>>()?;
        let arm = &self.arm;
        let out = py.detach(|| {
            let (mut tau, mut qdd, mut q3) = (vec![0.0; count * n], vec![0.0; count * n], vec![0.0; count * n]);
            let x = [s[0], s[1], s[2], s[3], s[4]];
            arm.law(law, x, friction_feedforward, count, [&mut tau, &mut qdd, &mut q3])
                .map(|_| (tau, qdd, q3))
        });
        let (tau, qdd, q3) = out.map_err(|e| PyValueError::new_err(e.to_string()))?;
        let mut shape = shape;
        shape.push(n);
        Ok((
            tau.into_pyarray(py).reshape(shape.clone())?,
            qdd.into_pyarray(py).reshape(shape.clone())?,
            q3.into_pyarray(py).reshape(shape)?,
        ))
    }

    /// The closed-form 2×2 transfer matrix of joints i < j (0-based) at q0, the others locked
    /// (to q, or to θ with `theta`): (den, num[i][j]), descending powers of s.
    #[pyo3(signature = (q0, i, j, theta = false))]
    #[allow(clippy::type_complexity)]
    fn transfer_coefficients(
        &self,
        q0: Vec<f64>,
        i: usize,
        j: usize,
        theta: bool,
    ) -> PyResult<(Vec<f64>, Vec<Vec<Vec<f64>>>)> {
        if q0.len() != self.n() {
            return Err(PyValueError::new_err(format!(
                "q0: {} values for {} joints",
                q0.len(),
                self.n()
            )));
        }
        let t = self.arm.transfer(&q0, i, j, theta).ok_or_else(|| {
            PyValueError::new_err(format!(
                "robot '{}': no closed-form transfer matrix for joints ({i}, {j}) (0-based, i < j; a table is needed)",
                self.model.name
            ))
        })?;
        let den = t.den.iter().take(t.den_len).copied().collect();
        let num = t
            .num
            .iter()
            .map(|row| {
                row.iter()
                    .map(|e| e.iter().take(t.num_len).copied().collect())
                    .collect()
            })
            .collect();
        Ok((den, num))
    }

    /// `flexjoint simulate` as a function: the log's columns by their CSV names (`t_s`,
    /// `q1_rad`, …); `limits = False` is `--no-limits`.
    #[pyo3(signature = (plant, controller = "fl", law = None, torque = None, reference = "poly", target = None, duration = 1.0, t_end = 2.0, period = 1e-3, poles = None, kp = None, kd = None, integrator = "rk4", limits = true))]
    #[allow(clippy::too_many_arguments)]
    fn simulate(
        &self,
        py: Python<'_>,
        plant: &str,
        controller: &str,
        law: Option<&str>,
        torque: Option<Vec<f64>>,
        reference: &str,
        target: Option<Vec<f64>>,
        duration: f64,
        t_end: f64,
        period: f64,
        poles: Option<Vec<f64>>,
        kp: Option<Vec<f64>>,
        kd: Option<Vec<f64>>,
        integrator: &str,
        limits: bool,
    ) -> PyResult<(Vec<String>, Vec<Vec<f64>>)> {
        let list = |v: Option<Vec<f64>>| v.as_deref().map(flag_list);
        if !(period > 0.0 && period.is_finite()) {
            return Err(PyValueError::new_err(format!("period {period} s: must be positive")));
        }
        let args = flexjoint_cli::commands::simulate::SimArgs {
            plant: choice("plant", plant)?,
            controller: choice("controller", controller)?,
            law: law.map(|l| choice("law", l)).transpose()?,
            reference: choice("reference", reference)?,
            target: list(target),
            duration,
            t_end,
            rate: 1.0 / period,
            poles: list(poles),
            kp: list(kp),
            kd: list(kd),
            torque: list(torque),
            integrator: choice("integrator", integrator)?,
            limits,
            format: flexjoint_cli::format::Format::Csv,
        };
        let (model, choice) = (&self.model, self.choice);
        let csv = quietly(py, || {
            py.detach(|| {
                let mut out = Vec::new();
                flexjoint_cli::commands::simulate::sim(model, choice, &args, &mut out).map(|_| out)
            })
        })?;
        let csv = String::from_utf8(csv.map_err(py_err)?).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let mut lines = csv.lines();
        let header: Vec<String> = lines.next().unwrap_or("").split(',').map(String::from).collect();
        let mut columns = vec![Vec::new(); header.len()];
        for line in lines {
            for (c, v) in columns.iter_mut().zip(line.split(',')) {
                c.push(
                    v.parse::<f64>()
                        .map_err(|e| PyRuntimeError::new_err(format!("{v}: {e}")))?,
                );
            }
        }
        Ok((header, columns))
    }

    /// `flexjoint analyze` as data: the RGA, RGA-number and Gershgorin bands of G·D (D the
    /// decoupler designed on the pair's closed forms at q0, none by default) over a log grid,
    /// as the JSON text `analyze` prints.
    #[pyo3(signature = (q0, pair = None, decoupler = None, output = "q", omega_min = 1e-2, omega_max = 1e4, points = 61))]
    #[allow(clippy::too_many_arguments)]
    fn interaction_json(
        &self,
        py: Python<'_>,
        q0: Vec<f64>,
        pair: Option<(usize, usize)>,
        decoupler: Option<&str>,
        output: &str,
        omega_min: f64,
        omega_max: f64,
        points: usize,
    ) -> PyResult<String> {
        use flexjoint_cli::commands::{analyze, tf};
        let output: flexjoint_runtime::lti::Output = choice("output", output)?;
        let kind = decoupler
            .map(|d| choice::<flexjoint_runtime::decouple::Kind>("decoupler", d))
            .transpose()?;
        if !(omega_min > 0.0 && omega_max > omega_min && omega_max.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "omega_min {omega_min}, omega_max {omega_max}: need 0 < omega_min < omega_max"
            )));
        }
        let q0 = flag_list(&q0);
        let pair = pair.map(|(i, j)| format!("{i},{j}"));
        let v = quietly(py, || {
            let (g, _) = tf::transfer(&self.model, self.choice, &q0, pair.as_deref(), output)?;
            let v = analyze::analyze(&g, kind, omega_min, omega_max, points)?;
            Ok::<_, CliError>(v)
        })?
        .map_err(py_err)?;
        Ok(v.to_string())
    }

    /// The closed-form coefficients of the dynamic decoupler `kind` (ideal, simplified…,
    /// inverted) designed on G_q of joints i < j (0-based) at q0, the others locked, as the
    /// LPV refresh reads them: entries in row order, each (a₁…aₙ, c₁…cₙ, D) of
    /// D + c(s)/a(s) with a(s) = sⁿ + a₁sⁿ⁻¹ + … + aₙ.
    #[allow(clippy::type_complexity)]
    fn decoupler_coefficients(
        &self,
        q0: Vec<f64>,
        kind: &str,
        i: usize,
        j: usize,
    ) -> PyResult<Vec<(Vec<f64>, Vec<f64>, f64)>> {
        use flexjoint_runtime::decouple::Kind;
        if q0.len() != self.n() {
            return Err(PyValueError::new_err(format!(
                "q0: {} values for {} joints",
                q0.len(),
                self.n()
            )));
        }
        let k: Kind = choice("decoupler", kind)?;
        let structure = k.structure().ok_or_else(|| {
            PyValueError::new_err(format!(
                "decoupler '{kind}': no closed form (static and SVD are designed from G(jω₀)); one of ideal, simplified, simplified2, simplified3, simplified4, inverted"
            ))
        })?;
        let d = self.arm.decoupler(&q0, i, j, structure).ok_or_else(|| {
            PyValueError::new_err(format!(
                "robot '{}': no closed-form {kind} decoupler for joints ({i}, {j}) (0-based, i < j; a table and at most {} joints are needed, and the structure must be proper there)",
                self.model.name,
                flexjoint_codegen::decoupler::LPV_CLOSED_FORM_MAX_JOINTS
            ))
        })?;
        Ok(d.entries
            .iter()
            .flatten()
            .map(|e| (e.den().to_vec(), e.num().to_vec(), e.feedthrough))
            .collect())
    }

    /// The decoupler `kind` designed on the pair's closed forms at q0 (as `analyze` and the
    /// study design it): D(jω) and the decoupled G·D(jω) (Uᵀ G V for SVD) at each ω, as
    /// (re, im) arrays of shape (len(omega), 2, 2).
    #[pyo3(signature = (q0, kind, omega, pair = None, output = "q"))]
    #[allow(clippy::type_complexity)]
    fn decoupler_response(
        &self,
        py: Python<'_>,
        q0: Vec<f64>,
        kind: &str,
        omega: Vec<f64>,
        pair: Option<(usize, usize)>,
        output: &str,
    ) -> PyResult<(Vec<[[[f64; 2]; 2]; 2]>, Vec<[[[f64; 2]; 2]; 2]>)> {
        use flexjoint_runtime::decouple::{Decoupler, Kind};
        use flexjoint_runtime::lti::C64;
        let output: flexjoint_runtime::lti::Output = choice("output", output)?;
        let k: Kind = choice("decoupler", kind)?;
        let q0 = flag_list(&q0);
        let pair = pair.map(|(i, j)| format!("{i},{j}"));
        let (g, _) = quietly(py, || {
            flexjoint_cli::commands::tf::transfer(&self.model, self.choice, &q0, pair.as_deref(), output)
        })?
        .map_err(py_err)?;
        let d = Decoupler::design(k, &g).map_err(|e| PyValueError::new_err(format!("decoupler '{kind}': {e}")))?;
        let parts = |m: [[C64; 2]; 2]| m.map(|r| r.map(|z| [z.re, z.im]));
        let s = |w: f64| C64::new(0.0, w);
        Ok((
            omega.iter().map(|w| parts(d.eval(s(*w)))).collect(),
            omega.iter().map(|w| parts(d.decoupled(&g, s(*w)))).collect(),
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot({:?}, {} joints, backend={:?})",
            self.model.name,
            self.n(),
            self.backend
        )
    }
}

/// The flags of `flexjoint study` or `flexjoint robustness` (the same), as a list of words.
#[derive(clap::Parser)]
struct StudyFlags {
    #[command(flatten)]
    study: flexjoint_cli::commands::study::StudyArgs,
}

/// One robustness sample on a robot the command keeps.
struct OneSample<'a> {
    model: &'a RobotModel,
    pair: &'a flexjoint_runtime::pair::JointPair,
    cfg: &'a flexjoint_study::StudyConfig,
    rcfg: &'a flexjoint_study::robustness::RobustnessConfig,
    designs: Option<Designs>,
    index: usize,
}

type Designs = flexjoint_study::loops::Designs;
type SampleRows = (Designs, Vec<flexjoint_study::robustness::RobustRow>);

impl RobotCommand for OneSample<'_> {
    type Output = SampleRows;
    fn elastic<R: ElasticDynamics<N>, const N: usize>(self, robot: &R, _: Backend) -> Result<SampleRows, CliError> {
        use flexjoint_study::session;
        let designs = match self.designs {
            Some(d) => d,
            None => session::robustness_designs(robot, self.pair, self.cfg)?,
        };
        let (rows, _) =
            session::robustness_sample(robot, self.model, self.pair, &designs, self.cfg, self.rcfg, self.index)?;
        Ok((designs, rows))
    }
    fn rigid<R: RigidDynamics<N>, const N: usize>(self, robot: &R, _: Backend) -> Result<SampleRows, CliError> {
        Err(CliError::NoTable {
            robot: robot.name().into(),
            needs: "the robustness study needs the elastic model",
        })
    }
}

/// The nominal designs of each (robot, flags) this process has run: a worker designs once.
static DESIGNS: Mutex<Vec<(Vec<String>, Designs)>> = Mutex::new(Vec::new());

/// One sample of `flexjoint robustness --robot ROBOT FLAGS…` (0: the nominal plant): its
/// rows of `robustness.csv`, without the header. Deterministic per index (each sample has
/// its own random stream), so samples can be computed anywhere and joined in order.
#[pyfunction]
#[pyo3(signature = (robot, flags, index))]
fn robustness_sample(py: Python<'_>, robot: &str, flags: Vec<String>, index: usize) -> PyResult<String> {
    use clap::Parser;
    let words = ["robustness".to_string(), "--robot".into(), robot.into()]
        .into_iter()
        .chain(flags.iter().cloned());
    let parsed = StudyFlags::try_parse_from(words).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let a = parsed.study;
    let key: Vec<String> = std::iter::once(robot.to_string()).chain(flags).collect();
    let cached = locked(&DESIGNS).iter().find(|(k, _)| *k == key).map(|(_, d)| d.clone());
    let out = quietly(py, || {
        py.detach(|| {
            let model = a.robot.load_or(Some("scara2"))?;
            let run = a.run(std::path::Path::new(""), false);
            if index > run.robustness.samples {
                return Err(CliError::Usage(format!(
                    "sample {index}: the run has samples 0 to {}",
                    run.robustness.samples
                )));
            }
            let p = flexjoint_cli::commands::study::prepare(&model, &run)?;
            let reduced_pair = p.selection.reduced();
            let (run_model, pair) = match &p.reduced {
                Some(m) => (m, &reduced_pair),
                None => (&model, &p.selection),
            };
            let cmd = OneSample {
                model: run_model,
                pair,
                cfg: &p.cfg,
                rcfg: &run.robustness,
                designs: cached,
                index,
            };
            dispatch(run_model, run.backend, cmd)
        })
    })?;
    let (designs, rows) = out.map_err(py_err)?;
    let mut cache = locked(&DESIGNS);
    if !cache.iter().any(|(k, _)| *k == key) {
        cache.push((key, designs));
    }
    let csv = flexjoint_cli::commands::study::robust::rows_csv(&rows);
    Ok(csv
        .split_once('\n')
        .map(|(_, body)| body.to_string())
        .unwrap_or_default())
}

/// `flexjoint study --robot ROBOT FLAGS… --out OUT` (the CLI's run: the same files), the GIL
/// released; `progress(stage)` is called as each stage starts, and what the study would print
/// is not printed (its tables are the files).
#[pyfunction]
#[pyo3(signature = (robot, flags, out, progress = None))]
fn study(py: Python<'_>, robot: &str, flags: Vec<String>, out: &str, progress: Option<Py<PyAny>>) -> PyResult<()> {
    use clap::Parser;
    let words = [
        "study".to_string(),
        "--robot".into(),
        robot.into(),
        "--out".into(),
        out.into(),
    ]
    .into_iter()
    .chain(flags);
    let parsed = StudyFlags::try_parse_from(words).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let warnings = std::sync::Arc::new(Mutex::new(Vec::new()));
    let (kept, callback_error) = (warnings.clone(), std::sync::Arc::new(Mutex::new(None)));
    let failed = callback_error.clone();
    let sink = move |line: &str| {
        if line.starts_with("warning") {
            locked(&kept).push(line.to_string());
        } else if let Some(cb) = &progress {
            // The stage's name, without the elapsed time the CLI adds.
            let stage = line.split(" (").next().unwrap_or(line).to_string();
            Python::attach(|py| {
                if let Err(e) = cb.call1(py, (stage,)) {
                    *locked(&failed) = Some(e);
                }
            });
        }
    };
    let ran = py.detach(|| {
        flexjoint_cli::console::with_notes(sink, || flexjoint_cli::commands::study::run(&parsed.study, true))
    });
    warn(py, &locked(&warnings))?;
    if let Some(e) = locked(&callback_error).take() {
        return Err(e);
    }
    ran.map_err(py_err)
}

/// The header line of `robustness.csv` (with its line end).
#[pyfunction]
fn robustness_header() -> String {
    let csv = flexjoint_cli::commands::study::robust::rows_csv(&[]);
    csv.lines().next().map(|h| format!("{h}\n")).unwrap_or_default()
}

#[pymodule]
fn _flexjoint(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Robot>()?;
    m.add_function(wrap_pyfunction!(robustness_sample, m)?)?;
    m.add_function(wrap_pyfunction!(robustness_header, m)?)?;
    m.add_function(wrap_pyfunction!(study, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

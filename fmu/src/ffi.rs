//! The FMI 2.0 co-simulation entry points. Each converts its C arguments, calls the
//! [`Instance`], and turns every error — and any panic, caught here — into `fmi2Error` with
//! a message to the importer's logger: nothing unwinds into the importer.

use crate::instance::{FmuError, Instance, Phase, Snapshot, resource_folder};
use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

type Status = c_int;
const OK: Status = 0;
const WARNING: Status = 1;
const DISCARD: Status = 2;
const ERROR: Status = 3;
const FATAL: Status = 4;
const CO_SIMULATION: c_int = 1;

type Logger = unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct Callbacks {
    logger: Option<Logger>,
    allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    component_environment: *mut c_void,
}

/// What an `fmi2Component` points to.
struct Component {
    instance: Instance,
    logger: Option<Logger>,
    environment: *mut c_void,
    logging: bool,
}

fn text(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

fn log(logger: Option<Logger>, env: *mut c_void, name: &str, status: Status, category: &str, message: &str) {
    if let Some(logger) = logger {
        let (name, category, message) = (text(name), text(category), text(message));
        // The message goes through "%s": user text is never a format string.
        // SAFETY: the importer's logger with NUL-terminated strings that outlive the call.
        unsafe {
            logger(
                env,
                name.as_ptr(),
                status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            )
        };
    }
}

/// Runs `f` on the component: an error is logged and returned as `fmi2Error`, a panic as
/// `fmi2Fatal` (the instance is then in the error state).
fn with(c: *mut c_void, call: &'static str, f: impl FnOnce(&mut Component) -> Result<Status, FmuError>) -> Status {
    if c.is_null() {
        return ERROR;
    }
    // SAFETY: a non-null fmi2Component is one fmi2Instantiate returned and fmi2FreeInstance
    // has not freed (the FMI contract); the importer calls one instance from one thread.
    let comp = unsafe { &mut *(c as *mut Component) };
    match catch_unwind(AssertUnwindSafe(|| f(comp))) {
        Ok(Ok(status)) => status,
        Ok(Err(e)) => {
            let name = comp.instance.name.clone();
            log(
                comp.logger,
                comp.environment,
                &name,
                ERROR,
                "logStatusError",
                &format!("{call}: {e}"),
            );
            ERROR
        }
        Err(_) => {
            comp.instance.phase = Phase::Error;
            let name = comp.instance.name.clone();
            let message = format!("{call}: internal error (a bug in flexjoint-fmu; please report it)");
            log(comp.logger, comp.environment, &name, FATAL, "logStatusFatal", &message);
            FATAL
        }
    }
}

/// A C string argument, `None` for NULL or invalid UTF-8.
unsafe fn string<'a>(s: *const c_char) -> Option<&'a str> {
    if s.is_null() {
        return None;
    }
    // SAFETY: a non-null fmi2String is NUL-terminated (the FMI contract).
    unsafe { CStr::from_ptr(s) }.to_str().ok()
}

/// The slice of `n` elements at `p` (empty for n = 0, even at NULL).
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Result<&'a [T], FmuError> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(FmuError::BadState("NULL array"));
    }
    // SAFETY: the importer passes arrays of n elements (the FMI contract).
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Result<&'a mut [T], FmuError> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(FmuError::BadState("NULL array"));
    }
    // SAFETY: as in `slice`, writable.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// The FMI 2.0 contract: NUL-terminated strings, `functions` valid for the instance's life.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const Callbacks,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    // SAFETY: the importer's callbacks struct, or NULL.
    let (logger, env) = match unsafe { functions.as_ref() } {
        Some(f) => (f.logger, f.component_environment),
        None => (None, std::ptr::null_mut()),
    };
    // SAFETY: the strings of the FMI contract.
    let name = unsafe { string(instance_name) }.unwrap_or("flexjoint").to_string();
    let fail = |message: String| {
        log(
            logger,
            env,
            &name,
            ERROR,
            "logStatusError",
            &format!("fmi2Instantiate: {message}"),
        );
        std::ptr::null_mut()
    };
    if fmu_type != CO_SIMULATION {
        return fail("this FMU supports co-simulation only (fmi2CoSimulation)".into());
    }
    // SAFETY: as above.
    let (Some(guid), Some(location)) = (unsafe { string(guid) }, unsafe { string(resource_location) }) else {
        return fail("the GUID and the resource location must be UTF-8 strings".into());
    };
    let made = catch_unwind(AssertUnwindSafe(|| {
        resource_folder(location).and_then(|dir| Instance::new(&name, guid, &dir))
    }));
    match made {
        Ok(Ok(instance)) => {
            let comp = Box::new(Component {
                instance,
                logger,
                environment: env,
                logging: logging_on != 0,
            });
            for w in comp.instance.warnings() {
                log(logger, env, &name, WARNING, "logStatusWarning", &w);
            }
            if comp.logging {
                log(logger, env, &name, OK, "logAll", "instantiated");
            }
            Box::into_raw(comp) as *mut c_void
        }
        Ok(Err(e)) => fail(e.to_string()),
        Err(_) => fail("internal error (a bug in flexjoint-fmu; please report it)".into()),
    }
}

/// # Safety
/// `c` is an instance of this library, not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        // SAFETY: made by Box::into_raw in fmi2Instantiate, freed once (the FMI contract).
        drop(unsafe { Box::from_raw(c as *mut Component) });
    }
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    on: c_int,
    _n: usize,
    _categories: *const *const c_char,
) -> Status {
    with(c, "fmi2SetDebugLogging", |comp| {
        comp.logging = on != 0;
        Ok(OK)
    })
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: c_int,
    _stop_time: f64,
) -> Status {
    with(c, "fmi2SetupExperiment", |comp| {
        comp.instance.setup_experiment(start_time).map(|_| OK)
    })
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Status {
    with(c, "fmi2EnterInitializationMode", |comp| {
        comp.instance.enter_initialization().map(|_| OK)
    })
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Status {
    with(c, "fmi2ExitInitializationMode", |comp| {
        comp.instance.exit_initialization().map(|_| OK)
    })
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Status {
    with(c, "fmi2Terminate", |comp| comp.instance.terminate().map(|_| OK))
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Status {
    with(c, "fmi2Reset", |comp| comp.instance.reset().map(|_| OK))
}

/// # Safety
/// The FMI 2.0 contract: `vr` and `value` hold `n` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(c: *mut c_void, vr: *const c_uint, n: usize, value: *mut f64) -> Status {
    with(c, "fmi2GetReal", |comp| {
        // SAFETY: arrays of n elements.
        let (vr, value) = unsafe { (slice(vr, n)?, slice_mut(value, n)?) };
        for (r, v) in vr.iter().zip(value) {
            *v = comp.instance.get_real(*r)?;
        }
        Ok(OK)
    })
}

/// # Safety
/// The FMI 2.0 contract: `vr` and `value` hold `n` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(c: *mut c_void, vr: *const c_uint, n: usize, value: *const f64) -> Status {
    with(c, "fmi2SetReal", |comp| {
        // SAFETY: arrays of n elements.
        let (vr, value) = unsafe { (slice(vr, n)?, slice(value, n)?) };
        for (r, v) in vr.iter().zip(value) {
            comp.instance.set_real(*r, *v)?;
        }
        Ok(OK)
    })
}

/// This FMU has Real variables only: any other type's reference is unknown.
fn no_variables(vr: *const c_uint, n: usize) -> Result<Status, FmuError> {
    // SAFETY: an array of n elements.
    match unsafe { slice(vr, n)? }.first() {
        Some(r) => Err(FmuError::UnknownReference(*r)),
        None => Ok(OK),
    }
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(c: *mut c_void, vr: *const c_uint, n: usize, _v: *mut c_int) -> Status {
    with(c, "fmi2GetInteger", |_| no_variables(vr, n))
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBoolean(c: *mut c_void, vr: *const c_uint, n: usize, _v: *mut c_int) -> Status {
    with(c, "fmi2GetBoolean", |_| no_variables(vr, n))
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(c: *mut c_void, vr: *const c_uint, n: usize, _v: *mut *const c_char) -> Status {
    with(c, "fmi2GetString", |_| no_variables(vr, n))
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(c: *mut c_void, vr: *const c_uint, n: usize, _v: *const c_int) -> Status {
    with(c, "fmi2SetInteger", |_| no_variables(vr, n))
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(c: *mut c_void, vr: *const c_uint, n: usize, _v: *const c_int) -> Status {
    with(c, "fmi2SetBoolean", |_| no_variables(vr, n))
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    _v: *const *const c_char,
) -> Status {
    with(c, "fmi2SetString", |_| no_variables(vr, n))
}

/// Puts `snapshot` where `state` points: into the state already there, or a new one.
///
/// # Safety
/// `state` is non-null and writable; a non-null `*state` is a `Box<Snapshot>` of this library.
unsafe fn store(state: *mut *mut c_void, snapshot: Snapshot) {
    // SAFETY: as documented.
    unsafe {
        match ((*state) as *mut Snapshot).as_mut() {
            Some(old) => *old = snapshot,
            None => *state = Box::into_raw(Box::new(snapshot)) as *mut c_void,
        }
    }
}

/// # Safety
/// The FMI 2.0 contract: `state` points to NULL or to a state this library made.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Status {
    with(c, "fmi2GetFMUstate", |comp| {
        if state.is_null() {
            return Err(FmuError::BadState("NULL pointer"));
        }
        // SAFETY: as `store` requires (the FMI contract).
        unsafe { store(state, comp.instance.snapshot()) };
        Ok(OK)
    })
}

/// # Safety
/// The FMI 2.0 contract: `state` is a state this library made.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> Status {
    with(c, "fmi2SetFMUstate", |comp| {
        // SAFETY: a Box<Snapshot> of ours, or NULL.
        let s = unsafe { (state as *const Snapshot).as_ref() }.ok_or(FmuError::BadState("NULL state"))?;
        comp.instance.restore(s).map(|_| OK)
    })
}

/// # Safety
/// The FMI 2.0 contract: `*state` is NULL or a state this library made, freed once.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Status {
    with(c, "fmi2FreeFMUstate", |_| {
        if !state.is_null() {
            // SAFETY: as documented.
            unsafe {
                if !(*state).is_null() {
                    drop(Box::from_raw(*state as *mut Snapshot));
                }
                *state = std::ptr::null_mut();
            }
        }
        Ok(OK)
    })
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: *mut c_void, state: *mut c_void, size: *mut usize) -> Status {
    with(c, "fmi2SerializedFMUstateSize", |_| {
        // SAFETY: a state of ours and a writable size.
        let s = unsafe { (state as *const Snapshot).as_ref() }.ok_or(FmuError::BadState("NULL state"))?;
        let size = unsafe { size.as_mut() }.ok_or(FmuError::BadState("NULL pointer"))?;
        *size = Instance::serialize(s).len();
        Ok(OK)
    })
}

/// # Safety
/// The FMI 2.0 contract: `bytes` holds `size` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: *mut c_void,
    state: *mut c_void,
    bytes: *mut c_char,
    size: usize,
) -> Status {
    with(c, "fmi2SerializeFMUstate", |_| {
        // SAFETY: a state of ours; a buffer of `size` bytes.
        let s = unsafe { (state as *const Snapshot).as_ref() }.ok_or(FmuError::BadState("NULL state"))?;
        let data = Instance::serialize(s);
        let out = unsafe { slice_mut(bytes as *mut u8, size)? };
        if out.len() < data.len() {
            return Err(FmuError::BadState("buffer shorter than fmi2SerializedFMUstateSize"));
        }
        out[..data.len()].copy_from_slice(&data);
        Ok(OK)
    })
}

/// # Safety
/// The FMI 2.0 contract: `bytes` holds `size` bytes; `state` is writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: *mut c_void,
    bytes: *const c_char,
    size: usize,
    state: *mut *mut c_void,
) -> Status {
    with(c, "fmi2DeSerializeFMUstate", |comp| {
        // SAFETY: a buffer of `size` bytes.
        let data = unsafe { slice(bytes as *const u8, size)? };
        let snapshot = comp.instance.deserialize(data)?;
        if state.is_null() {
            return Err(FmuError::BadState("NULL pointer"));
        }
        // SAFETY: as `store` requires (the FMI contract).
        unsafe { store(state, snapshot) };
        Ok(OK)
    })
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: *mut c_void,
    _unknowns: *const c_uint,
    _n_unknowns: usize,
    _knowns: *const c_uint,
    _n_knowns: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> Status {
    with(c, "fmi2GetDirectionalDerivative", |_| {
        Err(FmuError::Unsupported(
            "directional derivatives (providesDirectionalDerivative=\"false\")",
        ))
    })
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: *mut c_void,
    _vr: *const c_uint,
    _n: usize,
    _order: *const c_int,
    _value: *const f64,
) -> Status {
    with(c, "fmi2SetRealInputDerivatives", |_| {
        Err(FmuError::Unsupported(
            "input derivatives (canInterpolateInputs=\"false\"): the torques are held over a step",
        ))
    })
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: *mut c_void,
    _vr: *const c_uint,
    _n: usize,
    _order: *const c_int,
    _value: *mut f64,
) -> Status {
    with(c, "fmi2GetRealOutputDerivatives", |_| {
        Err(FmuError::Unsupported(
            "output derivatives (maxOutputDerivativeOrder=\"0\")",
        ))
    })
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, _no_set_prior: c_int) -> Status {
    with(c, "fmi2DoStep", |comp| comp.instance.do_step(t, h).map(|_| OK))
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> Status {
    with(c, "fmi2CancelStep", |_| {
        Err(FmuError::Unsupported(
            "cancelling: fmi2DoStep returns when the step is done",
        ))
    })
}

/// fmi2StatusKind: fmi2LastSuccessfulTime.
const LAST_SUCCESSFUL_TIME: c_int = 2;

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(c: *mut c_void, _kind: c_int, _value: *mut Status) -> Status {
    with(c, "fmi2GetStatus", |_| Ok(DISCARD))
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, value: *mut f64) -> Status {
    with(c, "fmi2GetRealStatus", |comp| {
        // SAFETY: a writable double, or NULL.
        match (kind, unsafe { value.as_mut() }) {
            (LAST_SUCCESSFUL_TIME, Some(v)) => {
                *v = comp.instance.time();
                Ok(OK)
            }
            _ => Ok(DISCARD),
        }
    })
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(c: *mut c_void, _kind: c_int, _value: *mut c_int) -> Status {
    with(c, "fmi2GetIntegerStatus", |_| Ok(DISCARD))
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: *mut c_void, _kind: c_int, _value: *mut c_int) -> Status {
    with(c, "fmi2GetBooleanStatus", |_| Ok(DISCARD))
}

/// # Safety
/// The FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(c: *mut c_void, _kind: c_int, _value: *mut *const c_char) -> Status {
    with(c, "fmi2GetStringStatus", |_| Ok(DISCARD))
}

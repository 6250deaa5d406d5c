"""fmpy, a real FMI 2.0 importer, on an FMU `flexjoint fmu` wrote (run by cli/tests/fmu.rs).

    fmu_client.py simulate FMU STOP INTERVAL START_VALUES_JSON   -> CSV on stdout
    fmu_client.py checks FMU                                    -> JSON on stdout
"""

import json
import shutil
import sys
from ctypes import byref

from fmpy import calloc, extract, free, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu


def simulate(fmu, stop, interval, start_values):
    problems = validate_fmu(fmu)
    if problems:
        sys.exit("validate_fmu: " + "; ".join(problems))
    result = simulate_fmu(
        fmu,
        start_time=0.0,
        stop_time=float(stop),
        output_interval=float(interval),
        start_values=json.loads(start_values),
    )
    names = result.dtype.names
    print(",".join(names))
    for row in result:
        print(",".join(repr(float(v)) for v in row))


def checks(fmu):
    """What an importer sees when it misuses the FMU: statuses and logged messages."""
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(fmu)
    messages = []

    def logger(component_environment, instance_name, status, category, message):
        messages.append(message.decode())

    slave = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipped,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="check",
    )
    out = {}

    def status_of(call):
        try:
            call()
            return "ok"
        except FMICallException as e:
            return {3: "error", 4: "fatal"}.get(e.status, str(e.status))

    # fmpy's default logger prints; this one records. The proxy formats the C varargs.
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(callbacks))
    slave.instantiate(callbacks=callbacks, loggingOn=False)
    out["bad_stiffness"] = status_of(lambda: slave.setReal([vr["stiffness1"]], [-1.0]))
    out["nan_torque"] = status_of(lambda: slave.setReal([vr["tau1"]], [float("nan")]))
    out["unknown_reference"] = status_of(lambda: slave.getReal([100000]))
    out["step_before_init"] = status_of(lambda: slave.doStep(0.0, 1e-3))
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    out["stiffness1_after_refusal"] = slave.getReal([vr["stiffness1"]])[0]
    out["fixed_after_init"] = status_of(lambda: slave.setReal([vr["q1_start"]], [0.1]))
    out["wrong_time"] = status_of(lambda: slave.doStep(0.5, 1e-3))
    slave.setReal([vr["tau1"]], [1.0])
    slave.doStep(0.0, 1e-3)
    saved = slave.getFMUstate()
    serialized = slave.serializeFMUstate(saved)
    slave.doStep(1e-3, 1e-3)
    first = slave.getReal([vr["q1"], vr["qd1"], vr["theta1"]])
    slave.setFMUstate(saved)
    slave.doStep(1e-3, 1e-3)
    again = slave.getReal([vr["q1"], vr["qd1"], vr["theta1"]])
    restored = slave.deSerializeFMUstate(serialized)
    slave.setFMUstate(restored)
    slave.doStep(1e-3, 1e-3)
    from_bytes = slave.getReal([vr["q1"], vr["qd1"], vr["theta1"]])
    out["restart"] = [first, again, from_bytes]
    slave.freeFMUstate(saved)
    slave.freeFMUstate(restored)
    # A tunable parameter changed while stepping takes effect at the next step.
    slave.setReal([vr["stiffness1"]], [2.0 * slave.getReal([vr["stiffness1"]])[0]])
    out["retuned"] = status_of(lambda: slave.doStep(2e-3, 1e-3))
    out["diverge"] = status_of(lambda: slave.setReal([vr["tau1"]], [1e300]) or slave.doStep(3e-3, 1e-3))
    out["after_divergence"] = status_of(lambda: slave.doStep(4e-3, 1e-3))
    slave.terminate()
    slave.freeInstance()
    out["wrong_guid"] = "refused"
    other = FMU2Slave(
        guid="{00000000-0000-0000-0000-000000000000}",
        unzipDirectory=unzipped,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="wrong guid",
    )
    try:
        other.instantiate(callbacks=callbacks, loggingOn=False)
        out["wrong_guid"] = "accepted"
    except Exception:
        pass
    out["messages"] = messages
    shutil.rmtree(unzipped, ignore_errors=True)
    print(json.dumps(out))


def warnings(fmu):
    """The messages logged while the FMU is instantiated (the loader's warnings)."""
    md = read_model_description(fmu)
    unzipped = extract(fmu)
    messages = []

    def logger(component_environment, instance_name, status, category, message):
        messages.append([status, message.decode()])

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(callbacks))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="w")
    slave.instantiate(callbacks=callbacks, loggingOn=False)
    slave.freeInstance()
    shutil.rmtree(unzipped, ignore_errors=True)
    print(json.dumps(messages))


if __name__ == "__main__":
    {"simulate": simulate, "checks": checks, "warnings": warnings}[sys.argv[1]](*sys.argv[2:])

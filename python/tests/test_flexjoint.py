"""The Python package against the CLI, a separate process on the same description: the
numbers must be the same bits (the same code), the transfer functions the same response."""

import json
import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

import flexjoint

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = os.environ.get("FLEXJOINT_BIN", str(ROOT / "target" / "release" / "flexjoint"))


def cli(*args):
    out = subprocess.run([BIN, *args], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out.stdout


def cli_json(*args):
    return json.loads(cli(*args))


def need(module):
    """The module, or a skip saying why; with FLEXJOINT_REQUIRE_CLIENTS (CI) a failure."""
    if os.environ.get("FLEXJOINT_REQUIRE_CLIENTS"):
        return __import__(module, fromlist=["_"])
    return pytest.importorskip(module)


def csv(values):
    return ",".join(repr(float(v)) for v in values)


@pytest.fixture(scope="module")
def my_arm(tmp_path_factory):
    """A description folder that is not built in: rr_vertical with a heavier forearm."""
    folder = tmp_path_factory.mktemp("descriptions") / "my_arm"
    shutil.copytree(ROOT / "robot-descriptions" / "rr_vertical", folder)
    urdf = folder / "robot.urdf"
    text = urdf.read_text()
    assert '<mass value="2.5"/>' in text
    urdf.write_text(text.replace('<mass value="2.5"/>', '<mass value="3.25"/>', 1))
    return str(folder)


def state(n, k):
    rng = np.random.default_rng(k)
    return [rng.uniform(-1.0, 1.0, n) for _ in range(5)]


@pytest.mark.parametrize("robot", ["scara2", "ur5", "my_arm"])
def test_dynamics_and_the_elastic_law_equal_the_cli_bitwise(robot, my_arm):
    name = my_arm if robot == "my_arm" else robot
    arm = flexjoint.Robot(name)
    assert arm.backend == ("runtime" if robot == "my_arm" else "compiled")
    n = arm.dof
    for k in range(3):
        q, qd, theta, thetad, v = state(n, k)
        ref = cli_json("eval", "--robot", name, "--q", csv(q), "--qd", csv(qd))
        assert np.array_equal(arm.mass_matrix(q), np.array(ref["M"]))
        assert np.array_equal(arm.gravity(q), np.array(ref["g"]))
        assert np.array_equal(arm.bias(q, qd), np.array(ref["n"]))
        assert np.array_equal(arm.coriolis(q, qd), np.array(ref["C"]))
        assert np.array_equal(arm.christoffel(q), np.array(ref["christoffel"]))
        law = cli_json(
            "fl", "--robot", name, "--law", "elastic", "--q", csv(q), "--qd", csv(qd),
            "--theta", csv(theta), "--thetad", csv(thetad), "--v", csv(v),
        )
        out = arm.elastic_law(q, qd, theta, thetad, v)
        assert np.array_equal(out["tau"], np.array(law["tau"]))
        assert np.array_equal(out["qdd"], np.array(law["qdd"]))


def test_a_batch_is_the_single_calls_in_one_call():
    arm = flexjoint.Robot("ur5")
    rng = np.random.default_rng(7)
    q, qd = rng.uniform(-2, 2, (4, 5, 6)), rng.uniform(-1, 1, (4, 5, 6))
    M = arm.mass_matrix(q)
    assert M.shape == (4, 5, 6, 6)
    assert arm.potential_energy(q).shape == (4, 5)
    assert arm.christoffel(q[0]).shape == (5, 6, 6, 6)
    n = arm.bias(q, qd)
    for a in range(4):
        for b in range(5):
            assert np.array_equal(M[a, b], arm.mass_matrix(q[a, b]))
            assert np.array_equal(n[a, b], arm.bias(q[a, b], qd[a, b]))
    tau = arm.ejm_law(q[0], qd[0], q[0], qd[0], np.ones((5, 6)))["tau"]
    assert tau.shape == (5, 6)
    assert np.array_equal(tau[2], arm.ejm_law(q[0, 2], qd[0, 2], q[0, 2], qd[0, 2], np.ones(6))["tau"])


def test_shapes_and_names_are_checked():
    arm = flexjoint.Robot("scara2")
    with pytest.raises(ValueError, match=r"shape \(3,\); every argument must have shape \(\.\.\., 2\)"):
        arm.mass_matrix(np.zeros(3))
    with pytest.raises(ValueError, match="qd: shape"):
        arm.bias(np.zeros((4, 2)), np.zeros((5, 2)))
    with pytest.raises(ValueError, match="backend 'fast'"):
        flexjoint.Robot("scara2", backend="fast")
    with pytest.raises(ValueError, match="law 'magic'"):
        arm.law("magic", *[np.zeros(2)] * 5)


def test_to_control_has_the_frequency_response_of_flexjoint_tf():
    control = need("control")
    omega = [0.1, 1.0, 10.0, 100.0, 1000.0]
    for robot, q0, pair in [("scara2", [0.1, 0.5], None), ("ur5", [0.1, -0.4, 0.8, 0.3, -1.2, 0.5], (2, 3))]:
        arm = flexjoint.Robot(robot)
        args = ["tf", "--robot", robot, "--q", csv(q0), "--omega", csv(omega)]
        if pair:
            args += ["--pair", f"{pair[0]},{pair[1]}"]
        ref = cli_json(*args)
        g = arm.transfer(q0, pair=pair)
        assert np.array_equal(g.den, np.array(ref["den"]))
        sys = g.to_control()
        assert isinstance(sys, control.TransferFunction) and sys.ninputs == 2 and sys.noutputs == 2
        response = sys(1j * np.array(omega))  # (2, 2, len(omega))
        for k, point in enumerate(ref["freq"]):
            for i in range(2):
                for j in range(2):
                    want = complex(point["G"][i][j]["re"], point["G"][i][j]["im"])
                    got = response[i, j, k]
                    assert abs(got - want) <= 1e-12 * abs(want), (robot, k, i, j, got, want)
                    assert abs(g.freq(omega)[k, i, j] - want) <= 1e-12 * abs(want)


def test_a_bad_folder_raises_value_error_with_the_loader_s_message(tmp_path):
    folder = tmp_path / "broken"
    shutil.copytree(ROOT / "robot-descriptions" / "scara2", folder)
    table = folder / "transmissions.toml"
    text = table.read_text()
    table.write_text(text.replace("stiffness = 3.0e4", "stiffness = -3.0e4", 1))
    with pytest.raises(ValueError) as e:
        flexjoint.Robot(str(folder))
    message = str(e.value)
    line = 1 + text.split("stiffness = 3.0e4")[0].count("\n")
    assert f"transmissions.toml:{line}: table entry 'joint1': " in message, message
    assert "must be positive" in message
    with pytest.raises(FileNotFoundError, match="neither a folder nor a built-in robot"):
        flexjoint.Robot(str(tmp_path / "missing"))


def test_simulate_returns_the_cli_s_log(tmp_path):
    arm = flexjoint.Robot("scara2")
    log = arm.simulate("ejm", controller="open-loop", torque=[1.0, 0.5], t_end=0.2)
    out = tmp_path / "open.csv"
    cli("simulate", "--robot", "scara2", "--plant", "ejm", "--controller", "open-loop", "--torque", "1,0.5",
        "--t-end", "0.2", "--out", str(out))
    lines = out.read_text().splitlines()
    header = lines[0].split(",")
    assert list(log) == header
    ref = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    for k, name in enumerate(header):
        assert np.array_equal(log[name], ref[:, k]), name
    pandas = need("pandas")
    frame = log.to_pandas()
    assert isinstance(frame, pandas.DataFrame) and frame.index.name == "t_s" and len(frame) == 201


def test_the_dask_example_writes_the_cli_s_robustness_csv(tmp_path):
    need("dask.distributed")
    flags = ["--quick", "--samples", "20", "--seed", "3"]
    cli("robustness", "--robot", "scara2", *flags, "--out", str(tmp_path / "cli"))
    out = tmp_path / "dask.csv"
    example = ROOT / "python" / "examples" / "dask_robustness.py"
    run = subprocess.run(
        [os.sys.executable, str(example), "--robot", "scara2", "--workers", "2", "--out", str(out), "--", *flags],
        capture_output=True, text=True,
    )
    assert run.returncode == 0, run.stderr
    assert out.read_bytes() == (tmp_path / "cli" / "robustness.csv").read_bytes()


def test_a_robustness_sample_is_a_pure_function_of_its_arguments():
    flags = ["--quick", "--samples", "4", "--seed", "11"]
    a = flexjoint.robustness_sample("scara2", flags, 3)
    assert a == flexjoint.robustness_sample("scara2", flags, 3)
    assert a != flexjoint.robustness_sample("scara2", flags, 2)
    assert all(line.split(",")[1] == "3" for line in a.splitlines())
    with pytest.raises(ValueError, match="sample 5: the run has samples 0 to 4"):
        flexjoint.robustness_sample("scara2", flags, 5)
    with pytest.raises(ValueError, match="--sampels"):
        flexjoint.robustness_sample("scara2", ["--sampels", "4"], 0)


def test_study_writes_the_cli_s_tables_and_returns_them_as_records(tmp_path):
    stages = []
    result = flexjoint.study("scara2", ["--quick"], out=str(tmp_path / "py"), progress=stages.append)
    cli("study", "--robot", "scara2", "--quick", "--out", str(tmp_path / "cli"))
    ours, theirs = tmp_path / "py", tmp_path / "cli"
    tables = sorted(p.relative_to(theirs).as_posix() for p in theirs.rglob("*.csv"))
    assert sorted(p.relative_to(ours).as_posix() for p in ours.rglob("*.csv")) == tables
    for rel in tables:
        a, b = (ours / rel).read_text(), (theirs / rel).read_text()
        if rel == "tables/controller_cost.csv" or "findings" in rel:
            # They quote the measured nanoseconds per controller cycle: the same table, other timings.
            assert a.splitlines()[0] == b.splitlines()[0] and len(a.splitlines()) == len(b.splitlines())
            continue
        assert a == b, rel
    assert (ours / "report.html").is_file() and result.folder == str(ours)
    metrics = result["metrics"]
    header = (theirs / "metrics.csv").read_text().splitlines()[0].split(",")
    assert list(metrics[0]) == header and len(metrics) == len((theirs / "metrics.csv").read_text().splitlines()) - 1
    assert isinstance(metrics[0]["rmse"], float)
    assert "designs" in " ".join(stages) or len(stages) >= 3, stages
    # Without `out`, nothing is left behind.
    assert flexjoint.study("scara2", ["--quick", "--no-limits"]).folder is None


def test_interaction_metrics_are_flexjoint_analyze_s():
    arm = flexjoint.Robot("scara2")
    for decoupler in [None, "simplified", "svd"]:
        args = ["analyze", "--robot", "scara2", "--q", "0.1,0.5", "--points", "7"]
        if decoupler:
            args += ["--decoupler", decoupler]
        ref = cli_json(*args)
        got = arm.interaction([0.1, 0.5], decoupler=decoupler, points=7)
        assert got["decoupler"] == ref["decoupler"]
        assert np.array_equal(got["omega"], [p["omega"] for p in ref["points"]])
        assert np.array_equal(got["rga_number"], [p["rga_number"] for p in ref["points"]])
        assert np.array_equal(got["gershgorin_ratio"], [p["gershgorin_ratio"] for p in ref["points"]])
        assert got["rga"].shape == (7, 2, 2) and got["rga"].dtype == complex
    # Decoupled by the simplified decoupler: the RGA is the identity to round-off.
    assert np.max(arm.interaction([0.1, 0.5], decoupler="simplified")["rga_number"]) < 1e-9
    with pytest.raises(ValueError, match="decoupler 'magic'"):
        arm.interaction([0.1, 0.5], decoupler="magic")


def test_the_closed_form_decoupler_is_the_numeric_design_and_python_control_agrees():
    need("control")
    omega = [0.3, 3.0, 30.0, 300.0]
    for robot, q0, pair in [("scara2", [0.1, 0.5], None), ("ur5", [0.1, -0.4, 0.8, 0.3, -1.2, 0.5], (1, 3))]:
        arm = flexjoint.Robot(robot)
        for kind in ["ideal", "simplified", "simplified3", "inverted"]:
            closed = arm.closed_form_decoupler(q0, kind, pair)
            d = closed.freq(omega)
            # The run-time design from G(s, q0) (Decoupler::design), a separate path.
            numeric = arm.decoupler(q0, kind, omega, pair)["D"]
            if kind == "inverted":
                # Its closed form holds the loop ratios: u = [[1, d12], [d21, 1]]^-1 c per ω.
                one = np.ones(len(omega))
                loop = np.stack([[one, d[:, 0, 1]], [d[:, 1, 0], one]]).transpose(2, 0, 1)
                d = np.linalg.inv(loop)
            assert np.allclose(d, numeric, rtol=1e-9, atol=1e-12 * np.abs(numeric).max()), (robot, kind)
            tf = closed.to_control()
            for w in omega:
                assert np.allclose(tf(1j * w), closed.freq([w])[0], rtol=1e-12), (robot, kind, w)
    with pytest.raises(ValueError, match="no closed form"):
        flexjoint.Robot("scara2").closed_form_decoupler([0.1, 0.5], "static")
    with pytest.raises(ValueError, match="no closed-form"):
        flexjoint.Robot("scara2").decoupler_coefficients([0.1, 0.5], "ideal", 1, 0)


def test_a_decoupler_times_g_is_the_decoupled_system():
    arm = flexjoint.Robot("scara2")
    q0, omega = [0.1, 0.5], [0.3, 3.0, 30.0, 300.0]
    g = arm.transfer(q0).freq(omega)  # numpy's own polynomial evaluation of the closed forms
    for kind in ["static", "ideal", "simplified", "inverted"]:
        r = arm.decoupler(q0, kind, omega)
        gd = g @ r["D"]
        assert np.allclose(gd, r["GD"], rtol=1e-9, atol=1e-12 * np.abs(gd).max()), kind
    simplified = arm.decoupler(q0, "simplified", omega)["GD"]
    assert np.max(np.abs(simplified[:, 0, 1]) / np.abs(simplified[:, 0, 0])) < 1e-9

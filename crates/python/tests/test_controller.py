"""The control step from Python against `ivf step --json` on random states (the same qdot and
diagnostics), fk against `ivf fk`, errors by kind, and the Python call's overhead measured."""

import json
import os
import signal
import subprocess
import sys
import time
import timeit

import numpy as np
import pytest

import ivf

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
IVF = os.environ.get("IVF", os.path.join(ROOT, "target", "debug", "ivf"))
Q0 = np.array([-0.5, 0.7, 0.0, -1.3, 0.0, 1.1, 0.0])


def text(v):
    return ",".join(repr(float(x)) for x in v)


def cli_step(q, start, target, force, torque, backend, extra=()):
    assert os.access(IVF, os.X_OK), f"{IVF}: no ivf binary (set IVF, or cargo build --bin ivf)"
    r = subprocess.run([IVF, "step", "--q", text(q), "--start", text(start), "--target", text(target),
                        "--force", text(force), "--torque", text(torque), "--backend", backend, "--json",
                        *extra], capture_output=True, text=True, check=True)
    return json.loads(r.stdout)


@pytest.mark.parametrize("backend", ["qp-goldfarb-idnani", "classical", "qp-clarabel"])
def test_the_step_is_ivf_steps_on_random_states(backend):
    rng = np.random.default_rng(7)
    for _ in range(8):
        q = Q0 + rng.uniform(-0.3, 0.3, 7)
        pose, _ = ivf.fk(q)
        start = pose[:3, 3] + rng.uniform(-0.02, 0.02, 3)
        target = np.concatenate([start + rng.uniform(-0.3, 0.3, 3), rng.uniform(-1.0, 1.0, 3)])
        force, torque = rng.uniform(-5.0, 5.0, 3), rng.uniform(-0.3, 0.3, 3)
        c = ivf.Controller(start, target, backend=backend)
        qdot, d = c.step(q, force, torque)
        ref = cli_step(q, start, target, force, torque, backend)
        assert qdot.shape == (7,)
        assert np.allclose(qdot, np.array(ref["qdot"]).reshape(-1), rtol=1e-12, atol=1e-15), (qdot, ref["qdot"])
        for key in ("beta_term", "status", "iterations", "convexified"):
            assert d[key] == ref["diagnostics"][key], key
        for key in ("mu", "velocity_scale", "beta_before_deg"):
            a, b = d[key], ref["diagnostics"][key]
            assert (a is None and b is None) or abs(a - b) <= 1e-12 * (1 + abs(b)), (key, a, b)


def test_fk_is_ivf_fks():
    q = Q0 + 0.1
    pose, jac = ivf.fk(q)
    r = subprocess.run([IVF, "fk", "--q", text(q), "--json"], capture_output=True, text=True, check=True)
    ref = json.loads(r.stdout)
    assert pose.shape == (4, 4) and jac.shape == (6, 7)
    assert np.allclose(pose[:3, 3], ref["position"], atol=1e-12), (pose, ref)
    assert np.allclose(pose[:3, :3], ref["rotation"], atol=1e-12), (pose, ref)
    assert np.allclose(jac, ref["jacobian"], atol=1e-12)
    assert np.array_equal(pose[3], [0.0, 0.0, 0.0, 1.0])


def test_errors_raise_one_type_per_kind():
    start, target = [0.5, 0.0, 0.5], [0.6, 0.2, 0.4, 0.0, 0.0, 1.0]
    c = ivf.Controller(start, target)
    with pytest.raises(ivf.StepError, match=r"q\[2\] = NaN"):
        c.step(np.array([0, 0, np.nan, 0, 0, 0, 0.0]), np.zeros(3), np.zeros(3))
    with pytest.raises(ivf.StepError, match="force"):
        c.step(Q0, np.array([1e6, 0, 0.0]), np.zeros(3))
    with pytest.raises(ValueError, match=r"force has shape \(2,\); expected \(3,\)"):
        c.step(Q0, np.zeros(2), np.zeros(3))
    with pytest.raises(ivf.GuidanceError, match="start and target"):
        ivf.Controller(start, start + [0.0, 0.0, 0.0])
    with pytest.raises(ivf.SettingsError, match="backend"):
        ivf.Controller(start, target, backend="nope")
    with pytest.raises(ivf.SettingsError, match="scheme"):
        ivf.Controller(start, target, scheme="nope")
    with pytest.raises(ivf.SettingsError, match="settings"):
        ivf.Controller(start, target, settings="[ik]\nnot_a_key = 1\n")
    with pytest.raises(ivf.RobotError, match="no-such.urdf"):
        ivf.Controller(start, target, robot="no-such.urdf")
    for e in (ivf.StepError, ivf.GuidanceError, ivf.SettingsError, ivf.RobotError, ivf.UnavailableError):
        assert issubclass(e, ValueError)


def test_the_python_call_overhead_is_measured(capsys):
    """The step from Python against the same steps inside Rust (`time_steps`), printed; the full
    measurement is scripts/bench_python_step.py."""
    pose, _ = ivf.fk(Q0)
    c = ivf.Controller(pose[:3, 3], np.concatenate([pose[:3, 3] + [0.1, 0.2, -0.1], [0.0, 0.0, 1.0]]))
    f, t = np.array([3.0, 1.0, 0.0]), np.array([0.0, 0.0, 0.1])
    n = 2000
    best = min(timeit.repeat(lambda: c.step(Q0, f, t), number=n, repeat=5)) / n
    rust = min(c.time_steps(Q0, f, t, n) for _ in range(5)) / n
    with capsys.disabled():
        print(f"\nivf.Controller.step from Python: {best * 1e6:.2f} us a call, inside Rust {rust * 1e6:.2f} us"
              f" (best of 5 x {n})")
    assert 0 < rust < 1e-2 and 0 < best < 1e-2
    with pytest.raises(ivf.StepError, match=r"q\[0\] = NaN"):
        c.time_steps(np.array([np.nan, 0, 0, 0, 0, 0, 0.0]), f, t, 1)


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + " }"
    return repr(v)


def toml_keys(table):
    return "".join(f"{k} = {toml_value(v)}\n" for k, v in table.items())


@pytest.mark.parametrize("name", ["exp1", "exp2"])
def test_an_experiments_controller_is_ivf_step_with_its_tables(name, tmp_path):
    """The fixture from the experiment file, checked against its stated geometry; the step
    against `ivf step --json` given the file's own settings and guidance tables."""
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    with open(os.path.join(ROOT, "experiments", f"{name}.toml"), "rb") as f:
        e = tomllib.load(f)
    c = ivf.Controller.from_experiment(name)
    q0 = np.array(c.q0)
    assert np.array_equal(q0, e["q0"])
    pose, _ = ivf.fk(q0)
    start, target = np.array(c.start), np.array(c.target)
    assert np.allclose(start, pose[:3, 3], atol=1e-15)
    to = target[:3] - start
    eta = np.array(e["target"]["direction"]) / np.linalg.norm(e["target"]["direction"])
    assert abs(np.linalg.norm(to) - e["target"]["distance_m"]) < 1e-12
    assert np.allclose(to / np.linalg.norm(to), eta, atol=1e-12)
    # The rotation from the start orientation to the target's: its angle and its angle to eta.
    rv = target[3:]
    th = np.linalg.norm(rv)
    k = rv / th
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    rd = np.eye(3) + np.sin(th) * kx + (1 - np.cos(th)) * kx @ kx
    rel = rd @ pose[:3, :3].T
    angle = np.degrees(np.arccos((np.trace(rel) - 1) / 2))
    axis = np.array([rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]])
    beta0 = np.degrees(np.arccos(axis @ eta / np.linalg.norm(axis)))
    assert abs(angle - e["target"]["rotation_deg"]) < 1e-9
    assert abs(beta0 - e["target"]["beta0_deg"]) < 1e-9
    settings = tmp_path / "settings.toml"
    settings.write_text("".join(f"[{t}]\n" + toml_keys(e[t]) for t in ("loop", "safety", "ik", "beta", "solver")
                                if t in e))
    params = tmp_path / "params.toml"
    params.write_text(toml_keys(e.get("guidance", {})))
    rng = np.random.default_rng(3)
    for scheme in e["schemes"]:
        c = ivf.Controller.from_experiment(name, scheme=scheme)
        for _ in range(3):
            q = q0 + rng.uniform(-0.05, 0.05, 7)
            force, torque = rng.uniform(-5.0, 5.0, 3), rng.uniform(-0.3, 0.3, 3)
            qdot, d = c.step(q, force, torque)
            ref = cli_step(q, start, target, force, torque, "qp-goldfarb-idnani",
                           ["--scheme", scheme, "--settings", str(settings), "--params", str(params)])
            assert np.allclose(qdot, np.array(ref["qdot"]).reshape(-1), rtol=1e-12, atol=1e-15), \
                (scheme, qdot, ref["qdot"])
            assert d["status"] == ref["diagnostics"]["status"]


def test_svf_steps_in_the_mode_given():
    """S-VF's switch as `ivf step --scheme svf --svf-mode`; translation mode does not turn the tool."""
    start, target = np.array([0.5, 0.0, 0.5]), np.array([0.6, 0.2, 0.4, 0.0, 0.0, 1.0])
    c = ivf.Controller(start, target, scheme="svf")
    pose, jac = ivf.fk(Q0)
    f, t = np.array([3.0, 1.0, 0.0]), np.array([0.0, 0.0, 0.4])
    for mode in ("translate", "rotate"):
        qdot, _ = c.step(Q0, f, t, mode=mode)
        ref = cli_step(Q0, start, target, f, t, "qp-goldfarb-idnani", ["--scheme", "svf", "--svf-mode", mode])
        assert np.allclose(qdot, np.array(ref["qdot"]).reshape(-1), rtol=1e-12, atol=1e-15), (mode, qdot)
        turn = np.linalg.norm(jac[3:] @ qdot)
        assert turn < 1e-9 if mode == "translate" else turn > 1e-3, (mode, turn)
    with pytest.raises(ivf.SettingsError, match=r'mode = "sideways"'):
        c.step(Q0, f, t, mode="sideways")
    with pytest.raises(ivf.SettingsError, match="no-such-experiment"):
        ivf.Controller.from_experiment("no-such-experiment")


def test_the_overhead_script_writes_its_rows_and_refuses_bad_counts(tmp_path):
    import csv
    import sys
    script = os.path.join(ROOT, "scripts", "bench_python_step.py")
    out = tmp_path / "python_step.csv"
    r = subprocess.run([sys.executable, script, "--states", "2", "--repeat", "1", "--number", "3",
                        "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader(open(out)))
    assert [x["backend"] for x in rows] == ["qp-goldfarb-idnani", "classical"]
    for x in rows:
        assert float(x["python_step_us"]) > 0 and float(x["rust_step_us"]) > 0, x
        assert x["commit"] and x["command"].startswith("scripts/bench_python_step.py"), x
    r = subprocess.run([sys.executable, script, "--states", "0", "--out", str(tmp_path / "no.csv")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "--states 0" in r.stderr, r.stderr
    assert not (tmp_path / "no.csv").exists()


def test_array_likes_as_numpy_users_expect():
    start, target = [0.5, 0.0, 0.5], [0.6, 0.2, 0.4, 0.0, 0.0, 1.0]
    c = ivf.Controller(start, target)
    f, t = np.array([3.0, 1.0, 0.0]), np.array([0.0, 0.0, 0.1])
    qdot, _ = c.step(Q0, f, t)
    c2 = ivf.Controller(start, target)
    for q, force, torque in ((list(Q0), list(f), tuple(t)),
                             (Q0.reshape(7, 1), f.reshape(1, 3), t),
                             (np.round(Q0 * 1000).astype(int) / 1000, [3, 1, 0], [0, 0, 0.1])):
        c2 = ivf.Controller(start, target)
        got, _ = c2.step(q, force, torque)
        assert np.allclose(got, qdot, atol=1e-9)
    # An experiment's q0 (a list) goes straight back into step.
    e = ivf.Controller.from_experiment("exp2")
    e.step(e.q0, f, t)
    with pytest.raises(ValueError, match=r"q has shape \(7, 2\); expected \(7,\)"):
        c.step(np.zeros((7, 2)), f, t)
    with pytest.raises(TypeError, match="force is complex"):
        c.step(Q0, f + 1j, t)
    pose, jac = ivf.fk(list(Q0))
    assert np.allclose(pose, ivf.fk(Q0)[0])


def test_q_outside_the_joint_limits_needs_the_override():
    start, target = [0.5, 0.0, 0.5], [0.6, 0.2, 0.4, 0.0, 0.0, 1.0]
    c = ivf.Controller(start, target)
    far = np.full(7, 10.0)
    with pytest.raises(ivf.StepError, match="outside its limits.*allow_outside_limits"):
        ivf.fk(far)
    with pytest.raises(ivf.StepError, match="outside its limits"):
        c.step(far, np.zeros(3), np.zeros(3))
    ivf.fk(far, allow_outside_limits=True)
    c.step(far, np.zeros(3), np.zeros(3), allow_outside_limits=True)
    # The CLI refuses the same q the same way.
    o = subprocess.run([IVF, "fk", "--q", ",".join(["10"] * 7)], capture_output=True, text=True)
    assert o.returncode == 2 and "outside its limits" in o.stderr


def test_time_steps_is_bounded():
    c = ivf.Controller([0.5, 0.0, 0.5], [0.6, 0.2, 0.4, 0.0, 0.0, 1.0])
    for n in (0, 10_000_001):
        with pytest.raises(ValueError, match=f"n = {n}: expected 1 to 10000000"):
            c.time_steps(Q0, np.zeros(3), np.zeros(3), n)


def test_time_steps_can_be_interrupted():
    """Ctrl-C (SIGINT) stops a long time_steps within a moment."""
    code = (
        "import numpy as np, ivf, sys, time\n"
        "c = ivf.Controller([0.5, 0.0, 0.5], [0.6, 0.2, 0.4, 0.0, 0.0, 1.0])\n"
        "q = np.array([0.0, 0.5, 0.0, -1.2, 0.0, 1.0, 0.0])\n"
        "print('ready', flush=True)\n"
        "try:\n"
        "    c.time_steps(q, np.array([3.0, 1.0, 0.0]), np.zeros(3), 10_000_000)\n"
        "    print('finished', flush=True)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    time.sleep(0.3)
    sent = time.time()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=60)
    assert out.strip() == "interrupted", out
    assert time.time() - sent < 2.0


def test_settings_out_of_their_ranges_are_refused():
    start, target = [0.5, 0.0, 0.5], [0.6, 0.2, 0.4, 0.0, 0.0, 1.0]
    for text, field in (("[safety]\ntcp_speed_limit = inf\n", "safety.tcp_speed_limit"),
                        ("[beta]\nk = 1e308\n", "beta.k"),
                        ("[ik]\nconvexify_floor = 1e308\n", "ik.convexify_floor")):
        with pytest.raises(ivf.SettingsError, match=field):
            ivf.Controller(start, target, settings=text)

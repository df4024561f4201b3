"""The control step from Python against `ivf step --json` on random states (the same qdot and
diagnostics), fk against `ivf fk`, errors by kind, and the Python call's overhead measured."""

import json
import os
import subprocess
import timeit

import numpy as np
import pytest

import ivf

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
IVF = os.environ.get("IVF", os.path.join(ROOT, "target", "debug", "ivf"))
Q0 = np.array([-0.5, 0.7, 0.0, -1.3, 0.0, 1.1, 0.0])


def text(v):
    return ",".join(repr(float(x)) for x in v)


def cli_step(q, start, target, force, torque, backend):
    assert os.access(IVF, os.X_OK), f"{IVF}: no ivf binary (set IVF, or cargo build --bin ivf)"
    r = subprocess.run([IVF, "step", "--q", text(q), "--start", text(start), "--target", text(target),
                        "--force", text(force), "--torque", text(torque), "--backend", backend, "--json"],
                       capture_output=True, text=True, check=True)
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
    pose, _ = ivf.fk(Q0)
    c = ivf.Controller(pose[:3, 3], np.concatenate([pose[:3, 3] + [0.1, 0.2, -0.1], [0.0, 0.0, 1.0]]))
    f, t = np.array([3.0, 1.0, 0.0]), np.array([0.0, 0.0, 0.1])
    n = 2000
    best = min(timeit.repeat(lambda: c.step(Q0, f, t), number=n, repeat=5)) / n
    with capsys.disabled():
        print(f"\nivf.Controller.step from Python: {best * 1e6:.2f} us a call (best of 5 x {n})")
    assert 0 < best < 1e-2

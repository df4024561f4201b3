#!/usr/bin/env python3
"""Check ``ivf fk`` on URDFs we did not write against Pinocchio.

For each robot (the Franka Panda of example-robot-data, the KUKA iiwa and the Panda of pybullet's
``pybullet_data``, the Panda copy in ``robots/`` and our own URDF of the KUKA LBR Med 7 R800), at ``--configs`` random joint
configurations inside the file's limits, compares the TCP position, rotation and the geometric
Jacobian (rows [v; omega], LOCAL_WORLD_ALIGNED) printed by ``ivf fk --robot FILE --tip LINK --json``
with Pinocchio's ``oMf`` and ``computeFrameJacobian``. Our DH preset (``ivf fk`` without
``--robot``) is compared with Pinocchio on our URDF too. Exit 1 when an entry differs by more than
``--tol`` (1e-12), 2 when a robot file or the ``ivf`` binary is missing.

Writes ``results/urdf_validation.csv``: one row per robot with the largest differences.
"""

import argparse
import csv
import json
import os
import subprocess
import sys
import sysconfig
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def third_party():
    site = sysconfig.get_paths()["purelib"]
    erd = os.path.join(site, "cmeel.prefix", "share", "example-robot-data", "robots")
    try:
        import pybullet_data

        pbd = pybullet_data.getDataPath()
    except ImportError:
        pbd = os.path.join(site, "pybullet_data")
    panda = os.path.join(erd, "panda_description", "urdf", "panda.urdf")
    ours = os.path.join(ROOT, "robots", "kuka_lbr_med7_r800.urdf")
    # (label, URDF given to Pinocchio, --robot for ivf (None: the DH preset), --tip, TCP frame)
    return [
        ("panda (example-robot-data)", panda, panda, "panda_link8", "panda_link8"),
        ("panda hand tcp (example-robot-data)", panda, panda, "panda_hand_tcp", "panda_hand_tcp"),
        ("kuka iiwa (pybullet_data)", os.path.join(pbd, "kuka_iiwa", "model.urdf"), "same", None, "lbr_iiwa_link_7"),
        ("panda (pybullet_data)", os.path.join(pbd, "franka_panda", "panda.urdf"), "same", "panda_hand", "panda_hand"),
        ("panda (robots/, committed copy)", os.path.join(ROOT, "robots", "franka_panda.urdf"), "same", "panda_hand_tcp", "panda_hand_tcp"),
        ("kuka lbr med 7 (our urdf)", ours, ours, None, "tcp"),
        ("kuka lbr med 7 (DH preset)", ours, None, None, "tcp"),
    ]


def ivf_fk(ivf, robot, tip, q):
    cmd = [ivf, "fk", "--json", "--q", ",".join(repr(float(x)) for x in q)]
    if robot is not None:
        cmd += ["--robot", robot]
    if tip is not None:
        cmd += ["--tip", tip]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed: {out.stderr.strip()}")
    return json.loads(out.stdout)


def pin_fk(pin, model, data, names, frame, q):
    """Pinocchio's pose and Jacobian of `frame` with the named joints at `q`, others neutral."""
    qp = pin.neutral(model)
    cols = []
    for name, v in zip(names, q):
        j = model.joints[model.getJointId(name)]
        if j.nq == 1:
            qp[j.idx_q] = v
        else:  # continuous joint: (cos, sin)
            qp[j.idx_q], qp[j.idx_q + 1] = np.cos(v), np.sin(v)
        cols.append(j.idx_v)
    pin.forwardKinematics(model, data, qp)
    pin.updateFramePlacements(model, data)
    m = data.oMf[frame]
    jac = pin.computeFrameJacobian(model, data, qp, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return m.translation, m.rotation, jac[:, cols]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ivf", default=os.path.join(ROOT, "target", "debug", "ivf"), help="the ivf binary")
    ap.add_argument("--configs", type=int, default=200, help="random configurations per robot")
    ap.add_argument("--tol", type=float, default=1e-12)
    ap.add_argument("--seed", type=int, default=16)
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "urdf_validation.csv"))
    a = ap.parse_args()
    try:
        import pinocchio as pin
    except ImportError as e:
        print(f"error: pinocchio is not installed ({e}); run scripts/venv.sh", file=sys.stderr)
        return 2
    if not os.access(a.ivf, os.X_OK):
        print(f"error: {a.ivf} is not an executable; build it with `cargo build --bin ivf`", file=sys.stderr)
        return 2
    rng = np.random.default_rng(a.seed)
    version = subprocess.run([a.ivf, "--version"], capture_output=True, text=True).stdout.strip()
    rows, worst_all = [], 0.0
    for label, urdf, robot_arg, tip, frame_name in third_party():
        robot_arg = urdf if robot_arg == "same" else robot_arg
        if not os.path.isfile(urdf):
            print(f"error: {label}: {urdf} is missing (scripts/requirements.txt installs it)", file=sys.stderr)
            return 2
        model = pin.buildModelFromUrdf(urdf)
        data = model.createData()
        # The chain's joint names from ivf itself.
        probe = subprocess.run(
            [a.ivf, "fk", "--json", "--allow-outside-limits", "--q", "0,0,0,0,0,0,0"]
            + (["--robot", robot_arg] if robot_arg else []) + (["--tip", tip] if tip else []),
            capture_output=True, text=True)
        if probe.returncode != 0:
            print(f"error: {label}: ivf fk failed: {probe.stderr.strip()}", file=sys.stderr)
            return 2
        names = json.loads(probe.stdout)["joints"]
        lo = np.array([model.lowerPositionLimit[model.joints[model.getJointId(n)].idx_q] for n in names])
        hi = np.array([model.upperPositionLimit[model.joints[model.getJointId(n)].idx_q] for n in names])
        if not model.existFrame(frame_name):
            print(f"error: {label}: Pinocchio has no frame {frame_name}", file=sys.stderr)
            return 2
        fid = model.getFrameId(frame_name)
        worst = {"position": 0.0, "rotation": 0.0, "jacobian": 0.0}
        for _ in range(a.configs):
            # Strictly inside the limits (ivf refuses values outside them).
            q = lo + (hi - lo) * rng.uniform(0.001, 0.999, size=len(names))
            ours = ivf_fk(a.ivf, robot_arg, tip, q)
            p, r, jac = pin_fk(pin, model, data, names, fid, q)
            worst["position"] = max(worst["position"], np.abs(np.array(ours["position"]) - p).max())
            worst["rotation"] = max(worst["rotation"], np.abs(np.array(ours["rotation"]) - r).max())
            worst["jacobian"] = max(worst["jacobian"], np.abs(np.array(ours["jacobian"]) - jac).max())
        w = max(worst.values())
        worst_all = max(worst_all, w)
        ok = w <= a.tol
        rows.append({"robot": label, "urdf": os.path.relpath(urdf, ROOT), "tip": frame_name,
                     "joints": len(names), "configs": a.configs,
                     "max_position_diff_m": worst["position"], "max_rotation_diff": worst["rotation"],
                     "max_jacobian_diff": worst["jacobian"], "ok": ok, "seed": a.seed,
                     "pinocchio": pin.__version__, "ivf": version, "command": " ".join(sys.argv)})
        print(f"{label:38s} tip {frame_name:16s} max |diff| pos {worst['position']:.1e} "
              f"rot {worst['rotation']:.1e} jac {worst['jacobian']:.1e}  {'ok' if ok else 'FAIL'}")
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(a.out), prefix=".urdf_validation.")
    with os.fdopen(fd, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, a.out)
    print(f"pinocchio {pin.__version__}; worst difference {worst_all:.1e} (tolerance {a.tol:g}); wrote {a.out}")
    return 0 if worst_all <= a.tol else 1


if __name__ == "__main__":
    sys.exit(main())

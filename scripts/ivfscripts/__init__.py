"""Helpers the workbench's scripts share, one per job: the repository root, qpbenchmark's
shifted geometric mean, the provenance of a result (commit, machine) and writing a file whole.

The scripts run as ``python scripts/NAME.py``, which puts ``scripts/`` on the import path, so
``import ivfscripts`` needs no path edits.
"""

import os
import subprocess
import tempfile

import numpy as np

#: The repository root.
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def shifted_geometric_mean(values, shift=10.0):
    """qpbenchmark's shifted geometric mean: exp(mean(log(v + shift))) - shift."""
    v = np.asarray(values, dtype=float)
    return float(np.exp(np.mean(np.log(v + shift))) - shift)


def machine():
    """The CPU model and core count, as the Rust side names a machine."""
    try:
        with open("/proc/cpuinfo") as f:
            model = next(l.split(":", 1)[1].strip() for l in f if l.startswith("model name"))
    except (OSError, StopIteration):
        model = "unknown CPU"
    return f"{model} ({os.cpu_count()} cores)"


def commit():
    """The repository's commit, with ``-dirty`` when tracked files changed; ``unknown`` without git."""
    try:
        c = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                               capture_output=True, text=True).stdout.strip()
        return c + ("-dirty" if dirty else "") if c else "unknown"
    except OSError:
        return "unknown"


def write_atomic(path, text):
    """Write ``text`` to ``path`` whole or not at all (a temporary file beside it, then a rename)."""
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=d, prefix=f".{os.path.basename(path)}.")
    try:
        with os.fdopen(fd, "w", newline="") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise

#!/usr/bin/env python3
"""The I-VF problem families as a qpbenchmark test set.

Every ``problems/ivf_*/npz/*.npz`` file (qpsolvers' ``Problem.save`` layout, written by ``ivf
export-problems``) is one problem, named ``FAMILY/STEM`` as in ``ivf bench-problems``, so Rust
and Python rows of one problem join. Run from the scripts' virtual environment:

    qpbenchmark problems/ivf_testset.py run --author NAME
    python problems/ivf_testset.py run --author NAME

Results go to ``--results-path`` or, when it is not given (qpbenchmark itself has no default),
to ``results/qpbenchmark/ivf_testset.csv``, with qpbenchmark's report beside it.

``IVF_TESTSET_FAMILIES`` (comma-separated folder names) and ``IVF_TESTSET_LIMIT`` (problems per
family) restrict the set, for quick checks.
"""

import glob
import os
import sys
from typing import Iterator

import qpbenchmark
import qpsolvers
from qpbenchmark.benchmark import main as _qpbenchmark_main

try:
    # Our solver (crates/python), as ivf_goldfarb_idnani, runs beside the others when its
    # wheel is installed.
    import ivf

    ivf.register_qpbenchmark()
except ImportError:
    pass

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_RESULTS = os.path.join(os.path.dirname(HERE), "results", "qpbenchmark", "ivf_testset.csv")


class IvfTestset(qpbenchmark.TestSet):
    """QPs of one control step of the I-VF pipeline (7 variables, 6 rows, joint bounds)."""

    @property
    def description(self) -> str:
        return (
            "QPs of the Intuitive Virtual Fixture's control step on a KUKA LBR Med 7 R800: "
            "7 joint velocities, 4 equality and 2 interval rows of the guidance-frame Jacobian, "
            "optional joint-velocity bounds; families of ivf export-problems (problems/README.md)."
        )

    @property
    def title(self) -> str:
        return "I-VF hand-guidance QPs"

    @property
    def sparse_only(self) -> bool:
        return False

    def define_tolerances(self, runtime: float = 1.0) -> None:
        """qpbenchmark's tolerances, with a 1 s time limit: these problems take microseconds."""
        super().define_tolerances(runtime=runtime)

    def families(self):
        dirs = sorted(d for d in glob.glob(os.path.join(HERE, "ivf_*")) if os.path.isdir(os.path.join(d, "npz")))
        only = os.environ.get("IVF_TESTSET_FAMILIES")
        if only:
            keep = {f.strip() for f in only.split(",") if f.strip()}
            unknown = keep - {os.path.basename(d) for d in dirs}
            if unknown:
                raise ValueError(f"IVF_TESTSET_FAMILIES: no such family {sorted(unknown)}; have {[os.path.basename(d) for d in dirs]}")
            dirs = [d for d in dirs if os.path.basename(d) in keep]
        return dirs

    def __iter__(self) -> Iterator[qpbenchmark.Problem]:
        limit = int(os.environ.get("IVF_TESTSET_LIMIT", "0")) or None
        for d in self.families():
            family = os.path.basename(d)
            for path in sorted(glob.glob(os.path.join(d, "npz", "*.npz")))[:limit]:
                p = qpsolvers.Problem.load(path)
                stem = os.path.splitext(os.path.basename(path))[0]
                yield qpbenchmark.Problem(p.P, p.q, p.G, p.h, p.A, p.b, p.lb, p.ub, name=f"{family}/{stem}")


class _DefaultPathResults(qpbenchmark.results.Results):
    """qpbenchmark's Results with our default path when --results-path is not given."""

    def __init__(self, file_path, test_set):
        if file_path is None and isinstance(test_set, IvfTestset):
            os.makedirs(os.path.dirname(DEFAULT_RESULTS), exist_ok=True)
            file_path = DEFAULT_RESULTS
        super().__init__(file_path, test_set)


# `qpbenchmark problems/ivf_testset.py run` imports this file before it builds its Results.
qpbenchmark.benchmark.Results = _DefaultPathResults

if __name__ == "__main__":
    sys.exit(_qpbenchmark_main(test_set_path=os.path.abspath(__file__)))

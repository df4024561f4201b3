"""The I-VF workbench from Python: its dense Goldfarb-Idnani QP solver with qpsolvers'
conventions, and the control step.

    import ivf
    x = ivf.solve_qp(P, q, G, h, A, b, lb, ub)          # qpsolvers' arguments, x or None
    solution = ivf.solve_problem(qpsolvers.Problem(...))  # a qpsolvers.Solution
    c = ivf.Controller(start=[0.5, 0, 0.5], target=[0.6, 0.2, 0.4, 0, 0, 1])
    c = ivf.Controller.from_experiment("exp2", scheme="ivf")  # its fixture, arm, settings
    qdot, diagnostics = c.step(q, force, torque)       # as `ivf step --json`
    pose, jacobian = ivf.fk(q)                         # 4 x 4, 6 x 7

On import, when qpsolvers is importable, the solver is registered with it as
``ivf_goldfarb_idnani`` (``qpsolvers.solve_qp(..., solver="ivf_goldfarb_idnani")``, and so
qpbenchmark's runner). Inputs are array-likes (NumPy arrays, lists, tuples; float64 or anything
NumPy turns into it: integers, non-contiguous views, (n, 1) columns); complex and sparse inputs
are refused. ``+inf`` in ``h`` or ``ub`` (``-inf`` in ``lb``) is no bound; ``-inf`` in ``h`` or
``ub``, ``+inf`` in ``lb`` or an infinite ``b`` is a bound nothing meets (``None``). No
non-finite ``x`` is ever returned. ``fk`` and ``Controller.step`` refuse ``q`` outside the
arm's joint limits unless ``allow_outside_limits=True`` (as ``ivf step``). The solver needs ``P`` positive
definite and is compiled for fixed sizes (``capacities()``); a smaller problem is padded exactly
into the smallest that holds it.
"""

import time

import numpy as np

from . import _ivf
from ._ivf import (Controller, GuidanceError, RobotError, SettingsError, StepError,
                   UnavailableError, fk)

__all__ = ["SOLVER_NAME", "Controller", "GuidanceError", "RobotError", "SettingsError",
           "StepError", "UnavailableError", "capacities", "fk", "register_qpbenchmark",
           "register_qpsolvers", "solve_problem", "solve_qp"]

#: The name under which qpsolvers knows the solver.
SOLVER_NAME = "ivf_goldfarb_idnani"


def capacities():
    """The compiled (variables, rows) capacities, smallest first."""
    return _ivf.capacities()


def _refuse_sparse(name, x):
    if hasattr(x, "tocsc") or hasattr(x, "toarray"):
        raise TypeError(f"{name} is a sparse matrix ({type(x).__name__}); "
                        f"{SOLVER_NAME} is a dense solver: pass a dense NumPy array ({name}.toarray())")


def _array(name, x, ndim):
    """``x`` as a float64 array of ``ndim`` dimensions (no copy when it is one already): a
    column or row vector is a vector, a vector is a one-row matrix. Shapes and values are
    checked by the solver, which names the argument."""
    if x is None:
        return None
    _refuse_sparse(name, x)
    if np.iscomplexobj(x):
        raise TypeError(f"{name} is complex; expected real numbers")
    a = np.asarray(x, dtype=np.float64)
    if ndim == 1 and a.ndim == 2 and 1 in a.shape:
        return a.reshape(-1)
    if ndim == 2 and a.ndim == 1:
        return a.reshape(1, -1)
    if a.ndim != ndim:
        raise ValueError(f"{name} has shape {a.shape}; expected {'a vector' if ndim == 1 else 'a matrix'}")
    return a


_KNOWN_SETTINGS = ("max_iter", "primal_tol")


def _solve(P, q, G, h, A, b, lb, ub, settings):
    unknown = set(settings) - set(_KNOWN_SETTINGS)
    if unknown:
        raise TypeError(f"unknown settings {sorted(unknown)}; {SOLVER_NAME} takes {sorted(_KNOWN_SETTINGS)}")
    if q is None:
        raise ValueError("q is missing; expected a vector of shape (n,)")
    status, x, y, z, iterations, solve_time = _ivf.solve_qp(
        _array("P", P, 2), _array("q", q, 1), _array("G", G, 2), _array("h", h, 1),
        _array("A", A, 2), _array("b", b, 1), _array("lb", lb, 1), _array("ub", ub, 1), **settings)
    return status, x, y, z, iterations, solve_time


def solve_qp(P, q, G=None, h=None, A=None, b=None, lb=None, ub=None, initvals=None,
             verbose=False, **settings):
    """Solve ``min 1/2 x'Px + q'x  s.t.  Gx <= h, Ax = b, lb <= x <= ub`` (qpsolvers'
    conventions); the primal solution, or ``None`` when the problem is infeasible or the solve
    failed. ``initvals`` is ignored (the solver starts cold); settings: ``max_iter`` (200),
    ``primal_tol`` (1e-12)."""
    status, x, *_ = _solve(P, q, G, h, A, b, lb, ub, settings)
    if verbose:
        print(f"{SOLVER_NAME}: {status}")
    x = np.array(x)
    return x if status == "solved" and np.all(np.isfinite(x)) else None


def solve_problem(problem, initvals=None, verbose=False, **settings):
    """Solve a ``qpsolvers.Problem``; a ``qpsolvers.Solution`` with ``x``, the multipliers
    ``y`` (equalities), ``z`` (inequalities) and ``z_box`` (bounds), ``found``, and in
    ``extras`` the status, iterations and the solver's own solve time (s)."""
    from qpsolvers import Solution

    start = time.perf_counter()
    P, q, G, h, A, b, lb, ub = problem.unpack()
    status, x, y, z, iterations, solve_time = _solve(P, q, G, h, A, b, lb, ub, settings)
    m_ineq = 0 if G is None else np.shape(np.atleast_2d(G))[0]
    solution = Solution(problem)
    solution.found = status == "solved"
    if solution.found:
        y = np.array(y)
        solution.x = np.array(x)
        solution.z = y[:m_ineq] if G is not None else np.empty((0,))
        solution.y = y[m_ineq:] if A is not None else np.empty((0,))
        solution.z_box = np.array(z) if (lb is not None or ub is not None) else np.empty((0,))
    solution.extras = {"status": status, "iterations": iterations, "solve_time": solve_time}
    solution.build_time = time.perf_counter() - start - solve_time
    solution.solve_time = solve_time
    if verbose:
        print(f"{SOLVER_NAME}: {status} in {iterations} iterations, {solve_time * 1e6:.2f} us")
    return solution


def register_qpsolvers():
    """Register the solver with qpsolvers as ``ivf_goldfarb_idnani`` (a dense solver); True
    when qpsolvers is importable."""
    try:
        import qpsolvers
        import qpsolvers.solvers as solvers
    except ImportError:
        return False
    solvers.solve_function[SOLVER_NAME] = solve_problem
    for names in (solvers.available_solvers, solvers.dense_solvers):
        if SOLVER_NAME not in names:
            names.append(SOLVER_NAME)
    if qpsolvers.available_solvers is not solvers.available_solvers and \
            SOLVER_NAME not in qpsolvers.available_solvers:
        qpsolvers.available_solvers.append(SOLVER_NAME)
    return True


def register_qpbenchmark():
    """Let qpbenchmark's runner use the solver (it runs only solvers whose settings it knows;
    ours takes none of its tolerance or time-limit settings, so it runs at its defaults in
    every settings group). True when qpbenchmark is importable."""
    try:
        from qpbenchmark.solver_settings import SolverSettings
    except ImportError:
        return False
    register_qpsolvers()
    SolverSettings.IMPLEMENTED_SOLVERS.add(SOLVER_NAME)
    return True


register_qpsolvers()

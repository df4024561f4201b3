"""The I-VF workbench from Python: its dense Goldfarb-Idnani QP solver with qpsolvers'
conventions, and the control step.

    import ivf
    x = ivf.solve_qp(P, q, G, h, A, b, lb, ub)          # qpsolvers' arguments, x or None
    solution = ivf.solve_problem(qpsolvers.Problem(...))  # a qpsolvers.Solution
    c = ivf.Controller(start=[0.5, 0, 0.5], target=[0.6, 0.2, 0.4, 0, 0, 1])
    qdot, diagnostics = c.step(q, force, torque)       # as `ivf step --json`
    pose, jacobian = ivf.fk(q)                         # 4 x 4, 6 x 7

On import, when qpsolvers is importable, the solver is registered with it as
``ivf_goldfarb_idnani`` (``qpsolvers.solve_qp(..., solver="ivf_goldfarb_idnani")``, and so
qpbenchmark's runner). Inputs are dense NumPy arrays (float64, or anything NumPy turns into it:
integers, non-contiguous views); sparse matrices are refused. The solver needs ``P`` positive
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


def _vector(name, v, n):
    if v is None:
        return None
    _refuse_sparse(name, v)
    a = np.asarray(v, dtype=np.float64)
    if a.ndim == 2 and 1 in a.shape:
        a = a.reshape(-1)
    if a.shape != (n,):
        raise ValueError(f"{name} has shape {np.shape(v)}; expected ({n},)")
    return np.ascontiguousarray(a)


def _matrix(name, m, cols):
    if m is None:
        return None
    _refuse_sparse(name, m)
    a = np.asarray(m, dtype=np.float64)
    if a.ndim == 1 and a.size == cols:
        a = a.reshape(1, cols)
    if a.ndim != 2 or a.shape[1] != cols:
        raise ValueError(f"{name} has shape {np.shape(m)}; expected (rows, {cols})")
    return np.ascontiguousarray(a)


def _refuse_sparse(name, x):
    if hasattr(x, "tocsc") or hasattr(x, "toarray"):
        raise TypeError(f"{name} is a sparse matrix ({type(x).__name__}); "
                        f"{SOLVER_NAME} is a dense solver: pass a dense NumPy array ({name}.toarray())")


def _finite(name, a, allow_inf=False):
    bad = np.isnan(a) if allow_inf else ~np.isfinite(a)
    if bad.any():
        i = tuple(int(k) for k in np.unravel_index(np.argmax(bad), a.shape))
        raise ValueError(f"{name}[{', '.join(map(str, i))}] = {a[i]}: expected a finite number"
                         + (" (or an infinite bound)" if allow_inf else ""))


def _rows(P, q, G, h, A, b, lb, ub):
    """qpsolvers' arguments checked and stacked into our rows form."""
    _refuse_sparse("P", P)
    P = np.asarray(P, dtype=np.float64)
    if P.ndim != 2 or P.shape[0] != P.shape[1]:
        raise ValueError(f"P has shape {P.shape}; expected a square matrix (n, n)")
    n = P.shape[0]
    q = _vector("q", q, n)
    if q is None:
        raise ValueError("q is missing; expected a vector of shape (n,)")
    G, A = _matrix("G", G, n), _matrix("A", A, n)
    if (G is None) != (h is None):
        raise ValueError("G and h go together: pass both or neither")
    if (A is None) != (b is None):
        raise ValueError("A and b go together: pass both or neither")
    h = _vector("h", h, G.shape[0]) if G is not None else None
    b = _vector("b", b, A.shape[0]) if A is not None else None
    lb, ub = _vector("lb", lb, n), _vector("ub", ub, n)
    for name, a in (("P", P), ("q", q), ("G", G), ("A", A), ("b", b)):
        if a is not None:
            _finite(name, a)
    for name, a in (("h", h), ("lb", lb), ("ub", ub)):
        if a is not None:
            _finite(name, a, allow_inf=True)
    blocks, lo, hi = [], [], []
    if G is not None:
        blocks.append(G)
        lo.append(np.full(G.shape[0], -np.inf))
        hi.append(h)
    if A is not None:
        blocks.append(A)
        lo.append(b)
        hi.append(b)
    rows = np.vstack(blocks) if blocks else np.zeros((0, n))
    l = np.concatenate(lo) if lo else np.zeros(0)
    u = np.concatenate(hi) if hi else np.zeros(0)
    lb = np.full(n, -np.inf) if lb is None else lb
    ub = np.full(n, np.inf) if ub is None else ub
    m_ineq = 0 if G is None else G.shape[0]
    return (np.ascontiguousarray(P), q, np.ascontiguousarray(rows), l, u, lb, ub), m_ineq


def _settings(settings):
    known = {"max_iter", "primal_tol"}
    unknown = set(settings) - known
    if unknown:
        raise TypeError(f"unknown settings {sorted(unknown)}; {SOLVER_NAME} takes {sorted(known)}")
    return settings


def _solve(P, q, G, h, A, b, lb, ub, settings):
    args, m_ineq = _rows(P, q, G, h, A, b, lb, ub)
    status, x, y, z, iterations, solve_time = _ivf.solve(*args, **_settings(settings))
    return status, np.array(x), np.array(y), np.array(z), iterations, solve_time, m_ineq


def solve_qp(P, q, G=None, h=None, A=None, b=None, lb=None, ub=None, initvals=None,
             verbose=False, **settings):
    """Solve ``min 1/2 x'Px + q'x  s.t.  Gx <= h, Ax = b, lb <= x <= ub`` (qpsolvers'
    conventions); the primal solution, or ``None`` when the problem is infeasible or the solve
    failed. ``initvals`` is ignored (the solver starts cold); settings: ``max_iter`` (200),
    ``primal_tol`` (1e-12)."""
    status, x, *_ = _solve(P, q, G, h, A, b, lb, ub, settings)
    if verbose:
        print(f"{SOLVER_NAME}: {status}")
    return x if status == "solved" else None


def solve_problem(problem, initvals=None, verbose=False, **settings):
    """Solve a ``qpsolvers.Problem``; a ``qpsolvers.Solution`` with ``x``, the multipliers
    ``y`` (equalities), ``z`` (inequalities) and ``z_box`` (bounds), ``found``, and in
    ``extras`` the status, iterations and the solver's own solve time (s)."""
    from qpsolvers import Solution

    start = time.perf_counter()
    P, q, G, h, A, b, lb, ub = problem.unpack()
    if hasattr(P, "toarray") or hasattr(G, "toarray") or hasattr(A, "toarray"):
        _refuse_sparse("P" if hasattr(P, "toarray") else ("G" if hasattr(G, "toarray") else "A"),
                       P if hasattr(P, "toarray") else (G if hasattr(G, "toarray") else A))
    status, x, y, z, iterations, solve_time, m_ineq = _solve(P, q, G, h, A, b, lb, ub, settings)
    solution = Solution(problem)
    solution.found = status == "solved"
    if solution.found:
        solution.x = x
        solution.z = y[:m_ineq] if G is not None else np.empty((0,))
        solution.y = y[m_ineq:] if A is not None else np.empty((0,))
        solution.z_box = z if (lb is not None or ub is not None) else np.empty((0,))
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

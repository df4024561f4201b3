"""The Python package's solver: agreement with the Rust solver on the committed problem set,
qpsolvers' registration, exact padding into the compiled capacities, qpbenchmark's runner on one
family, and bad inputs refused naming the argument."""

import csv
import glob
import json
import os
import subprocess
import sys

import numpy as np
import pytest
import qpsolvers

import ivf

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
NPZ = sorted(glob.glob(os.path.join(ROOT, "problems", "ivf_*", "npz", "*.npz")))


def reference(npz):
    """The Rust solver's answer stored beside the problem by `ivf export-problems`."""
    stem = os.path.splitext(os.path.basename(npz))[0]
    folder = os.path.dirname(os.path.dirname(npz))
    with open(os.path.join(folder, stem + ".json")) as f:
        return json.load(f)["solutions"]["goldfarb-idnani"]


def test_the_committed_set_is_there():
    assert len(NPZ) > 700, len(NPZ)


def test_agrees_with_the_rust_solver_on_the_committed_set():
    solved = infeasible = 0
    for path in NPZ:
        problem = qpsolvers.Problem.load(path)
        ref = reference(path)
        s = qpsolvers.solve_problem(problem, solver=ivf.SOLVER_NAME)
        if ref["status"] == "solved":
            assert s.found, (path, s.extras)
            x = np.array(ref["x"])
            err = np.max(np.abs(s.x - x) / (1.0 + np.abs(x)))
            assert err < 1e-9, (path, err)
            solved += 1
        else:
            assert not s.found and s.extras["status"] == ref["status"], (path, s.extras, ref["status"])
            infeasible += 1
    assert solved > 700 and infeasible > 0, (solved, infeasible)


def test_registered_with_qpsolvers_and_its_solution_has_the_multipliers():
    assert ivf.SOLVER_NAME in qpsolvers.available_solvers
    assert ivf.SOLVER_NAME in qpsolvers.dense_solvers
    # min 1/2 |x|^2 - x0  s.t.  x0 + x1 <= 0.5,  x1 = -0.25 + x2 ... written with every block.
    P, q = np.eye(3), np.array([-1.0, 0.0, 0.0])
    G, h = np.array([[1.0, 1.0, 0.0]]), np.array([0.5])
    A, b = np.array([[0.0, 1.0, -1.0]]), np.array([-0.25])
    lb, ub = np.full(3, -1.0), np.array([1.0, 1.0, 0.1])
    problem = qpsolvers.Problem(P, q, G, h, A, b, lb, ub)
    ours = qpsolvers.solve_problem(problem, solver=ivf.SOLVER_NAME)
    theirs = qpsolvers.solve_problem(problem, solver="quadprog")
    assert ours.found and np.allclose(ours.x, theirs.x, atol=1e-9), (ours.x, theirs.x)
    for name in ("y", "z", "z_box"):
        assert np.allclose(getattr(ours, name), getattr(theirs, name), atol=1e-9), name
    assert ours.extras["iterations"] > 0 and 0 < ours.extras["solve_time"] < 1e-2
    assert np.allclose(qpsolvers.solve_qp(P, q, G, h, A, b, lb, ub, solver=ivf.SOLVER_NAME), theirs.x)


@pytest.mark.parametrize("n,m_ineq,m_eq", [(3, 0, 0), (7, 6, 0), (12, 20, 3), (30, 0, 2), (20, 30, 8)])
def test_padding_into_a_capacity_is_exact(n, m_ineq, m_eq):
    rng = np.random.default_rng(n * 100 + m_ineq)
    M = rng.standard_normal((n, n))
    P = M @ M.T + n * np.eye(n)
    q = rng.standard_normal(n)
    # Feasible by construction: x0 inside the box meets the equalities and, with slack, the
    # inequalities.
    x0 = rng.uniform(-0.5, 0.5, n)
    G = rng.standard_normal((m_ineq, n)) if m_ineq else None
    h = G @ x0 + rng.random(m_ineq) if m_ineq else None
    A = rng.standard_normal((m_eq, n)) if m_eq else None
    b = A @ x0 if m_eq else None
    x = ivf.solve_qp(P, q, G, h, A, b, lb=-np.ones(n), ub=np.ones(n))
    ref = qpsolvers.solve_qp(P, q, G, h, A, b, lb=-np.ones(n), ub=np.ones(n), solver="quadprog")
    assert x is not None and ref is not None
    assert np.max(np.abs(x - ref)) < 1e-8, np.max(np.abs(x - ref))


def test_beyond_the_capacities_is_refused_with_them():
    n = 40
    with pytest.raises(ValueError, match=r"40 variables and 0 constraint rows.*32 x 32"):
        ivf.solve_qp(np.eye(n), np.zeros(n))


def test_an_infeasible_problem_gives_none():
    P, q = np.eye(2), np.zeros(2)
    G, h = np.array([[1.0, 0.0], [-1.0, 0.0]]), np.array([-1.0, -1.0])
    assert ivf.solve_qp(P, q, G, h) is None
    s = ivf.solve_problem(qpsolvers.Problem(P, q, G, h))
    assert not s.found and s.extras["status"] == "primal_infeasible" and s.x is None


def test_integer_and_non_contiguous_arrays_give_the_same_answer():
    P = np.array([[2, 0], [0, 2]])
    q = np.array([-2, -5])
    G = np.array([[1, 2], [-1, 0]])
    h = np.array([3, 0])
    x = ivf.solve_qp(P.astype(float), q.astype(float), G.astype(float), h.astype(float))
    assert np.allclose(ivf.solve_qp(P, q, G, h), x)
    wide = np.zeros((2, 4))
    wide[:, ::2] = P
    view = wide[:, ::2]
    assert not view.flags["C_CONTIGUOUS"]
    assert np.allclose(ivf.solve_qp(view, q, G.T.copy().T, h), x)


@pytest.mark.parametrize("kwargs,error,fragment", [
    ({"P": np.eye(3)}, ValueError, "q has shape (2,); expected (3,)"),
    ({"P": np.ones((2, 3))}, ValueError, "P has shape (2, 3); expected a square matrix"),
    ({"G": np.ones((1, 3))}, ValueError, "G has shape (1, 3); expected (rows, 2)"),
    ({"h": np.ones(2)}, ValueError, "h has shape (2,); expected (1,)"),
    ({"q": np.array([np.nan, 0.0])}, ValueError, "q[0] = nan: expected a finite number"),
    ({"P": np.array([[1.0, 0.0], [0.0, np.inf]])}, ValueError, "P[1, 1] = inf"),
    ({"h": np.array([np.nan])}, ValueError, "h[0] = nan"),
    ({"lb": np.ones(5)}, ValueError, "lb has shape (5,); expected (2,)"),
    ({"G": None}, ValueError, "G and h go together"),
    ({"max_iters": 3}, TypeError, "unknown settings ['max_iters']"),
    ({"primal_tol": -1.0}, ValueError, "primal_tol = -1"),
])
def test_bad_inputs_name_the_argument(kwargs, error, fragment):
    args = {"P": np.eye(2), "q": np.zeros(2), "G": np.ones((1, 2)), "h": np.ones(1)}
    args.update(kwargs)
    with pytest.raises(error) as e:
        ivf.solve_qp(**args)
    assert fragment in str(e.value), str(e.value)


def test_sparse_matrices_are_refused():
    sparse = pytest.importorskip("scipy.sparse")
    with pytest.raises(TypeError, match="P is a sparse matrix"):
        ivf.solve_qp(sparse.csc_matrix(np.eye(2)), np.zeros(2))
    with pytest.raises(TypeError, match="G is a sparse matrix"):
        ivf.solve_qp(np.eye(2), np.zeros(2), sparse.csc_matrix(np.ones((1, 2))), np.ones(1))


def test_qpbenchmark_runs_it_on_one_family(tmp_path):
    out = tmp_path / "r.csv"
    env = dict(os.environ, IVF_TESTSET_FAMILIES="ivf_near_target", IVF_TESTSET_LIMIT="4")
    r = subprocess.run(
        [sys.executable, os.path.join(ROOT, "problems", "ivf_testset.py"), "--results-path", str(out),
         "run", "--solver", ivf.SOLVER_NAME, "--author", "test"],
        capture_output=True, text=True, env=env, cwd=str(tmp_path), timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = [row for row in csv.DictReader(open(out)) if row["solver"] == ivf.SOLVER_NAME]
    assert len(rows) == 4 * 4, rows  # 4 problems x qpbenchmark's 4 settings groups
    assert all(row["found"] == "True" for row in rows), rows


def test_array_likes_are_arrays_and_complex_is_refused():
    P, q, G, h = np.eye(2), np.array([-1.0, 0.0]), np.array([[1.0, 1.0]]), np.array([0.5])
    x = ivf.solve_qp(P, q, G, h)
    assert np.allclose(ivf.solve_qp(P.tolist(), tuple(q), G.tolist(), h.tolist()), x)
    assert np.allclose(ivf.solve_qp(P, q.reshape(2, 1), G, h.reshape(1, 1)), x)
    with pytest.raises(TypeError, match="P is complex"):
        ivf.solve_qp(P + 1j * np.eye(2), q, G, h)
    with pytest.raises(TypeError, match="q is complex"):
        ivf.solve_qp(P, [1 + 2j, 0], G, h)


def test_infinite_bounds_mean_no_bound_or_no_solution():
    P, q = np.eye(2), np.array([-1.0, 0.0])
    free = ivf.solve_qp(P, q)
    # +inf in h or ub, -inf in lb: no bound.
    assert np.allclose(ivf.solve_qp(P, q, np.eye(2), [np.inf, np.inf]), free)
    assert np.allclose(ivf.solve_qp(P, q, lb=[-np.inf, -np.inf], ub=[np.inf, np.inf]), free)
    # -inf in h or ub, +inf in lb, an infinite b: nothing meets it.
    for kwargs in ({"G": np.eye(2)[:1], "h": [-np.inf]},
                   {"ub": [np.inf, -np.inf]},
                   {"lb": [np.inf, 0.0]},
                   {"A": np.eye(2)[:1], "b": [np.inf]},
                   {"A": np.eye(2)[:1], "b": [-np.inf]}):
        assert ivf.solve_qp(P, q, **kwargs) is None, kwargs
        s = ivf.solve_problem(qpsolvers.Problem(P, q, **{k: np.asarray(v, dtype=float) for k, v in kwargs.items()}))
        assert not s.found and s.extras["status"] == "primal_infeasible", kwargs


@pytest.mark.parametrize("seed", range(20))
def test_no_answer_is_ever_non_finite(seed):
    rng = np.random.default_rng(seed)
    n = 3
    m = rng.normal(size=(n, n)) * 10.0 ** rng.integers(-150, 150)
    P = m @ m.T + np.eye(n) * 10.0 ** rng.integers(-300, 300)
    q = rng.normal(size=n) * 10.0 ** rng.integers(-300, 300)
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(q))):
        pytest.skip("the draw itself overflowed")
    G = rng.normal(size=(2, n))
    h = rng.normal(size=2) * 10.0 ** rng.integers(-300, 300)
    x = ivf.solve_qp(P, q, G, h)
    assert x is None or np.all(np.isfinite(x))
    s = ivf.solve_problem(qpsolvers.Problem(P, q, G, h))
    assert not s.found or np.all(np.isfinite(s.x))

"""Hostile input (#14): every entry point that takes arrays or files, fed the bad-input families,
ends in a typed exception with a message naming the argument (and the row), fast, never a crash
(a PanicException derives from BaseException and would escape `pytest.raises(Exception)`).

Families and their classes (README, "poe_py: errors"):
- shapes (wrong last dimension, 3-D batches, 0-d, (0,) …): builtin ValueError; (0, n) batches
  are valid and give empty results;
- dtypes (complex, object, strings, structured, datetime, bytes, ragged lists, None): TypeError;
  bool/int/float16/32/longdouble, lists, non-contiguous, negative-stride, Fortran, unaligned,
  big-endian, read-only and np.matrix inputs are converted and give the float64 answer;
- values (NaN/±inf, masked entries, results that overflow float64): InvalidInputError naming the
  argument or the result and the row;
- batches above poe_py.MAX_BATCH_ROWS rows or poe_py.MAX_BATCH_BYTES of output:
  InvalidInputError naming the cap, before anything is allocated;
- files (directory, device, missing, empty, over 64 MiB): InvalidInputError; a FIFO is read;
  bytes paths and open file objects: TypeError;
- keywords: unknown ones TypeError (plan()/simulate() list the valid ones), wrong types
  TypeError, out-of-range values InvalidInputError (negative ints: OverflowError from PyO3).
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import pathlib
import threading
import time

import numpy as np
import pytest

import poe_py
from conftest import ASSETS

R = poe_py.Robot.sawyer()
N = R.dof
Q = np.linspace(-1.0, 1.0, N)
QD = np.linspace(0.5, -0.3, N)
QDD = np.linspace(-0.2, 0.4, N)
F6 = np.array([0.1, -0.2, 0.3, 1.0, -2.0, 3.0])
BATCH = np.random.default_rng(14).uniform(-2, 2, size=(9, N))
BENT = (0, -0.3, 0, 0.6, 0, -0.3, 0)
T0 = R.fk_space(Q)
IIE = poe_py.InvalidInputError

# ----------------------------------------------------------------------------- the entry points
# name → (call with one joint-space array x standing for every (n,) argument, reference x).
JOINT_CALLS = {
    "fk_space": lambda x: R.fk_space(x),
    "fk_body": lambda x: R.fk_body(x),
    "fk_all": lambda x: R.fk_all(x),
    "jacobian_space": lambda x: R.jacobian_space(x),
    "jacobian_body": lambda x: R.jacobian_body(x),
    "jacobian_dot_space": lambda x: R.jacobian_dot_space(x, x),
    "jacobian_dot_body": lambda x: R.jacobian_dot_body(x, x),
    "rnea": lambda x: R.rnea(x, x, x),
    "mass_matrix": lambda x: R.mass_matrix(x),
    "bias": lambda x: R.bias(x, x),
    "gravity_torques": lambda x: R.gravity_torques(x),
    "velocity_torques": lambda x: R.velocity_torques(x, x),
    "tip_torques": lambda x: R.tip_torques(x, F6),
    "forward_dynamics": lambda x: R.forward_dynamics(x, x, x),
}
JOINT_IDS = list(JOINT_CALLS)

# Lie helpers: name → (function, valid argument).
LIE = {
    "hat": (poe_py.hat, np.array([0.1, -0.2, 0.3])),
    "exp3": (poe_py.exp3, np.array([0.1, -0.2, 0.3])),
    "log3": (poe_py.log3, poe_py.exp3([0.1, -0.2, 0.3])),
    "vee": (poe_py.vee, poe_py.hat([0.1, -0.2, 0.3])),
    "rotation_angle": (poe_py.rotation_angle, poe_py.exp3([0.1, -0.2, 0.3])),
    "rotation_to_rpy": (poe_py.rotation_to_rpy, poe_py.exp3([0.1, -0.2, 0.3])),
    "project_to_so3": (poe_py.project_to_so3, poe_py.exp3([0.1, -0.2, 0.3]) * 1.01),
    "hat6": (poe_py.hat6, F6),
    "exp6": (poe_py.exp6, F6),
    "ad": (poe_py.ad, F6),
    "vee6": (poe_py.vee6, poe_py.hat6(F6)),
    "log6": (poe_py.log6, T0),
    "adjoint": (poe_py.adjoint, T0),
    "pose_inverse": (poe_py.pose_inverse, T0),
}
LIE_IDS = list(LIE)


def raises(cls, f, *words):
    """Calls f, asserts it raises exactly `cls` (or a subclass when cls is a poe class) and
    that the message contains every word."""
    with pytest.raises(BaseException) as e:
        f()
    err = e.value
    if cls in (ValueError, TypeError, OverflowError):
        assert type(err) is cls, f"{type(err).__name__}: {err}"
    else:
        assert isinstance(err, cls), f"{type(err).__name__}: {err}"
    msg = str(err)
    for w in words:
        assert w in msg, f"{w!r} not in {msg!r}"
    return err


def same(a, b):
    assert np.asarray(a).shape == np.asarray(b).shape
    assert np.array_equal(a, b), np.max(np.abs(np.asarray(a) - np.asarray(b)))


# ----------------------------------------------------------------------------- layouts (valid)

LAYOUTS = {
    "strided": lambda a: np.repeat(a, 2, axis=-1)[..., ::2],
    "negative_stride": lambda a: np.ascontiguousarray(a[..., ::-1])[..., ::-1],
    "transposed": lambda a: np.ascontiguousarray(a.T).T if a.ndim == 2 else a,
    "fortran": lambda a: np.asfortranarray(a),
    "unaligned": lambda a: np.frombuffer(b"\0" + a.tobytes(), dtype=np.float64, offset=1).reshape(a.shape),
    "big_endian": lambda a: a.astype(">f8"),
    "read_only": lambda a: _readonly(a),
    "broadcast": lambda a: np.broadcast_to(a[0], a.shape) if a.ndim == 2 else a,
    "list": lambda a: a.tolist(),
    "masked_unmasked": lambda a: np.ma.masked_array(a),
}


def _readonly(a):
    b = a.copy()
    b.setflags(write=False)
    return b


@pytest.mark.parametrize("layout", list(LAYOUTS))
@pytest.mark.parametrize("name", ["fk_space", "jacobian_body", "rnea", "mass_matrix", "forward_dynamics"])
def test_layouts_give_the_contiguous_answer(name, layout):
    """Non-contiguous, negative-stride, transposed, Fortran, unaligned, big-endian, read-only,
    zero-stride and list inputs are converted: the result equals the C-contiguous float64 call."""
    f = JOINT_CALLS[name]
    for a in (Q, BATCH):
        if layout == "broadcast" and a.ndim == 2:
            ref = f(np.ascontiguousarray(np.broadcast_to(a[0], a.shape)))
        else:
            ref = f(np.ascontiguousarray(a))
        x = LAYOUTS[layout](a)
        if layout == "unaligned":
            assert not x.flags.aligned
        same(f(x), ref)


def test_unaligned_batch_is_not_read_as_empty():
    """Regression: an unaligned float64 view used to be read as zero elements (a 'wrong size'
    error for a single call, a Rust slice panic for a batch)."""
    x = LAYOUTS["unaligned"](BATCH)
    same(R.rnea(x, x, x), R.rnea(BATCH, BATCH, BATCH))


# ----------------------------------------------------------------------------- shapes

SHAPES = {
    "zero_d": (np.array(0.5), "got shape ()"),
    "numpy_scalar": (np.float64(0.5), "got shape ()"),
    "python_float": (0.5, "got shape ()"),
    "empty_1d": (np.zeros(0), "got shape (0,)"),
    "last_dim_short": (np.zeros(N - 1), f"got shape ({N - 1},)"),
    "last_dim_long": (np.zeros((3, N + 1)), f"got shape (3, {N + 1})"),
    "three_d": (np.zeros((2, 3, N)), f"got shape (2, 3, {N})"),
    "empty_wrong": (np.zeros((0, N - 1)), f"got shape (0, {N - 1})"),
}


@pytest.mark.parametrize("shape", list(SHAPES))
@pytest.mark.parametrize("name", JOINT_IDS)
def test_wrong_shapes_are_value_errors(name, shape):
    x, words = SHAPES[shape]
    raises(ValueError, lambda: JOINT_CALLS[name](x), words, f"({N},) or (N, {N})")


@pytest.mark.parametrize("name", JOINT_IDS)
def test_empty_batch_gives_an_empty_result(name):
    """A (0, n) batch is a batch of no rows: an empty result with the row shape of one call."""
    one = JOINT_CALLS[name](Q)
    out = JOINT_CALLS[name](np.zeros((0, N)))
    assert out.shape == (0, *one.shape) and out.dtype == np.float64


@pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")
def test_matrix_is_read_as_its_2d_array():
    """np.matrix is always 2-D: a (1, n) matrix is a batch of one row."""
    same(R.fk_space(np.matrix(Q)), R.fk_space(Q[None, :]))
    same(R.fk_space(np.matrix(BATCH)), R.fk_space(BATCH))


def test_rnea_batch_broadcasting():
    same(R.rnea(BATCH, QD, QDD), np.array([R.rnea(b, QD, QDD) for b in BATCH]))
    raises(ValueError, lambda: R.rnea(BATCH, BATCH[:4], QDD), "qd: batch of 4 rows", "q's 9 rows")
    raises(ValueError, lambda: R.rnea(BATCH, QD, BATCH[:1]), "qdd: batch of 1 rows")
    same(R.rnea(Q, QD, QDD, f_tip=np.zeros((2, 6))), np.array([R.rnea(Q, QD, QDD)] * 2))  # f_tip's rows
    raises(ValueError, lambda: R.rnea(Q, QD, QDD, f_tip=np.zeros(5)), "f_tip", "(6,) or (N, 6)")
    raises(ValueError, lambda: R.rnea(BATCH, QD, QDD, f_tip=np.zeros((3, 6))), "f_tip: batch of 3 rows")


# ----------------------------------------------------------------------------- dtypes

BAD_DTYPES = {
    "complex": (np.ones(N, dtype=complex), "complex128"),
    "object_floats": (np.array([0.1] * N, dtype=object), "dtype object"),
    "object_none": (np.array([None] * N, dtype=object), "dtype object"),
    "object_str": (np.array(["a"] * N, dtype=object), "dtype object"),
    "unicode": (np.array(["1"] * N), "<U1"),
    "bytes_array": (np.array([b"1"] * N), "|S1"),
    "structured": (np.zeros(N, dtype=[("a", "f8")]), "[('a', '<f8')]"),
    "datetime": (np.zeros(N, dtype="datetime64[s]"), "datetime64"),
    "timedelta": (np.zeros(N, dtype="timedelta64[s]"), "timedelta64"),
    "void": (np.zeros(N, dtype="V8"), "V8"),
    "mixed_list_str": ([0.0, 1, "x"] + [0.0] * (N - 3), "<U"),
    "ragged": ([[0.0] * N, [0.0] * (N - 1)], "cannot be read as an array"),
    "none": (None, "dtype object"),
    "dict": ({}, "dtype object"),
    "bytes": (b"\0" * 8 * N, "|S"),
    "str": ("0" * N, "<U"),
}


@pytest.mark.parametrize("dtype", list(BAD_DTYPES))
@pytest.mark.parametrize("name", ["fk_space", "jacobian_space", "rnea", "mass_matrix"])
def test_bad_dtypes_are_type_errors(name, dtype):
    x, word = BAD_DTYPES[dtype]
    raises(TypeError, lambda: JOINT_CALLS[name](x), "q: expected an array of real numbers", word)


GOOD_DTYPES = {
    "float32": lambda a: a.astype(np.float32),
    "float16": lambda a: a.astype(np.float16),
    "longdouble": lambda a: a.astype(np.longdouble),
    "int64": lambda a: np.round(a).astype(np.int64),
    "uint8": lambda a: np.abs(np.round(a)).astype(np.uint8),
    "bool": lambda a: a > 0,
    "mixed_list": lambda a: [True, 1, np.float32(0.5)] + [float(v) for v in a[3:]],
    "memoryview": lambda a: memoryview(np.ascontiguousarray(a)),
}


@pytest.mark.parametrize("dtype", list(GOOD_DTYPES))
def test_real_dtypes_are_converted_to_float64(dtype):
    x = GOOD_DTYPES[dtype](Q)
    ref = np.asarray(x, dtype=np.float64)
    for name in ("fk_space", "rnea", "mass_matrix"):
        out = JOINT_CALLS[name](x)
        assert out.dtype == np.float64
        same(out, JOINT_CALLS[name](ref))


def test_memoryview_of_raw_bytes_has_its_byte_shape():
    raises(ValueError, lambda: R.fk_space(memoryview(b"\0" * 8 * N)), f"got shape ({8 * N},)")


def test_argument_is_named_in_a_note():
    """PyO3 names the argument it failed to convert in the exception's notes."""
    e = raises(TypeError, lambda: R.rnea(Q, Q, Q, friction="x"), "real number")
    assert "while processing 'friction'" in getattr(e, "__notes__", [])


# ----------------------------------------------------------------------------- values

@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("name", JOINT_IDS)
def test_non_finite_inputs_name_the_row(name, bad):
    f = JOINT_CALLS[name]
    x = Q.copy()
    x[2] = bad
    raises(IIE, lambda: f(x), "not a finite number")
    b = BATCH.copy()
    b[6, 4] = bad
    raises(IIE, lambda: f(b), "row 6", "not a finite number")


def test_masked_entries_are_refused():
    m = np.ma.masked_array(Q, mask=[0, 0, 1] + [0] * (N - 3))
    raises(IIE, lambda: R.fk_space(m), "q: entry 2", "masked")
    raises(IIE, lambda: R.rnea(Q, Q, m), "qdd: entry 2", "masked")


HUGE = {
    # name → (call, words): finite inputs whose results overflow float64.
    "fk_body": (lambda: R.fk_body(np.full(N, 1e308)), "T_sb"),
    "jacobian_dot_space": (lambda: R.jacobian_dot_space(Q, np.full(N, 1e308)), "dJ_s/dt"),
    "jacobian_dot_body": (lambda: R.jacobian_dot_body(Q, np.full(N, 1e308)), "dJ_b/dt"),
    "rnea_qd": (lambda: R.rnea(Q, np.full(N, 1e308), Q), "tau"),
    "rnea_qdd": (lambda: R.rnea(Q, Q, np.full(N, 1e308)), "tau"),
    "rnea_f_tip": (lambda: R.rnea(Q, Q, Q, f_tip=np.full(6, 1e308)), "tau"),
    "bias": (lambda: R.bias(Q, np.full(N, 1e308)), "bias torques"),
    "gravity_torques": (lambda: R.gravity_torques(Q, [0, 0, 1e308]), "gravity torques"),
    "velocity_torques": (lambda: R.velocity_torques(Q, np.full(N, 1e308)), "velocity torques"),
    "tip_torques": (lambda: R.tip_torques(Q, np.full(6, 1e308)), "tip torques"),
    "forward_dynamics": (lambda: R.forward_dynamics(Q, Q, np.full(N, 1e308)), "qdd"),
    "rk4_qd": (lambda: R.rk4_step(Q, np.full(N, 1e200), Q, 0.01), "rk4_step", "overflow"),
    "rk4_dt": (lambda: R.rk4_step(Q, Q, Q, 1e308), "rk4_step", "overflow"),
    "exp3": (lambda: poe_py.exp3(np.full(3, 1e308)), "exp3(omega)"),
    "exp6": (lambda: poe_py.exp6(np.full(6, 1e308)), "exp6(S, theta)"),
    "exp6_theta": (lambda: poe_py.exp6([0, 0, 1, 1, 0, 0], 1e308), "exp6(S, theta)"),
    "log6": (lambda: poe_py.log6(np.array([[0, -1, 0, 1e308], [1, 0, 0, -1e308], [0, 0, 1, 0], [0, 0, 0, 1.0]])), "log6(T)"),
    "project_to_so3": (lambda: poe_py.project_to_so3(np.full((3, 3), 1e308)), "project_to_so3(m)"),
    "joint_line": (lambda: poe_py.joint_line(np.full(3, -1e308), np.full(3, 1e308), 0.5, 1.0), "row 0", "q"),
    "cartesian_trajectory": (
        lambda: poe_py.cartesian_trajectory(np.eye(4), np.array([[1, 0, 0, 1e308], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]), [0.5], 1.0),
        "twist",
    ),
}


@pytest.mark.parametrize("case", list(HUGE))
def test_overflowing_results_are_errors_not_nan(case):
    f, *words = HUGE[case]
    raises(IIE, f, "not finite", *words)


def test_overflow_in_a_batch_names_the_row():
    qd = np.tile(QD, (5, 1))
    qd[3] = 1e308
    raises(IIE, lambda: R.rnea(np.tile(Q, (5, 1)), qd, QDD), "row 3", "tau", "not finite")


def test_huge_but_representable_values_are_computed():
    """sin/cos of 1e308 are finite, so is fk_space; subnormals are just small numbers."""
    assert np.all(np.isfinite(R.fk_space(np.full(N, 1e308))))
    tiny = dict(rtol=0, atol=1e-300)  # sin(5e-324) = 5e-324: subnormal entries, not zeros
    np.testing.assert_allclose(R.fk_space(np.full(N, 5e-324)), R.fk_space(np.zeros(N)), **tiny)
    np.testing.assert_allclose(R.rnea(Q, np.full(N, 5e-324), Q), R.rnea(Q, np.zeros(N), Q), **tiny)
    np.testing.assert_allclose(poe_py.exp3(np.full(3, 5e-324)), np.eye(3), **tiny)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
@pytest.mark.parametrize("name", LIE_IDS)
def test_lie_helpers_refuse_non_finite_and_wrong_types(name, bad):
    f, good = LIE[name]
    f(good)
    x = np.array(good, dtype=float)
    x.flat[1] = bad
    raises(IIE, lambda: f(x), "not a finite number")
    raises(TypeError, lambda: f(np.asarray(good, dtype=complex)), "complex128")
    raises(ValueError, lambda: f(np.zeros((2, *np.shape(good)))), "expected an array of shape")
    same(np.asarray(f(np.asfortranarray(good))), np.asarray(f(np.ascontiguousarray(good))))


def test_rpy_refuses_non_finite_angles():
    raises(IIE, lambda: poe_py.rpy_to_rotation(np.nan, 0, 0), "roll", "not a finite number")
    raises(IIE, lambda: poe_py.rpy_to_rotation(0, 0, -np.inf), "yaw", "not a finite number")


def test_zero_d_time_stays_a_scalar():
    """Regression: a 0-d float32 t used to become shape (1,) (ascontiguousarray makes 0-d
    arrays 1-d), so time_scaling returned arrays instead of floats."""
    out = poe_py.time_scaling(np.array(0.5, dtype=np.float32), 1.0)
    assert all(isinstance(v, float) for v in out)


# ----------------------------------------------------------------------------- huge batches


def test_a_batch_above_the_row_cap_is_refused_before_allocating():
    """(10⁷, n) as a zero-stride view costs no memory; it must be refused on its shape, before
    being copied to a contiguous array (which would take 560 MB) or computed (1.3 GB)."""
    assert poe_py.MAX_BATCH_ROWS == 1 << 22 and poe_py.MAX_BATCH_BYTES == 1 << 30
    big = np.broadcast_to(Q, (10**7, N))
    t = time.perf_counter()
    for f in (R.fk_space, R.mass_matrix, lambda x: R.rnea(x, Q, Q), lambda x: R.rnea(Q, x, Q)):
        raises(IIE, lambda: f(big), "10000000 rows", "MAX_BATCH_ROWS")
    poses = np.broadcast_to(np.eye(4), (10**7, 4, 4))
    raises(IIE, lambda: R.ik_batch(poses), "targets", "MAX_BATCH_ROWS")
    raises(IIE, lambda: poe_py.time_scaling(np.broadcast_to(0.5, (10**7,)), 1.0), "t:", "MAX_BATCH_ROWS")
    assert time.perf_counter() - t < 2.0


def test_a_batch_above_the_output_cap_is_refused_before_computing():
    """16 joints: a mass matrix is 2 KiB, so 600 000 rows would return 1.14 GiB > 1 GiB."""
    rows = 600_000
    assert rows <= poe_py.MAX_BATCH_ROWS and rows * 16 * 16 * 8 > poe_py.MAX_BATCH_BYTES
    S = np.tile([0.0, 0.0, 1.0, 0.0, 0.0, 0.0], (16, 1))
    r16 = poe_py.Robot.from_screws(S, np.eye(4))
    q = np.zeros((rows, 16))
    raises(IIE, lambda: r16.mass_matrix(q), "600000 rows", "(16, 16)", "MAX_BATCH_BYTES")
    qq = np.zeros((1_500_000, 16))  # dJ/dt is (6, 16) per row: 1.07 GiB at 1.5 M rows
    raises(IIE, lambda: r16.jacobian_dot_space(qq, qq), "1500000 rows", "MAX_BATCH_BYTES")
    assert r16.fk_space(q).shape == (rows, 4, 4)  # 300 MB of poses: within the cap


def test_a_batch_of_1e5_rows_just_works():
    q = np.random.default_rng(3).uniform(-2, 2, size=(100_000, N))
    out = R.rnea(q, q, q)
    assert out.shape == (100_000, N) and np.all(np.isfinite(out))
    same(out[77_777], R.rnea(q[77_777], q[77_777], q[77_777]))
    assert R.fk_space(q).shape == (100_000, 4, 4)


# ----------------------------------------------------------------------------- threads


def test_eight_threads_on_shared_robots_equal_serial():
    q = BATCH
    T = R.fk_space(q[:4])
    serial = {
        "fk": R.fk_space(q),
        "jac": R.jacobian_space(q),
        "rnea": R.rnea(q, q, q),
        "single": [R.rnea(x, x, x) for x in q],
        "ik": [R.ik(t, raise_on_failure=False).joints for t in T],
        "plan": poe_py.plan(R, to=(0.8, 0.25, 0.5), start_joints=BENT, duration=0.5, dt=0.05).q,
    }

    def work(k):
        kind = list(serial)[k % len(serial)]
        for _ in range(3):
            if kind == "fk":
                got = R.fk_space(q)
            elif kind == "jac":
                got = R.jacobian_space(q)
            elif kind == "rnea":
                got = R.rnea(q, q, q)
            elif kind == "single":
                got = [R.rnea(x, x, x) for x in q]
            elif kind == "ik":
                got = [R.ik(t, raise_on_failure=False).joints for t in T]
            else:
                got = poe_py.plan(R, to=(0.8, 0.25, 0.5), start_joints=BENT, duration=0.5, dt=0.05).q
            assert np.array_equal(np.asarray(got), np.asarray(serial[kind])), kind
        return kind

    with cf.ThreadPoolExecutor(max_workers=8) as ex:
        done = list(ex.map(work, range(24), timeout=60))
    assert sorted(set(done)) == sorted(serial)


def test_threads_where_some_calls_raise():
    """Half the calls raise (NaN rows, wrong shapes, bad dtypes, IK out of reach); the other half
    still give the serial answers, and every exception is the documented class."""
    nan_batch = BATCH.copy()
    nan_batch[5, 1] = np.nan
    far = T0.copy()
    far[0, 3] += 5.0
    bad = [
        (lambda: R.fk_space(nan_batch), IIE, "row 5"),
        (lambda: R.rnea(BATCH, BATCH[:3], BATCH), ValueError, "rows"),
        (lambda: R.mass_matrix(np.ones(N, dtype=complex)), TypeError, "complex"),
        (lambda: R.ik(far, restarts=1), poe_py.NotConvergedError, "did not converge"),
        (lambda: R.rnea(Q, np.full(N, 1e308), Q), IIE, "tau"),
        (lambda: poe_py.plan(R, to=(0.6, 0.3)), ValueError, "to:"),
    ]
    ref = R.jacobian_body(BATCH)

    def work(k):
        if k % 2:
            f, cls, word = bad[(k // 2) % len(bad)]
            try:
                f()
            except cls as e:
                assert word in str(e)
                return "raised"
            return "no error"
        return "ok" if np.array_equal(R.jacobian_body(BATCH), ref) else "wrong"

    with cf.ThreadPoolExecutor(max_workers=8) as ex:
        out = list(ex.map(work, range(48), timeout=60))
    assert out.count("raised") == 24 and out.count("ok") == 24


# ----------------------------------------------------------------------------- files

URDF = (ASSETS / "sawyer.urdf").read_text()
SCENE = '[[obstacle]]\nshape = "sphere"\ncenter = [0.5, 0.0, 0.35]\nradius = 0.1\n'
PATH_TOML = (ASSETS / "paths" / "bezier_demo.toml").read_text()

# entry point → (call with a path, valid file contents, the word its "cannot read" names).
FILE_CALLS = {
    "from_urdf": (lambda p: poe_py.Robot.from_urdf(p), URDF),
    "plan_path": (lambda p: poe_py.plan(R, path=p), PATH_TOML),
    "plan_obstacles": (
        lambda p: poe_py.plan(R, method="si-poe", path=ASSETS / "scenarios" / "thesis_path.toml", obstacles=p),
        SCENE,
    ),
    "simulate_path": (lambda p: poe_py.simulate(R, "ctc", path=p), PATH_TOML),
}
FILE_IDS = list(FILE_CALLS)


@pytest.mark.parametrize("kind", ["str", "pathlib"])
def test_urdf_path_types(tmp_path, kind):
    p = tmp_path / "r.urdf"
    p.write_text(URDF)
    r = poe_py.Robot.from_urdf(str(p) if kind == "str" else p)
    same(r.fk_space(Q), poe_py.Robot.from_urdf(ASSETS / "sawyer.urdf").fk_space(Q))


@pytest.mark.parametrize("name", FILE_IDS)
def test_bytes_and_file_objects_are_type_errors(tmp_path, name):
    f, text = FILE_CALLS[name]
    p = tmp_path / "f"
    p.write_text(text)
    raises(TypeError, lambda: f(os.fsencode(p)), "'bytes' object is not an instance of 'str'")
    with open(p) as fh:
        raises(TypeError, lambda: f(fh), "expected str, bytes or os.PathLike object")
    raises(TypeError, lambda: f(3), "expected str, bytes or os.PathLike object")


@pytest.mark.parametrize("name", FILE_IDS)
def test_missing_empty_and_directory_files(tmp_path, name):
    f, _ = FILE_CALLS[name]
    raises(IIE, lambda: f(tmp_path / "missing"), "No such file")
    raises(IIE, lambda: f(tmp_path), "is a directory, not a file")
    empty = tmp_path / "empty"
    empty.write_text("")
    if name == "plan_obstacles":
        assert f(empty).clearance is None  # an empty scene: no obstacles (as `poe plan --obstacles`)
    else:
        raises(IIE, lambda: f(empty))


@pytest.mark.parametrize("name", FILE_IDS)
def test_a_file_over_the_text_cap_is_refused_unread(tmp_path, name):
    """poe_io::input::MAX_TEXT_BYTES is 64 MiB; a sparse 100 MiB file costs no disk and must be
    refused on its size, before it is read."""
    f, _ = FILE_CALLS[name]
    p = tmp_path / "huge"
    with open(p, "wb") as fh:
        fh.truncate(100 << 20)
    t = time.perf_counter()
    raises(IIE, lambda: f(p), "104857600 bytes", "more than the limit of 67108864 bytes")
    assert time.perf_counter() - t < 1.0


@pytest.mark.skipif(os.geteuid() != 0, reason="os.mknod of a character device needs root")
@pytest.mark.parametrize("name", FILE_IDS)
def test_a_device_is_refused(tmp_path, name):
    f, _ = FILE_CALLS[name]
    dev = tmp_path / "null"
    os.mknod(dev, 0o600 | __import__("stat").S_IFCHR, os.makedev(1, 3))  # a /dev/null of our own
    raises(IIE, lambda: f(dev), "is a device or socket, not a file")


@pytest.mark.parametrize("name", ["from_urdf", "plan_obstacles"])
def test_a_fifo_is_read(tmp_path, name):
    """A FIFO (`--urdf <(xacro …)`) is read to its end, fed by a writer thread."""
    f, text = FILE_CALLS[name]
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)

    def writer():
        with open(fifo, "w") as w:
            w.write(text)

    t = threading.Thread(target=writer, daemon=True)
    t.start()
    out = f(fifo)
    t.join(5)
    assert not t.is_alive()
    if name == "from_urdf":
        same(out.fk_space(Q), poe_py.Robot.from_urdf(ASSETS / "sawyer.urdf").fk_space(Q))
    else:
        assert out.has_obstacles


def test_output_files_name_the_path(tmp_path):
    p = poe_py.plan(R, to=(0.8, 0.25, 0.5), start_joints=BENT, duration=2.0, dt=0.1)
    for write in (p.to_csv, p.to_mcap):
        with pytest.raises(OSError) as e:
            write(tmp_path)
        assert str(tmp_path) in str(e.value)
        with pytest.raises(OSError) as e:
            write(tmp_path / "no" / "dir.csv")
        assert "dir.csv" in str(e.value) and "No such file" in str(e.value)
        raises(TypeError, lambda: write(3), "expected str, bytes or os.PathLike object")


# ----------------------------------------------------------------------------- keywords


@pytest.mark.parametrize(
    "kw, words",
    [
        ({"not_an_option": 1}, ["'not_an_option'", "valid keywords: robot, method, path, to"]),
        ({"durration": 1.0}, ["did you mean 'duration'?", "valid keywords"]),
        ({"particles": 10}, ["is an option of SiPoeOptions", "options=SiPoeOptions(particles=...)"]),
        ({"max_joint_step": 0.1}, ["is an option of NrOptions"]),
    ],
)
def test_plan_unknown_keyword_lists_the_valid_ones(kw, words):
    e = raises(TypeError, lambda: poe_py.plan(R, to=(0.8, 0.25, 0.5), **kw), "plan() got an unexpected keyword argument", *words)
    import inspect

    listed = str(e).split("valid keywords: ")[1].split(", ")
    params = [p for p, v in inspect.signature(poe_py.plan).parameters.items() if v.kind is not v.VAR_KEYWORD]
    assert listed == params


def test_simulate_unknown_keyword_lists_the_valid_ones():
    import inspect

    e = raises(TypeError, lambda: poe_py.simulate(R, "none", substep=3), "simulate()", "did you mean 'substeps'?")
    listed = str(e).split("valid keywords: ")[1].split(", ")
    assert listed == [p for p, v in inspect.signature(poe_py.simulate).parameters.items() if v.kind is not v.VAR_KEYWORD]


KEYWORD_MISUSE = {
    "ik_unknown": (lambda: R.ik(T0, epsv=1e-3), TypeError, ["unexpected keyword argument 'epsv'"]),
    "ik_eps_str": (lambda: R.ik(T0, eps_v="small"), TypeError, ["real number"]),
    "ik_eps_negative": (lambda: R.ik(T0, eps_v=-1.0), IIE, ["eps_v"]),
    "ik_eps_nan": (lambda: R.ik(T0, eps_v=np.nan), IIE, ["eps_v", "NaN"]),
    "ik_max_iterations_zero": (lambda: R.ik(T0, max_iterations=0), IIE, ["max_iterations must be at least 1"]),
    "ik_max_iterations_negative": (lambda: R.ik(T0, max_iterations=-1), OverflowError, ["negative"]),
    "ik_restarts_float": (lambda: R.ik(T0, restarts=1.5), TypeError, ["integer"]),
    "ik_frame": (lambda: R.ik(T0, frame="world"), ValueError, ["frame: expected 'space' or 'body'"]),
    "ik_task": (lambda: R.ik(T0, task="fast"), ValueError, ["task: expected"]),
    "ik_nullspace_str": (lambda: R.ik(T0, nullspace="middle"), ValueError, ["nullspace"]),
    "ik_nullspace_shape": (lambda: R.ik(T0, nullspace=np.zeros(3)), ValueError, ["nullspace"]),
    "ik_target_shape": (lambda: R.ik(np.eye(3)), ValueError, ["target", "(4, 4)"]),
    "ik_target_not_se3": (lambda: R.ik(2 * np.eye(4)), IIE, ["target", "SE(3)"]),
    "ik_batch_seed_rows": (lambda: R.ik_batch(np.stack([T0] * 3), seeds=np.zeros((2, N))), ValueError, ["seeds: 2 rows for 3 targets"]),
    "ik_batch_target_row": (lambda: R.ik_batch(np.stack([T0, 2 * np.eye(4)])), IIE, ["targets[1]"]),
    "plan_seed_negative": (lambda: poe_py.plan(R, to=(0.8, 0.25, 0.5), seed=-1), OverflowError, ["negative"]),
    "plan_seed_str": (lambda: poe_py.plan(R, to=(0.8, 0.25, 0.5), seed="x"), TypeError, ["integer"]),
    "plan_dt_zero": (lambda: poe_py.plan(R, to=(0.8, 0.25, 0.5), dt=0.0), IIE, ["dt must be positive"]),
    "plan_dt_tiny": (lambda: poe_py.plan(R, to=(0.8, 0.25, 0.5), dt=1e-9), IIE, ["samples", "limit"]),
    "plan_duration_nan": (lambda: poe_py.plan(R, to=(0.8, 0.25, 0.5), duration=np.nan), IIE, ["duration must be finite"]),
    "plan_to_nan": (lambda: poe_py.plan(R, to=(0.8, np.nan, 0.5)), IIE, ["to[1]"]),
    "plan_to_str": (lambda: poe_py.plan(R, to="abc"), TypeError, ["Vec"]),
    "plan_to_len": (lambda: poe_py.plan(R, to=(0.8, 0.25)), ValueError, ["got 2 values"]),
    "plan_start_shape": (lambda: poe_py.plan(R, to=(0.8, 0.25, 0.5), start_joints=np.zeros(3)), ValueError, ["start_joints"]),
    "plan_start_nan": (lambda: poe_py.plan(R, to=(0.8, 0.25, 0.5), start_joints=[np.nan] * N), IIE, ["not a finite number"]),
    "plan_start_dtype": (lambda: poe_py.plan(R, to=(0.8, 0.25, 0.5), start_joints=["a"] * N), TypeError, ["start_joints"]),
    "plan_gravity_shape": (lambda: poe_py.plan(R, to=(0.8, 0.25, 0.5), gravity=[0, 0]), ValueError, ["gravity"]),
    "plan_gravity_inf": (lambda: poe_py.plan(R, to=(0.8, 0.25, 0.5), gravity=[0, 0, np.inf]), IIE, ["gravity"]),
    "plan_friction_negative": (lambda: poe_py.plan(R, to=(0.8, 0.25, 0.5), friction=-1.0), IIE, ["friction"]),
    "plan_bezier_order_huge": (
        lambda: poe_py.plan(R, to=(0.8, 0.25, 0.5), start_joints=BENT, duration=1.0, dt=0.1, derivatives="bezier", bezier_order=10**6),
        IIE,
        ["bezier_order 1000000"],
    ),
    "plan_method": (lambda: poe_py.plan(R, to=(0.8, 0.25, 0.5), method="astar"), ValueError, ["astar"]),
    "plan_options_class": (lambda: poe_py.plan(R, to=(0.8, 0.25, 0.5), options=poe_py.SiPoeOptions()), TypeError, ["NrOptions"]),
    "plan_options_dict": (lambda: poe_py.plan(R, to=(0.8, 0.25, 0.5), options={"max_joint_step": 0.1}), TypeError, ["NrOptions", "dict"]),
    "options_unknown": (lambda: poe_py.NrOptions(max_joint_stp=0.1), TypeError, ["max_joint_stp", "max_joint_step"]),
    "options_value_type": (lambda: poe_py.NrOptions(max_joint_step="big"), IIE, ["max_joint_step"]),
    "options_value_zero": (
        lambda: poe_py.plan(R, method="si-poe", to=(0.8, 0.2, 0.4), options=poe_py.SiPoeOptions(particles=0)),
        IIE,
        ["particles must be at least 1"],
    ),
    "options_value_negative": (lambda: poe_py.SiPoeOptions(particles=-5), IIE, ["particles"]),
    "sim_substeps_zero": (lambda: poe_py.simulate(R, "none", duration=0.1, dt=0.01, substeps=0), IIE, ["substeps: must be in 1..=1000"]),
    "sim_substeps_huge": (lambda: poe_py.simulate(R, "none", duration=0.1, dt=0.01, substeps=10**12), IIE, ["substeps"]),
    "sim_substeps_negative": (lambda: poe_py.simulate(R, "none", duration=0.1, dt=0.01, substeps=-1), OverflowError, ["negative"]),
    "sim_uncertainty_nan": (lambda: poe_py.simulate(R, "ctc", to=(0.8, 0.25, 0.5), uncertainty=np.nan), IIE, ["uncertainty"]),
    "sim_friction_nan": (lambda: poe_py.simulate(R, "none", duration=0.1, dt=0.01, friction=np.nan), IIE, ["friction"]),
    "sim_control_period_nan": (lambda: poe_py.simulate(R, "ctc", to=(0.8, 0.25, 0.5), duration=0.5, control_period=np.nan), IIE, ["control_period: must be 0 or a positive period"]),
    "sim_control_period_negative": (lambda: poe_py.simulate(R, "ctc", to=(0.8, 0.25, 0.5), duration=0.5, control_period=-1e-3), IIE, ["control_period"]),
    "sim_controller": (lambda: poe_py.simulate(R, "pid", to=(0.8, 0.25, 0.5)), ValueError, ["controller: expected 'ctc' or 'none'"]),
    "sim_uncertainty_model": (
        lambda: poe_py.simulate(R, "ctc", to=(0.8, 0.25, 0.5), uncertainty=0.02, uncertainty_model="mr"),
        ValueError,
        ["uncertainty_model: expected 'per-link' or 'chained'"],
    ),
    "sim_chained_without_uncertainty": (
        lambda: poe_py.simulate(R, "ctc", to=(0.8, 0.25, 0.5), uncertainty_model="chained"),
        IIE,
        ["uncertainty_model", "without uncertainty"],
    ),
    "sim_integral_start": (lambda: poe_py.simulate(R, "ctc", to=(0.8, 0.25, 0.5), integral_start="warm"), ValueError, ["integral_start: expected 'settled' or 'zero'"]),
    "sim_integral_start_none": (
        lambda: poe_py.simulate(R, "none", duration=0.1, dt=0.01, integral_start="zero"),
        IIE,
        ["integral_start", "ctc only"],
    ),
    "sample_times_zero": (lambda: poe_py.sample_times(1.0, 0.0), IIE, ["dt must be positive"]),
    "sample_times_many": (lambda: poe_py.sample_times(1e3, 1e-6), IIE, ["more than the limit of 1000000"]),
    "time_scaling_kind": (lambda: poe_py.time_scaling(0.5, 1.0, "septic"), ValueError, ["scaling: expected"]),
    "time_scaling_duration": (lambda: poe_py.time_scaling(0.5, 0.0), IIE, ["duration must be positive"]),
    "rk4_dt_nan": (lambda: R.rk4_step(Q, Q, Q, np.nan), IIE, ["time step"]),
    "friction_nan": (lambda: R.rnea(Q, Q, Q, friction=np.nan), IIE, ["friction"]),
    "gravity_shape": (lambda: R.rnea(Q, Q, Q, gravity=[0, 0]), ValueError, ["gravity", "(3,)"]),
    "within_limits_shape": (lambda: R.within_limits(np.zeros(3)), ValueError, ["(7,)"]),
    "from_screws_dtype": (lambda: poe_py.Robot.from_screws(np.ones((1, 6), dtype=complex), np.eye(4)), TypeError, ["S:", "complex"]),
    "from_screws_shape": (lambda: poe_py.Robot.from_screws(np.zeros((2, 5)), np.eye(4)), ValueError, ["S:", "(n, 6)"]),
    "from_screws_nan": (lambda: poe_py.Robot.from_screws([[0, 0, 1, 0, 0, np.nan]], np.eye(4)), IIE, ["S:", "not a finite number"]),
    "from_screws_empty": (lambda: poe_py.Robot.from_screws(np.zeros((0, 6)), np.eye(4)), poe_py.InvalidModelError, ["1 to"]),
    "from_screws_names": (lambda: poe_py.Robot.from_screws([[0, 0, 1, 0, 0, 0]], np.eye(4), joint_names=["a", "b"]), ValueError, ["joint_names"]),
    "from_screws_limits": (lambda: poe_py.Robot.from_screws([[0, 0, 1, 0, 0, 0]], np.eye(4), joint_limits=np.zeros((1, 3))), ValueError, ["joint_limits"]),
    "from_screws_M_masked": (
        lambda: poe_py.Robot.from_screws([[0, 0, 1, 0, 0, 0]], np.ma.masked_array(np.eye(4), mask=np.eye(4) > 0.5)),
        IIE,
        ["M: entry 0", "masked"],
    ),
    "from_urdf_str_garbage": (lambda: poe_py.Robot.from_urdf_str("<robot"), IIE, []),
    "from_urdf_str_deep": (lambda: poe_py.Robot.from_urdf_str("<a>" * 100_000), IIE, ["nest"]),
}


@pytest.mark.parametrize("case", list(KEYWORD_MISUSE))
def test_keyword_and_option_misuse(case):
    f, cls, words = KEYWORD_MISUSE[case]
    raises(cls, f, *words)


# ----------------------------------------------------------------------------- poe_py.mr

MR_CASES = {
    "FKinSpace_complex": (lambda mr, M, S: mr.FKinSpace(M, S, np.ones(N, dtype=complex)), TypeError, ["complex"]),
    "FKinSpace_object": (lambda mr, M, S: mr.FKinSpace(M, np.array(S, dtype=object), Q), TypeError, ["Slist", "object"]),
    "FKinSpace_shape": (lambda mr, M, S: mr.FKinSpace(M, S, np.zeros(3)), ValueError, ["thetalist"]),
    "FKinSpace_nan": (lambda mr, M, S: mr.FKinSpace(M, S, [np.nan] * N), IIE, ["not a finite number"]),
    "JacobianSpace_3d": (lambda mr, M, S: mr.JacobianSpace(np.zeros((6, N, 1)), Q), ValueError, ["Slist"]),
    "MatrixLog3_not_so3": (lambda mr, M, S: mr.MatrixLog3(np.ones((3, 3))), IIE, ["SO(3)"]),
    "MatrixExp6_str": (lambda mr, M, S: mr.MatrixExp6([["a"] * 4] * 4), TypeError, []),
    "TransInv_masked": (lambda mr, M, S: mr.TransInv(np.ma.masked_array(M, mask=M > 0.99)), (IIE, TypeError), []),
}


@pytest.mark.parametrize("case", list(MR_CASES))
def test_mr_front_end(case):
    import poe_py.mr as mr

    f, cls, words = MR_CASES[case]
    M, S = R.home_pose, R.screw_axes.T
    with pytest.raises(Exception) as e:
        f(mr, M, S)
    assert isinstance(e.value, cls), f"{type(e.value).__name__}: {e.value}"
    for w in words:
        assert w in str(e.value)


def test_mr_layouts_give_the_contiguous_answer():
    import poe_py.mr as mr

    M, S = R.home_pose, R.screw_axes.T
    ref = mr.FKinSpace(M, np.ascontiguousarray(S), Q)
    same(mr.FKinSpace(np.asfortranarray(M), np.asfortranarray(S), Q[::-1].copy()[::-1]), ref)
    same(mr.FKinSpace(M.tolist(), S.tolist(), Q.tolist()), ref)
    q32 = Q.astype(np.float32)
    same(mr.FKinSpace(M, S, q32), mr.FKinSpace(M, S, q32.astype(float)))

"""Property tests (hypothesis): whatever a user passes from Python (wrong shapes including (1, 1), (1, N)
and Fortran order, wrong dtypes, None, NaN, Inf, strings), every entry point either returns finite
numbers or raises ValueError / TypeError / RuntimeError with a message. Never a crash, never a NaN out."""
import math

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import finger_lq as fl  # noqa: E402

ALLOWED = (ValueError, TypeError, RuntimeError)
CHAIN = fl.Chain(fl.ChainParams.paper())
COST = fl.QuadraticCost.terminal_and_effort(np.r_[np.radians([60.0, 30.0, 36.87]), np.zeros(3)], 1e-4)
SOLVER_SETTINGS = fl.IlqrSettings()
SOLVER_SETTINGS.max_iterations = 2
SOLVER = fl.Ilqr(CHAIN, COST, 1e-3, 20, SOLVER_SETTINGS)
PROPERTY_SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

SPECIALS = st.sampled_from([0.0, 1.0, -1.0, 0.3, math.nan, math.inf, -math.inf, 1e308, -1e-308, 1e6])


@st.composite
def arrays(draw, size):
    """An argument meant to be a float vector of `size` (or an (rows, size) matrix): often wrong."""
    kind = draw(st.sampled_from(["ok", "shape", "matrix", "fortran", "dtype", "none", "scalar", "list", "string"]))
    values = draw(st.lists(SPECIALS, min_size=1, max_size=3 * size + 2))
    def take(n):
        return np.resize(np.array(values, dtype=float), n)
    if kind == "ok":
        return take(size)
    if kind == "shape":
        n = draw(st.sampled_from([0, 1, size - 1, size + 1, 2 * size]))
        return take(max(n, 0))
    if kind == "matrix":
        shape = draw(st.sampled_from([(1, 1), (1, size), (size, 1), (2, size), (size, size)]))
        return take(int(np.prod(shape))).reshape(shape)
    if kind == "fortran":
        return np.asfortranarray(take(2 * size).reshape(size, 2))
    if kind == "dtype":
        dtype = draw(st.sampled_from([np.int64, np.float32, np.complex128, np.bool_, object]))
        with np.errstate(invalid="ignore", over="ignore"):  # huge floats cast to int64 overflow: the point
            return np.nan_to_num(take(size)).astype(dtype) if dtype is not object else take(size).astype(object)
    if kind == "none":
        return None
    if kind == "scalar":
        return draw(SPECIALS)
    if kind == "list":
        return [draw(SPECIALS) for _ in range(draw(st.integers(0, size + 1)))]
    return "theta"


def finite_or_raises(call):
    """call() returns finite numbers, or raises one of the documented types with a message."""
    try:
        out = call()
    except ALLOWED as e:
        assert str(e), "an error without a message"
        return "raised"
    for v in out if isinstance(out, tuple) else (out,):
        if v is None:  # an optional output not asked for (free_dynamics' Jacobians)
            continue
        assert np.all(np.isfinite(np.asarray(v, dtype=float))), "non-finite output without an error"
    return "returned"


@PROPERTY_SETTINGS
@given(theta=arrays(3))
def test_model_queries(theta):
    finite_or_raises(lambda: CHAIN.mass_matrix(theta))
    finite_or_raises(lambda: CHAIN.fingertip(theta))
    finite_or_raises(lambda: CHAIN.jacobian(theta))


@PROPERTY_SETTINGS
@given(x=arrays(6), u=arrays(3))
def test_free_dynamics(x, u):
    finite_or_raises(lambda: fl.free_dynamics(CHAIN, x, u))


@PROPERTY_SETTINGS
@given(x0=arrays(6), u=st.one_of(st.none(), arrays(3)))
def test_ilqr_solve(x0, u):
    # u: a wrong initial control sequence (the right one is (20, 3)); None means "zero torque".
    def call():
        res = SOLVER.solve(x0) if u is None else SOLVER.solve(x0, u)
        if res.status == fl.IlqrStatus.non_finite:
            # Finite but huge input (x0 = 1e308) overflows the rollout: the solver's documented outcome is
            # this status (a flag, like the CLI's exit 3), with the trajectory as it was.
            return ()
        return res.x, res.u
    finite_or_raises(call)


@PROPERTY_SETTINGS
@given(u=st.sampled_from(["c", "f"]), noise=SPECIALS)
def test_ilqr_accepts_either_memory_order(u, noise):
    """A (N, n) control sequence is the same in C and Fortran order: same result, or the same error."""
    base = np.full((20, 3), 0.01)
    base[3, 1] = noise
    arr = np.ascontiguousarray(base) if u == "c" else np.asfortranarray(base)
    x0 = np.r_[np.radians([78.41, 28.04, 28.09]), np.zeros(3)]
    try:
        got = SOLVER.solve(x0, arr).u
    except ALLOWED as e:
        with pytest.raises(type(e)):
            SOLVER.solve(x0, np.ascontiguousarray(base))
        return
    np.testing.assert_array_equal(got, SOLVER.solve(x0, np.ascontiguousarray(base)).u)


@PROPERTY_SETTINGS
@given(field=st.sampled_from(["lengths", "masses", "com_offsets", "inertias"]), value=arrays(3))
def test_chain_parameters(field, value):
    def call():
        p = fl.ChainParams.paper()
        setattr(p, field, value)
        return fl.Chain(p).mass_matrix(np.zeros(3))
    finite_or_raises(call)


@PROPERTY_SETTINGS
@given(field=st.sampled_from(["theta_start_deg", "theta0_deg", "thetadot_start_deg_s", "surface_normal"]),
       value=arrays(3))
def test_task_config_fields(field, value):
    def call():
        c = fl.TaskConfig.paper()
        setattr(c, field, value)
        c.validate()
        return np.asarray(getattr(c, field), dtype=float)
    finite_or_raises(call)


@settings(max_examples=400, deadline=None)
@given(text=st.text(max_size=200))
def test_load_task_yaml_text(text):
    """Arbitrary text: a valid config or ValueError (the C++ fuzzer covers far more inputs)."""
    try:
        fl.load_task_yaml(text)
    except ValueError as e:
        # The engine's own ValueError, not UnicodeDecodeError (another ValueError subclass: a bug this test
        # found); it was `type(e) is ValueError` before the engine's errors became finger_lq.InvalidArgument.
        assert type(e) is fl.InvalidArgument
        assert str(e).startswith("config ") and "\n" not in str(e)


# The loader's rules of hardening round 2, as properties over the schema's own keys.
_SCHEMA_KEYS = [line.split("`")[1] for line in fl.task_schema().splitlines() if line.startswith("| `")]


@PROPERTY_SETTINGS
@given(key=st.sampled_from(_SCHEMA_KEYS), twice_section=st.booleans())
def test_a_repeated_key_or_section_is_refused_naming_it(key, twice_section):
    section, name = key.split(".", 1)
    text = (f"{section}: {{{name}: null}}\n{section}: {{{name}: null}}\n" if twice_section
            else f"{section}: {{{name}: null, {name}: null}}\n")
    with pytest.raises(ValueError, match="given twice") as e:
        fl.load_task_yaml(text)
    assert (section if twice_section else key) + ": given twice" in str(e.value)


@PROPERTY_SETTINGS
@given(key=st.sampled_from(["success.lambda_tolerance", "success.posture_tolerance_deg"]),
       value=st.floats(allow_nan=True, allow_infinity=True, width=64))
def test_the_success_tolerances_are_positive_and_finite(key, value):
    section, name = key.split(".")
    text = f"{section}: {{{name}: {value!r}}}\n".replace("nan", ".nan").replace("inf", ".inf")
    if math.isfinite(value) and value > 0 and value * (math.pi / 180 if "deg" in key else 1) > 0:
        fl.load_task_yaml(text)
    else:
        with pytest.raises(ValueError, match=key.replace(".", r"\.")):
            fl.load_task_yaml(text)


@PROPERTY_SETTINGS
@given(tag=st.sampled_from(["!!str", "!!float", "!custom", "!<tag:yaml.org,2002:str>"]),
       key=st.sampled_from(["timing.t_switch", "surface.offset", "free_phase.r"]))
def test_an_explicit_tag_is_refused(tag, key):
    section, name = key.split(".")
    with pytest.raises(ValueError, match="explicit YAML tags are not supported"):
        fl.load_task_yaml(f"{section}: {{{name}: {tag} 0.3}}\n")

"""A user's module (``plant: {module: ...}``) checked once when its problem is built.

Every hook is traced on a sample state and the parameters of the first grid point, under a guard
that turns any mistake into one :class:`~rfpt_jax.config.errors.UserCodeError` line naming the
file, the line, the function, what went wrong and what to do::

    plant.module: my_plant.py:27 in accelerations: uses NumPy on a traced value; use jax.numpy ...

Checked: NumPy, ``float()`` or a Python ``if`` on traced values; exceptions; each result's shape
and dtype (floats, not integers or complex numbers; bools where a validity is asked); NaN or Inf
at the initial state; a parameter read that is no field of ``Config``; purity (two traces of the
hooks must give the same results, which a global that changes between calls or Python's
``random`` breaks). The hooks run as one chain: two traces and one compilation per problem.

A module of another kind checks its hooks with :func:`check_hook` (one hook) or
:func:`check_hooks` (a chain whose hooks read the results of those before).
"""

from __future__ import annotations

import os
import sys
import traceback
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Mapping, Optional, Sequence

import numpy as np

from rfpt_jax.config.errors import UserCodeError
from rfpt_jax.engine.rawmap import UserMap
from rfpt_jax.lazy import lazy_module
from rfpt_jax.plants.base import Allocated, MechanicalPlant, Noisy
from rfpt_jax.plants.registry import is_closed_loop
from rfpt_jax.plants.response import Response

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp

    from rfpt_jax.config.plan import SweepPlan
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")

PACKAGE_DIR = str(Path(__file__).resolve().parents[1])
MAX_MESSAGE = 160  #: characters of an exception's message kept in the line


#: JAX's errors for code that needs concrete values, as the mistakes that cause them (subclasses first)
TRACER_MISTAKES = (
    (
        "TracerArrayConversionError",
        "uses NumPy on a traced value; use `jax.numpy` instead (import jax.numpy as jnp; jnp.sin, not np.sin)",
    ),
    (
        "TracerBoolConversionError",
        "uses a traced value in a Python if, while, and, or or bool(); use jnp.where(condition, a, b) (or jax.lax.cond)",
    ),
    (
        "TracerIntegerConversionError",
        "uses a traced value as an index of a list or tuple (or in range()); index a jnp array instead",
    ),
    (
        "ConcretizationTypeError",
        "calls float(), int() or a math function on a traced value; keep values as arrays: "
        "use jnp functions (jnp.sin, not math.sin), no float() or int()",
    ),
)


@dataclass(frozen=True)
class UserModule:
    """A user's module: ``label`` (the config key naming it), its file, and the parameters its
    ``Config`` declares."""

    label: str
    path: Path
    declared: tuple[str, ...]


@dataclass(frozen=True)
class Expect:
    """What a hook returns: an array of ``shape`` (an entry ``None``: any length; ``like``: the
    shape of that earlier hook's result) and ``kind`` ``float`` or ``bool``; ``any``: anything
    (e.g. a sensor's memory), passed on unchecked. ``why`` says who needs the shape."""

    shape: Optional[tuple[Optional[int], ...]] = None
    why: str = ""
    kind: str = "float"
    like: Optional[str] = None


ANY = Expect(kind="any")
ONE_BOOL = Expect((), "a validity", kind="bool")


@dataclass(frozen=True)
class Hook:
    """Hook ``name``: ``call(p, results)`` calls it with the parameters ``p`` and the results of
    the hooks before (by name); ``fn``: the user's function (where a wrong result points)."""

    name: str
    call: Callable[[Mapping, dict], Any]
    expect: Expect = Expect()
    fn: Optional[Callable] = None


class _Undeclared(KeyError):
    """A hook read a parameter that does not exist."""


class _Params(dict):
    """The parameters a hook reads (``p["a"]``); a name that is none raises :class:`_Undeclared`."""

    def __missing__(self, key):
        raise _Undeclared(key)


# --------------------------------------------------------------------------------------------
# the guard


def check_hook(module: UserModule, name: str, fn: Callable, args: Sequence, params, expect: Expect, dtype) -> None:
    """Check the user's ``fn(*args, p)`` (hook ``name``) at ``args`` and the parameters ``params``
    against ``expect``; raises :class:`UserCodeError`."""
    check_hooks(module, [Hook(name, lambda p, _: fn(*args, p), expect, fn)], params, dtype)


def check_hooks(module: UserModule, hooks: Sequence[Hook], params: Mapping[str, float], dtype) -> dict:
    """Trace the chain of ``hooks`` twice and evaluate it once at ``params`` (values of
    ``dtype``); returns the checked results; raises :class:`UserCodeError`."""
    values = {k: np.asarray(v, dtype) for k, v in params.items()}
    first = jax.jit(_chain(module, hooks)).trace(values)
    if not _pure(module, hooks, values, first):
        _refuse_impure(module, hooks, values)
    results = first.lower().compile()(values)
    _refuse_nonfinite(module, hooks, results)
    return results


def guarded_call(module: Optional[UserModule], name: str, call: Callable[[], Any]) -> Any:
    """``call()`` (e.g. the module's ``build``), an exception raised in the user's file as a
    :class:`UserCodeError`; others (the project's) propagate, as all do without a ``module``."""
    if module is None:
        return call()
    try:
        return call()
    except UserCodeError:
        raise
    except Exception as e:
        if not _user_frames(module, e) and not isinstance(e, _Undeclared):
            raise
        raise _failure(module, name, e) from None


def _chain(module: UserModule, hooks: Sequence[Hook]) -> Callable:
    """A new function (traced anew) calling ``hooks`` in order; returns their checked results."""

    def run(values):
        p, out = _Params(values), {}
        for hook in hooks:
            result = guarded_call(module, hook.name, partial(hook.call, p, out))
            out[hook.name] = _checked(module, hook, result, out)
        return {h.name: out[h.name] for h in hooks if h.expect.kind != "any"}

    return run


def _checked(module: UserModule, hook: Hook, result, before: dict):
    """``result`` of ``hook`` as an array of the expected shape and kind."""
    e = hook.expect
    if e.kind == "any":
        return result
    if not isinstance(result, (jax.Array, np.ndarray, np.generic, float, int, bool)):
        what = f"returned a {type(result).__name__}, not an array"
        raise _refused(module, hook, what, "return one array: jnp.array([...]) or jnp.stack([...])")
    result = jnp.asarray(result)
    want = e.shape if e.like is None else tuple(before[e.like].shape)
    if want is not None and not _fits(result.shape, want):
        shown = "(" + ", ".join("n" if n is None else str(n) for n in want) + ("," if len(want) == 1 else "") + ")"
        raise _refused(module, hook, f"returned shape {tuple(result.shape)}", f"{e.why} must return {shown}")
    dt = result.dtype
    if e.kind == "bool" and dt != np.bool_:
        raise _refused(module, hook, f"returned {dt}", f"{e.why} is one bool, e.g. a comparison such as q[0] > -1.0")
    if e.kind == "float" and jnp.issubdtype(dt, jnp.complexfloating):
        fix = "the engine needs real numbers: take jnp.real(...), or avoid sqrt/log of negative numbers"
        raise _refused(module, hook, f"returned complex values ({dt})", fix)
    if e.kind == "float" and not jnp.issubdtype(dt, jnp.floating):
        fix = "return floats: write 1.0, not 1, or convert with .astype(float)"
        raise _refused(module, hook, f"returned {'bools' if dt == np.bool_ else 'integers'} ({dt})", fix)
    return result


def _fits(shape, want) -> bool:
    return len(shape) == len(want) and all(w is None or s == w for s, w in zip(shape, want))


def _pure(module: UserModule, hooks: Sequence[Hook], values: dict, first=None) -> bool:
    """Whether two traces of the chain of ``hooks`` (``first``: one done) are the same program
    with the same constants: a hook that reads a global that changes, or Python's ``random``,
    builds another one at each call."""
    a, b = (
        (first or jax.jit(_chain(module, hooks)).trace(values)).jaxpr,
        jax.jit(_chain(module, hooks)).trace(values).jaxpr,
    )
    if str(a.jaxpr) != str(b.jaxpr) or len(a.consts) != len(b.consts):
        return False
    try:
        return all(np.array_equal(np.asarray(x), np.asarray(y), equal_nan=True) for x, y in zip(a.consts, b.consts))
    except Exception:  # constants NumPy cannot compare (random keys): compared as equal programs
        return True


def _refuse_impure(module: UserModule, hooks: Sequence[Hook], values: dict) -> None:
    """Refuse the first hook whose chain is not pure (traced again up to each hook)."""
    for k, hook in enumerate(hooks):
        if not _pure(module, hooks[: k + 1], values):
            what = "is not pure: two calls with the same inputs computed different things"
            fix = (
                "a hook must be a function of its arguments alone: no global that changes between calls, "
                "no Python random (noise belongs in observe_noise, drawn from its key with jax.random)"
            )
            raise _refused(module, hook, what, fix)


def _refuse_nonfinite(module: UserModule, hooks: Sequence[Hook], results: dict) -> None:
    for hook in hooks:
        value = np.asarray(results.get(hook.name, 0.0))
        if hook.expect.kind == "float" and not np.all(np.isfinite(value)):
            bad = "NaN" if np.any(np.isnan(value)) else "Inf"
            what = f"returned {bad} ({_short(value)}) at the initial state, with the parameters of the first grid point"
            fix = "look for a division by zero, or a log or sqrt of a non-positive number, there"
            raise _refused(module, hook, what, fix)


# --------------------------------------------------------------------------------------------
# one line


def _refused(module: UserModule, hook: Hook, what: str, fix: str) -> UserCodeError:
    """The line for a wrong result of ``hook``: it points at the hook's definition."""
    lineno = _definition_line(module, hook.fn)
    where = f"{_shown(module.path)}:{lineno} in {hook.name}" if lineno else f"{_shown(module.path)}: {hook.name}"
    return UserCodeError(f"{module.label}: {where}: {what}; {fix}", path=module.path, hook=hook.name, lineno=lineno)


def _failure(module: UserModule, hook: str, e: Exception) -> UserCodeError:
    """The line for exception ``e`` raised while ``hook`` ran: it points at the deepest line of
    the user's file in the traceback."""
    frames = _user_frames(module, e)
    if frames:
        f = frames[-1]
        caller = frames[0].name if frames[0].name != f.name else hook
        called = f" (called by {caller})" if caller and caller != f.name else ""
        where, lineno = f"{_shown(Path(f.filename))}:{f.lineno} in {f.name}{called}", f.lineno
    else:
        where, lineno = f"{_shown(module.path)}: {hook}", None
    line = f"{module.label}: {where}: {_explain(module, e)}"
    return UserCodeError(line, path=module.path, hook=hook, lineno=lineno)


def _explain(module: UserModule, e: Exception) -> str:
    """What went wrong, in plain words, and what to do."""
    if isinstance(e, _Undeclared):
        name = e.args[0]
        declared = ", ".join(module.declared) or "none"
        return (
            f"reads parameter {name!r}, which is not a field of Config; declared: {declared} "
            f"(add `{name}: float = ...` to Config, or correct the name)"
        )
    for name, text in TRACER_MISTAKES:  # subclasses first
        if isinstance(e, getattr(jax.errors, name)):
            return text
    return f"raised {type(e).__name__}: {_first_line(e)}"


def _user_frames(module: UserModule, e: BaseException) -> list:
    """Frames of the traceback of ``e`` in the user's file (else in any file outside this package
    and the Python installation), outermost first."""
    frames = traceback.extract_tb(e.__traceback__)
    own = [f for f in frames if _same_file(f.filename, module.path)]
    if own:
        return own
    installed = tuple({sys.prefix, sys.base_prefix, sys.exec_prefix, PACKAGE_DIR})
    return [f for f in frames if not os.path.abspath(f.filename).startswith(installed) and "<" not in f.filename]


def _same_file(filename: str, path: Path) -> bool:
    try:
        return os.path.samefile(filename, path)
    except OSError:
        return False


def _definition_line(module: UserModule, fn: Optional[Callable]) -> Optional[int]:
    """The line of ``def fn`` if it is in the user's file."""
    code = getattr(getattr(fn, "__func__", fn), "__code__", None)
    return code.co_firstlineno if code is not None and _same_file(code.co_filename, module.path) else None


def _shown(path: Path) -> str:
    """``path`` relative to the working directory when inside it."""
    rel = os.path.relpath(path)
    return str(path) if rel.startswith("..") else rel


def _first_line(e: BaseException) -> str:
    text = (str(e).strip().splitlines() or [""])[0]
    return text if len(text) <= MAX_MESSAGE else text[: MAX_MESSAGE - 3] + "..."


def _short(value: np.ndarray) -> str:
    return np.array2string(np.asarray(value), precision=4, threshold=6)


# --------------------------------------------------------------------------------------------
# the hooks of a plant


def check_plan(plan: "SweepPlan") -> None:
    """Check every hook of the plan's user module (none: nothing to check); raises
    :class:`UserCodeError`."""
    module = plan.user_module
    if module is None:
        return
    params = {**plan.base, **{k: v[0] for k, v in plan.axes.items()}}
    if isinstance(plan.plant, UserMap):
        hooks = map_hooks(plan.plant, plan.dtype)
    elif is_closed_loop(plan.plant):
        hooks = closed_loop_hooks(plan.problem, plan.dtype)
    elif isinstance(plan.plant, Response):
        hooks = response_hooks(plan.plant, plan.dtype)
    else:
        hooks = open_loop_hooks(plan.problem.plant, plan.dtype)
    check_hooks(module, hooks, params, plan.dtype)


def map_hooks(system: UserMap, dtype) -> list[Hook]:
    """The hook of your own map (:mod:`rfpt_jax.engine.rawmap`): ``step(x, p)`` at ``x0``."""
    n = system.dim
    state = Expect((n,), f"a map whose x0 has {n} component{'s' * (n != 1)}")
    return [Hook("step", lambda p, o: system.step(system.initial(p, dtype), p), state, system.step)]


def response_hooks(plant: Response, dtype) -> list[Hook]:
    """The hook of your own response function (:mod:`rfpt_jax.plants.response`): ``response(r, p)``
    at the initial input."""
    same = Expect((plant.dim,), f"a response function whose r0 and r_nom have {plant.dim} component(s)")
    initial = plant.initial  # the wrapper's, from the Config's r0 (no user code)
    return [Hook("response", lambda p, o: plant.fn(initial(p, jnp.zeros((), dtype)), p), same, plant.fn)]


def closed_loop_hooks(problem, dtype) -> list[Hook]:
    """The hooks of a closed-loop plant (:mod:`rfpt_jax.plants.base`) as the engine calls them, at
    the initial state and a zero response: a mechanical plant's own first."""
    model = problem.parts.model
    pl: Any = model.plant
    n_x, n_out, n_u, n_d = pl.n_x, pl.n_out, pl.n_u, model.allocation.n_d

    def z(n):
        return jnp.zeros(n, dtype)

    def x0(o):
        return o["initial_state"]

    inputs = f"a plant with {n_u} input{'s' * (n_u != 1)} ({', '.join(pl.input_names)})"
    states = Expect((n_x,), f"a plant with n_x = {n_x}")
    hooks = [Hook("initial_state", lambda p, o: pl.initial_state(p, dtype), states, pl.initial_state)]
    if isinstance(model.plant, MechanicalPlant):
        hooks += [
            Hook("inverse_model", lambda p, o: pl.inverse_model(*pl.split(x0(o)), z(n_out), p), Expect((n_u,), inputs)),
            Hook(
                "accelerations",
                lambda p, o: pl.accelerations(*pl.split(x0(o)), o["inverse_model"], p),
                Expect((pl.n_q,), f"a plant with n_q = {pl.n_q}"),
            ),
            Hook("valid", lambda p, o: pl.valid(*pl.split(x0(o)), p), ONE_BOOL),
        ]
    outputs = Expect((n_out, pl.order), f"a plant with {n_out} controlled output(s) of order {pl.order}")
    hooks += [
        Hook("outputs", lambda p, o: pl.outputs(x0(o), p), outputs),
        Hook("measured", lambda p, o: model.measurement.seen(x0(o), p), outputs),
        Hook("sensor_init", lambda p, o: model.measurement.init(x0(o), p, dtype), ANY),
        Hook(
            "measure", lambda p, o: model.measurement.read(o["sensor_init"], x0(o), p, problem.dt, z(n_d), z(n_u)), ANY
        ),
        Hook("control", lambda p, o: pl.control(x0(o), z(n_out), p), Expect((n_u,), inputs)),
    ]
    if isinstance(model.allocation, Allocated):
        hooks += [
            Hook("allocate", lambda p, o: pl.allocate(x0(o), z(n_out), p), Expect((n_d,), f"a plant with n_d = {n_d}")),
            Hook("control_d", lambda p, o: pl.control_d(x0(o), o["allocate"], p), Expect((n_u,), inputs)),
        ]
    hooks += [
        Hook("hold", lambda p, o: model.hold(x0(o), o["control"], p), states),
        Hook("shared", lambda p, o: model.shared_terms(o["hold"], p), ANY),
        Hook("dynamics", lambda p, o: model.dynamics(o["hold"], o["control"], p, o["shared"]), states),
        Hook("project", lambda p, o: model.project(x0(o), p), states),
        Hook("response", lambda p, o: pl.response(x0(o), o["dynamics"], p), Expect((n_out,), outputs.why)),
    ]
    if isinstance(model.measurement, Noisy):
        noisy = Expect((n_out,), outputs.why)
        key = 0  # any key: the check is of shapes, dtypes and finiteness
        hooks.append(
            Hook(
                "observe_noise",
                lambda p, o: model.measurement.observe(o["response"], x0(o), jax.random.key(key), p),
                noisy,
            )
        )
    hooks.append(Hook("is_valid", lambda p, o: pl.is_valid(x0(o), p), ONE_BOOL))
    return [_located(pl, h) for h in hooks]


def open_loop_hooks(plant, dtype) -> list[Hook]:
    """The hooks of a response map (``initial``, ``nominal``, ``response``) at its initial input."""

    def like():
        return jnp.zeros((), dtype)

    vector = Expect((None,), "the initial input of a response map (a vector)")
    same = Expect(like="initial", why="a response map with this initial input")
    hooks = [
        Hook("initial", lambda p, o: plant.initial(p, like()), vector),
        Hook("nominal", lambda p, o: plant.nominal(p, o["initial"]), same),
        Hook("response", lambda p, o: plant.response(o["initial"], p), same),
    ]
    return [_located(plant, h) for h in hooks]


def _located(plant, hook: Hook) -> Hook:
    """``hook`` with the plant's method of its name as the function a wrong result points at."""
    fn = getattr(type(plant), hook.name, None)
    return Hook(hook.name, hook.call, hook.expect, fn if callable(fn) else None)

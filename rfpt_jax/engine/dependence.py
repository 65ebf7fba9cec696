"""Which inputs of a function its outputs depend on, read from its jaxpr.

:func:`depends_on` traces a function once and follows every value from the inputs to the
outputs through the equations, loops (``while``: until the dependencies of the carry settle,
the loop condition counting for every carried value), scans, conditionals (the index counts for
every output) and nested calls. A primitive it does not know makes each of its outputs depend on
all of its inputs, so the answer may name an input that does not matter, never miss one that
does. A closed loop uses it to declare which parameters its baseline reads, so that the sweep
driver runs the baseline once per set of points that agree in them
(:class:`rfpt_jax.engine.stages.Duplicates`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable, Sequence

from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
else:
    jax = lazy_module("jax")

Deps = frozenset  # indices of the flattened inputs a value depends on


def depends_on(fn: Callable, *args) -> list[Deps]:
    """For each leaf of ``fn(*args)`` (flattened), the indices of the leaves of ``args``
    (flattened) it depends on. ``args`` may be arrays or ``jax.ShapeDtypeStruct``."""
    closed = jax.make_jaxpr(fn)(*args)
    leaves = jax.tree_util.tree_leaves(args)
    return _propagate(closed.jaxpr, [frozenset([i]) for i in range(len(leaves))])


def _union(sets: Sequence[Deps]) -> Deps:
    return frozenset().union(*sets)


def _propagate(jaxpr, inputs: Sequence[Deps]) -> list[Deps]:
    """Dependencies of ``jaxpr``'s outputs given those of its inputs (constants: none)."""
    env: dict = {v: d for v, d in zip(jaxpr.invars, inputs)}
    env.update({v: frozenset() for v in jaxpr.constvars})

    def read(atom) -> Deps:
        return env.get(atom, frozenset()) if hasattr(atom, "aval") and not hasattr(atom, "val") else frozenset()

    for eqn in jaxpr.eqns:
        outs = _equation(eqn, [read(a) for a in eqn.invars])
        env.update(zip(eqn.outvars, outs))
    return [read(v) for v in jaxpr.outvars]


def _equation(eqn, ins: list[Deps]) -> list[Deps]:
    name, params, n_out = eqn.primitive.name, eqn.params, len(eqn.outvars)
    if name == "while":
        nc, nb = params["cond_nconsts"], params["body_nconsts"]
        cond, body = params["cond_jaxpr"].jaxpr, params["body_jaxpr"].jaxpr
        cond_consts, body_consts, carry = ins[:nc], ins[nc : nc + nb], list(ins[nc + nb :])
        while True:
            stop = _union(_propagate(cond, [*cond_consts, *carry]))
            new = [c | o | stop for c, o in zip(carry, _propagate(body, [*body_consts, *carry]))]
            if new == carry:
                return carry
            carry = new
    if name == "scan":
        nc, ncarry = params["num_consts"], params["num_carry"]
        body = params["jaxpr"].jaxpr
        consts, carry, xs = ins[:nc], list(ins[nc : nc + ncarry]), ins[nc + ncarry :]
        while True:
            out = _propagate(body, [*consts, *carry, *xs])
            new = [c | o for c, o in zip(carry, out[:ncarry])]
            if new == carry:
                return [*carry, *out[ncarry:]]
            carry = new
    if name == "cond":
        index, operands = ins[0], ins[1:]
        per_branch = [_propagate(branch.jaxpr, operands) for branch in params["branches"]]
        return [index | _union(outs) for outs in zip(*per_branch)]
    for value in params.values():  # a call (pjit, custom_jvp_call, remat, ...): its body
        inner = getattr(value, "jaxpr", value)
        if hasattr(inner, "eqns") and len(inner.invars) == len(ins) and len(inner.outvars) == n_out:
            return _propagate(inner, ins)
    return [_union(ins)] * n_out

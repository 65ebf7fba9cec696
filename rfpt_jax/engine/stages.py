"""A point's rollout in stages, so that the host can advance a chunk in short segments.

A problem whose ``point(params)`` is one long loop also offers :class:`Stages`: ``begin``
(the initial state), one or more :class:`Phase` (loops of blocks of steps, each advanced by
``count`` blocks at a time, ``count`` a traced integer so one compiled program serves every
segment length) and ``finish`` (the diagnostics). The sweep driver
(:func:`rfpt_jax.sweep.driver.run_chunks`) runs ``begin``, the phases (one program: the phase is
an argument) and ``finish`` as three programs and rolls each phase in segments of about a quarter of a second, so an interrupt is honoured and the progress
bar moves within a second however long the chunk. The state passes from segment to segment
unchanged and the steps of a segment are the steps of the whole loop, so results do not depend
on where the segments end (tested: any segment lengths give bit-identical results).
:meth:`Stages.point` runs the stages in one go and is the problem's ``point``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, NamedTuple, Optional

from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax
    import jax.numpy as jnp
else:
    jax = lazy_module("jax")
    jnp = lazy_module("jax.numpy")


class Duplicates(NamedTuple):
    """How points whose run of a phase is the same computation share one run.

    ``reads(params)``: the names of the parameters that the phase's part of the state, as the
    later phases and ``finish`` read it, depends on (``params``: ``jax.ShapeDtypeStruct`` per
    name; :func:`rfpt_jax.engine.dependence.depends_on` finds them); points whose values of these
    are the same bits compute the same bits. On a batch's host (NumPy) arrays:
    ``skip(state, mask)`` marks the masked points done for the phase, ``copy(state, source)``
    takes the phase's part of every point ``i`` from point ``source[i]``."""

    reads: Callable
    skip: Callable
    copy: Callable


@dataclass(frozen=True)
class Phase:
    """``blocks`` blocks of ``unit`` steps; ``advance(state, params, start, count) -> (state, done)``
    rolls up to ``count`` blocks from the phase's block ``start`` (both traced scalars, the same
    for every point of a batch, so a step index derived from them stays unbatched) (``done``: the point's phase can no longer change, so the host
    may skip the rest when every point is done); every phase's ``advance`` returns a state of the
    same structure. ``weight``: progress point-steps per step. ``batch_advance`` (optional, given
    for every phase or for none): the same on a batch of points (a leading axis on every leaf,
    ``done`` one per point), with its step loop outside a ``vmap`` of the step; the driver then
    uses it (bit-identical, tested). JAX batches a loop under ``vmap`` by tracing its body until
    the batched part of its carry settles: for a closed loop half the time of tracing a program.
    ``skips_done``: a done point's state no longer changes (and ``batch_advance`` does no work
    on a batch of done points), so the driver calls ``batch_advance`` per micro-batch, skips
    the micro-batches of done points and moves done points together; with ``duplicates`` it
    also runs the phase once per set of points that compute the same."""

    advance: Callable
    blocks: int
    unit: int = 1
    weight: float = 1.0
    batch_advance: Optional[Callable] = None
    skips_done: bool = False
    duplicates: Optional[Duplicates] = None


@dataclass(frozen=True)
class Stages:
    """``begin(params) -> state``, the phases in order, ``finish(state, params) -> outputs``."""

    begin: Callable
    phases: tuple[Phase, ...]
    finish: Callable

    def point(self, params):
        """The whole point in one go (the same steps as any segmentation)."""
        state = self.begin(params)
        for phase in self.phases:
            if phase.blocks > 0:
                state, _ = phase.advance(state, params, jnp.zeros((), jnp.int32), jnp.asarray(phase.blocks, jnp.int32))
        return self.finish(state, params)


def repeat(body: Callable, state, count, settled: Optional[Callable] = None):
    """``state = body(i, state)`` for ``i = 0, 1, ...`` up to ``count`` (traced) times; with
    ``settled(state)``, stop once it is true (checked before every application). Returns
    ``(state, settled or False)``."""

    def check(s):
        return jnp.zeros((), bool) if settled is None else settled(s)

    def cond(carry):
        i, _, stop = carry
        return (i < count) & ~stop

    def step(carry):
        i, s, _ = carry
        s = body(i, s)
        return i + 1, s, check(s)

    _, state, stop = jax.lax.while_loop(cond, step, (jnp.zeros((), jnp.int32), state, check(state)))
    return state, stop

"""Tuning and voting: the RFPT deformation of one cycle (:mod:`rfpt_jax.controllers.maps`), with
``A_c`` from the tuning state or the weighted vote of an ``A_c`` grid
(:func:`rfpt_jax.controllers.tuning.vote`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

from rfpt_jax.controllers import tuning
from rfpt_jax.controllers.maps import RFPTParams
from rfpt_jax.controllers.sigmoids import Sigmoid
from rfpt_jax.lazy import lazy_module

if TYPE_CHECKING:
    import jax.numpy as jnp
else:
    jnp = lazy_module("jax.numpy")


def rfpt_params(p, A_c) -> RFPTParams:
    return RFPTParams(p["K_c"], p["B_c"], A_c, p["K_s"], p["eps"])


@dataclass(frozen=True)
class Deformation:
    """The map ``G`` with its sigmoid; ``vote_grid``: the relative ``A_c`` grid of the voting rule
    (empty: one ``A_c``, the tuning state's)."""

    G: Callable
    sigmoid: Sigmoid
    vote_grid: tuple[float, ...] = ()

    def __call__(self, r, f, target, p, A_c):
        """``G(r, f, r_Des)`` with ``A_c``."""
        return self.G(r, f, target, rfpt_params(p, A_c), self.sigmoid)

    def step(self, tune: tuning.TuneState, r_prev, f_prev, target, p):
        """The adaptive deformed input and the tuning state it used (voting: ``A_c`` the weighted
        mean of the grid, ``F_hat`` the vote's gamma)."""
        if not self.vote_grid:
            return self(r_prev, f_prev, target, p, tune.A_c), tune
        A_i = p["A_c"] * jnp.asarray(self.vote_grid, r_prev.dtype)
        props = self(r_prev, f_prev, target, p, A_i[:, None])
        r_ad, vote, gamma = tuning.vote(tune.vote, props, r_prev, f_prev, target, p)  # type: ignore[arg-type]  # tune.vote is a VoteState here
        return r_ad, tune._replace(A_c=jnp.sum(vote.w * A_i), F_hat=gamma, vote=vote)

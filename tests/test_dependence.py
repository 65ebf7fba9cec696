"""Which inputs a function's outputs depend on (rfpt_jax.engine.dependence), against functions
whose dependencies are known by construction."""

import jax
import jax.numpy as jnp

from rfpt_jax.engine.dependence import depends_on


def test_dependencies_through_loops_branches_and_calls():
    """A while loop's result depends on what its body reads and on what its condition reads (the
    trip count); a scan's carry and outputs on their inputs; a conditional's on the index and
    every branch; a nested jit on its body; an unused input on nothing; a constant on no input."""

    def f(a, b, c, d, unused):
        n, x = jax.lax.while_loop(lambda s: s[0] < c, lambda s: (s[0] + 1, s[1] * a + jnp.sin(s[1])), (0, 1.0))
        y = jax.lax.cond(d > 0, lambda: x, lambda: 2.0)
        total, ys = jax.lax.scan(lambda k, t: (k + t, k * 2.0), 0.0, jnp.arange(3.0) * b)
        return x, y, total, ys, jax.jit(lambda q: q * 3.0)(a), jnp.zeros(())

    deps = depends_on(f, 1.0, 2.0, 3, 1.0, 5.0)
    assert deps == [{0, 2}, {0, 2, 3}, {1}, {1}, {0}, set()]


def test_a_loop_carry_picks_up_dependencies_over_iterations():
    """A value passed along the carry reaches an output only after some iterations: the
    dependencies settle at the fixed point, not after one pass of the body."""

    def f(a, b, c):
        def body(s):
            return s[1], s[2], a * 0.0 + s[0]  # a reaches s[0] after three iterations

        return jax.lax.fori_loop(0, 5, lambda i, s: body(s), (b, b, b))[0], c

    deps = depends_on(f, 1.0, 2.0, 3.0)
    assert deps == [{0, 1}, {2}]


def test_an_unknown_primitive_depends_on_all_its_inputs():
    """A primitive the analysis does not know makes each output depend on every input (it may
    name an input that does not matter, never miss one that does)."""

    def f(a, b):
        return jax.pure_callback(lambda x, y: x, jax.ShapeDtypeStruct((), jnp.float64), a, b)

    assert depends_on(f, 1.0, 2.0) == [{0, 1}]

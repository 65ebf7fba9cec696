"""Result files (HDF5): the layout and its writer (:mod:`~rfpt_jax.io.storage`), shards and
merging (:mod:`~rfpt_jax.io.parts`), refinement levels (:mod:`~rfpt_jax.io.levels`) and traces
(:mod:`~rfpt_jax.io.traces`). NumPy and h5py only: reading a file never imports JAX.
"""

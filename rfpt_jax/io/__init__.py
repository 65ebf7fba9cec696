"""Result files (HDF5): the layout, its writer and one-line readers (:mod:`~rfpt_jax.io.storage`),
one writer per output (:mod:`~rfpt_jax.io.lock`), shards and merging (:mod:`~rfpt_jax.io.parts`),
refinement levels (:mod:`~rfpt_jax.io.levels`) and traces (:mod:`~rfpt_jax.io.traces`). NumPy and
h5py only: reading a file never imports JAX.
"""

"""Result files (HDF5): the layout, its writer and one-line readers (:mod:`~rfpt_jax.io.storage`),
one writer per output (:mod:`~rfpt_jax.io.lock`), shards and merging (:mod:`~rfpt_jax.io.parts`),
refinement levels (:mod:`~rfpt_jax.io.levels`), traces (:mod:`~rfpt_jax.io.traces`), CF metadata
(:mod:`~rfpt_jax.io.cf`) and files as xarray Datasets (:mod:`~rfpt_jax.io.dataset`). NumPy, h5py
and xarray only: reading a file never imports JAX.
"""

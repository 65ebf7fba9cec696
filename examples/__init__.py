"""The shipped examples (models in one file of a user's own, and their configs), installed as
``rfpt_jax.shipped.examples`` (see ``setup.py``)."""

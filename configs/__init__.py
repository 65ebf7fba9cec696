"""The shipped sweep configs, installed as ``rfpt_jax.shipped.configs`` (see ``setup.py``)."""

"""The one packaging setting ``pyproject.toml`` cannot state: the repository's top-level
``configs/`` and ``examples/`` (one copy, where users of a checkout find them) are installed as
the subpackages ``rfpt_jax.shipped.configs`` and ``rfpt_jax.shipped.examples``, so an installed
package finds them through ``importlib.resources`` (:mod:`rfpt_jax.shipped`). An editable install
maps the same names onto the two folders. Everything else is in ``pyproject.toml``."""

from setuptools import find_packages, setup

SHIPPED = {"rfpt_jax.shipped.configs": "configs", "rfpt_jax.shipped.examples": "examples"}

setup(
    packages=[*find_packages(include=["rfpt_jax", "rfpt_jax.*"]), *SHIPPED],
    package_dir=SHIPPED,
    package_data={"rfpt_jax": ["py.typed"], **{package: ["*.yaml", "*.py"] for package in SHIPPED}},
)

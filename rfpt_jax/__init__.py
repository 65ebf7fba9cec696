"""rfpt-jax: vectorised parameter sweeps of Robust Fixed Point Transformation controllers.

Importing the package enables float64 in JAX (``jax_enable_x64``): the thesis's gains span
``|K_c| ~ 1e9`` with ``A_c ~ 1e-10``, where float32 is not enough. float32 runs are selected per
sweep with ``run.dtype: float32``.
"""

import jax

jax.config.update("jax_enable_x64", True)

from rfpt_jax.classify import REGIME_NAMES, Regime  # noqa: E402
from rfpt_jax.storage import package_version  # noqa: E402

__version__ = package_version()
__all__ = ["Regime", "REGIME_NAMES", "__version__"]

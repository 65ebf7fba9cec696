"""Your own static response function: ``f(r) = a r + b + c r^3``, an affine plant with a cubic term.

With ``c = 0`` this is the affine plant of thesis 4.1 (``f(r) = a r + b``), and the sweep gives
the same regimes on the same grid. The float fields of ``Config`` are the parameters; ``r0`` (the
initial input) and ``r_nom`` (the nominal response) are required, as in the affine plant. The
controller is the config's ``controller:`` section, as for the affine plant.

Run it with ``rfpt-sweep examples/cubic_response.yaml``.
"""

from pydantic import BaseModel, Field


class Config(BaseModel):
    a: float = Field(1.0, description="linear gain a")
    b: float = Field(1.0, description="offset b")
    c: float = Field(0.01, description="cubic coefficient c")
    r_nom: float = Field(5.0, description="nominal response r_nom")
    r0: float = Field(-10.0, description="initial input r_0")


def response(r, p):
    return p["a"] * r + p["b"] + p["c"] * r**3

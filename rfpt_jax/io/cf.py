"""CF metadata of result files: ``long_name`` and ``units`` of every axis and result, the regime
flags, and the units a plant declares (its ``units`` class attribute, :mod:`rfpt_jax.plants.base`).

Units are CF/UDUNITS strings (``"1"``: dimensionless). A quantity gets ``units`` only where it is
physical and single-valued: the response of a plant whose outputs have different units (TORA's
``q2`` [rad] and ``q3`` [m]) has none; its components' units are listed in ``units_by_output``.
The open-loop maps are dimensionless and iterate in steps (their Lyapunov exponents are per step).

Bookkeeping datasets (``chunk``, ``chunks_done``) are netCDF *dimensions without a variable*
(:func:`dimension_only`), so ``xarray`` does not list them; h5py reads them as before.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from rfpt_jax.analysis.classify import REGIME_NAMES

DIMENSION_ONLY = "This is a netCDF dimension but not a netCDF variable."
REGIME_FLAG_VALUES = np.arange(len(REGIME_NAMES), dtype=np.int8)
REGIME_FLAG_MEANINGS = " ".join(REGIME_NAMES[i] for i in range(len(REGIME_NAMES)))

#: root result datasets: long_name, unit role (see :meth:`Units.resolve`)
FIELDS = {
    "regime": ("regime of the orbit", None),
    "lyapunov": ("largest Lyapunov exponent", "1/time"),
    "lyapunov_spectrum": ("Lyapunov spectrum", "1/time"),
    "zero_one": ("0-1 test for chaos statistic K", "1"),
    "convergence_rate": ("convergence rate (contraction per step)", "1"),
    "period": ("period of the attractor (0: none found)", "1"),
    "r_final": ("final deformed input r", "response"),
    "converge_error": ("largest step |r_n - r_(n-1)| over the tail", "response"),
    "diverged_at": ("step at which the run diverged (-1: never)", "1"),
    "tail": ("tail iterates of r", "response"),
    "deformation_slope": ("deformation slope per cycle (sign: alternation)", "1"),
    "tracking_rms": ("RMS tracking error, adaptive", "output"),
    "tracking_max": ("largest |tracking error|, adaptive", "output"),
    "tracking_rms_baseline": ("RMS tracking error, non-adaptive", "output"),
    "response_error_rms": ("RMS response error |f - r_des|, adaptive", "response"),
    "response_error_rms_baseline": ("RMS response error |f - r_des|, non-adaptive", "response"),
    "control_rms": ("RMS exerted input", "input"),
    "fluctuation_rms": ("RMS cycle-to-cycle input change", "input"),
    "chatter_index": ("fraction of chattering cycles", "1"),
    "A_c_final": ("A_c at the end of the run", "1/response"),
    "A_c_min": ("smallest A_c of the run", "1/response"),
    "A_c_max": ("largest A_c of the run", "1/response"),
    "tail_step": ("tail iterate index", "1"),
    "r_dim": ("component of r", "1"),
    "output": ("controlled output index", "1"),
}

#: long names of the state's fields for your own map (its state is x, not the deformed input r)
MAP_FIELDS = {
    "r_final": "final state x",
    "converge_error": "largest step |x_n - x_(n-1)| over the tail",
    "tail": "tail iterates of x",
    "r_dim": "component of x",
}

#: controller, tuning and simulation parameters (grid axes): long_name, unit role
PARAMETERS = {
    "K_c": ("RFPT parameter K_c", "response"),
    "B_c": ("RFPT parameter B_c", "1"),
    "A_c": ("RFPT parameter A_c (initial value where tuned)", "1/response"),
    "K_s": ("bound K_s of the bounded maps", "response"),
    "eps": ("sigmoid parameter epsilon", "1"),
    "Lam": ("kinematic block Lambda", "1/time"),
    "alpha": ("order of the fractional kinematic block", "1"),
    "v_plus": ("A_c increase rate v+ of the tuning rule", None),
    "c_v": ("tuning constant c_v", "1"),
    "F_thr": ("precursor threshold F_thr", None),
    "beta": ("tuning constant beta", "1"),
    "beta_v": ("tuning constant beta_v", "1"),
    "beta_B": ("tuning constant beta_B", "1"),
    "B_thr": ("tuning threshold B_thr", None),
    "dA_c": ("A_c step of the tuning rule", "1/response"),
    "A_c_max_ratio": ("A_c cap / initial A_c", "1"),
    "A_c_min_ratio": ("A_c floor / initial A_c", "1"),
    "adapt_on": ("adaptation start time", "time"),
    "a": ("affine gain a", "1"),
    "b": ("affine offset b", "response"),
    "r_nom": ("nominal response r_nom", "response"),
    "r0": ("initial input r_0", "response"),
    "noise": ("standard deviation of the observation noise", "response"),
}

#: trace series (group ``traces/<i>``): long_name, unit role
SERIES = {
    "t": ("time", "time"),
    "y_nominal": ("nominal trajectory", "output"),
    "y": ("controlled outputs, adaptive", "output"),
    "y_baseline": ("controlled outputs, non-adaptive", "output"),
    "state": ("plant state, adaptive", None),
    "r_des": ("desired response, adaptive", "response"),
    "r_des_baseline": ("desired response, non-adaptive", "response"),
    "r": ("deformed (required) response, adaptive", "response"),
    "f": ("realized response, adaptive", "response"),
    "f_baseline": ("realized response, non-adaptive", "response"),
    "u_desired": ("input computed from the desired response", "input"),
    "u_recalculated": ("input recalculated from the realized response", "input"),
    "u_exerted": ("exerted input, adaptive", "input"),
    "u_exerted_baseline": ("exerted input, non-adaptive", "input"),
    "A_c": ("RFPT parameter A_c", "1/response"),
    "F_hat": ("forgetting integral", None),
    "F": ("tuning observer", None),
    "frozen": ("run frozen after a divergence", None),
    "frozen_baseline": ("non-adaptive run frozen after a divergence", None),
    "weights": ("allocation weights", "1"),
}


def _per(unit: str, time: str, order: int) -> str:
    if order == 0:
        return unit
    t = time if order == 1 else f"{time}^{order}"
    return f"1/{t}" if unit == "1" else f"{unit}/{t}"


def _common(units) -> Optional[str]:
    units = set(units)
    return units.pop() if len(units) == 1 and None not in units and "" not in units else None


@dataclass(frozen=True)
class Units:
    """The units of one plant: ``time`` (``None``: iterations), per output, response and input."""

    time: Optional[str] = None
    outputs: tuple = ()
    responses: tuple = ()
    inputs: tuple = ()
    output_names: tuple = ()
    input_names: tuple = ()
    extra: dict = field(default_factory=dict)  # plant parameters: name -> (long_name, units)
    own: bool = False  # your own map: every axis is one of its parameters (``extra``), none of PARAMETERS

    def resolve(self, role: Optional[str]) -> Optional[str]:
        """A unit role (``"1"``, ``"time"``, ``"1/time"``, ``"output"``, ``"response"``,
        ``"1/response"``, ``"input"``) as a units string, ``None`` where not single-valued."""
        if role is None:
            return None
        if role == "1":
            return "1"
        if role == "time":
            return self.time
        if role == "1/time":
            return f"1/{self.time}" if self.time else "1"
        base = {"output": self.outputs, "response": self.responses, "input": self.inputs}
        if role == "1/response":
            u = _common(self.responses)
            return None if u is None else ("1" if u == "1" else f"1/({u})")
        return _common(base[role])

    def by_component(self, role: Optional[str]) -> Optional[str]:
        """``"q2: rad, q3: m"`` where a role's units differ between components."""
        names = {"output": self.output_names, "response": self.output_names, "input": self.input_names}
        units = {"output": self.outputs, "response": self.responses, "input": self.inputs}
        if role not in names or _common(units[role]) is not None or len(names[role]) != len(units[role]):
            return None
        return ", ".join(f"{n}: {u}" for n, u in zip(names[role], units[role]) if u)


def plant_units(model) -> Units:
    """Units of a closed-loop plant from its adapter (a :class:`rfpt_jax.plants.base.LoopPlant`:
    the plant's ``units`` table, output and input names, response orders)."""
    time = model.units.get("t")
    outs, ins = tuple(model.plant.output_names), tuple(model.plant.input_names)
    out_u = tuple(model.units.get(n) for n in outs)
    resp = tuple(_per(u, time, k) if u and time else None for u, k in zip(out_u, model.orders))
    return Units(time, out_u, resp, tuple(model.units.get(n) for n in ins), outs, ins)


def map_units(plant) -> Units:
    """Units of an open-loop map (``units`` and ``dim`` of its plant): ``r`` and its response
    share the unit ``units["r"]`` (empty :class:`Units` where it declares none)."""
    unit = plant.units.get("r")
    if unit is None:
        return Units()
    return Units(None, ("1",) * plant.dim, (unit,) * plant.dim, (), ("r",) * plant.dim, ())


_BRACKET = re.compile(r"\[([^\]]+)\]")


def parameter_descriptions(config_class) -> dict[str, tuple[str, Optional[str]]]:
    """``name -> (long_name, units)`` of a plant ``Config``'s float fields, from their descriptions
    (a unit in brackets, e.g. ``"dial mass [kg]"``)."""
    out = {}
    for name, info in getattr(config_class, "model_fields", {}).items():
        text = info.description or ""
        m = _BRACKET.search(text)
        unit = m.group(1) if m and "," not in m.group(1) else None
        long_name = _BRACKET.sub("", text).split(" (")[0].strip() or name
        out[name] = (long_name, unit)
    return out


def units_from_config(config: dict) -> Units:
    """Units of the plant (or map) a resolved config names (empty :class:`Units` where it cannot be built)."""
    if (config or {}).get("map"):
        return _map_units(dict(config["map"]))
    section = dict((config or {}).get("plant") or {})
    if not section:  # a user's raw map (no plant): no units known
        return Units()
    try:
        if section.get("module"):
            from rfpt_jax.plants.user import load_plant_module

            module = load_plant_module(str(section["module"]))
        else:
            from rfpt_jax.plants.registry import get_plant_module

            module = get_plant_module(str(section.get("name", "affine")))
        cfg = module.Config.model_validate(section)
        plant = module.build(cfg)[0]
        sim = (config or {}).get("simulation")
        if sim:
            from rfpt_jax.plants.base import adapt

            u = plant_units(adapt(plant, float(sim.get("dt", 1.0)), str(sim.get("space", "response"))))
        else:
            u = map_units(plant)
    except Exception:  # metadata is best effort: a file is written without plant units
        return Units()
    return Units(
        u.time, u.outputs, u.responses, u.inputs, u.output_names, u.input_names, parameter_descriptions(module.Config)
    )


def _map_units(section: dict) -> Units:
    """Units of your own map (dimensionless, in steps) and the descriptions of its parameters
    (where its module can be loaded from here: a path relative to the config may not be)."""
    from rfpt_jax.plants.user import load_map_module

    try:
        extra = parameter_descriptions(load_map_module(str(section["module"])).Config)
    except Exception:  # the descriptions are best effort, as a plant's units are
        extra = {}
    return Units(None, ("1",), ("1",), extra=extra, own=True)  # a map's state is dimensionless; time in steps


def variable_attributes(name: str, units: Units, table=None) -> dict:
    """CF attributes of dataset ``name`` (a result, axis or, with ``table=SERIES``, a trace series)."""
    table = FIELDS if table is None else table
    if units.own and name not in table:  # a map's parameter, even one named like an RFPT one (Henon's a, b)
        long_name, unit = units.extra.get(name, (name.replace("_", " "), None))
        return {"long_name": long_name, **({"units": unit} if unit else {})}
    if name in table:
        long_name, role = table[name]
    elif name in PARAMETERS:
        long_name, role = PARAMETERS[name]
    elif name in units.extra:
        long_name, unit = units.extra[name]
        return {"long_name": long_name, **({"units": unit} if unit else {})}
    else:
        return {"long_name": name.replace("_", " ")}
    out = {"long_name": MAP_FIELDS.get(name, long_name) if units.own else long_name}
    unit = units.resolve(role)
    if unit:
        out["units"] = unit
    else:
        listed = units.by_component(role)
        if listed:
            out["units_by_output" if role != "input" else "units_by_input"] = listed
    if name == "regime":
        out.update(regime_flags())
    if name.startswith("frozen"):
        out.update(flag_values=np.array([0, 1], np.int8), flag_meanings="running frozen")
    return out


def regime_flags() -> dict:
    """CF flag attributes of ``regime`` (besides its JSON ``codes``)."""
    return {"flag_values": REGIME_FLAG_VALUES, "flag_meanings": REGIME_FLAG_MEANINGS}


def write_attributes(ds, attrs: dict) -> None:
    for k, v in attrs.items():
        ds.attrs[k] = v


def dimension_only(ds) -> None:
    """Make an h5py dataset a netCDF dimension without a variable (hidden from xarray)."""
    ds.make_scale(f"{DIMENSION_ONLY}{ds.shape[0]:10d}")


def units_json(units: Units) -> dict[str, str]:
    """Group attributes of ``traces``: the units of time and of each output, response and input."""
    return {
        "time_units": units.time or "",
        "output_units": json.dumps(list(units.outputs)),
        "response_units": json.dumps(list(units.responses)),
        "input_units": json.dumps(list(units.inputs)),
    }

"""mkdocs hooks: pages generated at build time, so they cannot go stale.

* ``reference/config.md``: every config section and key (type, default, constraint, description)
  read from the pydantic models (``rfpt_jax.config.schema``, ``rfpt_jax.config.closedloop``,
  ``rfpt_jax.controllers.signal_config`` and every registered plant's ``Config``). A key of a
  core section without a description (in its ``Field`` or in ``docs/reference/config_keys.yaml``)
  and a described key that no longer exists are build warnings (errors under ``--strict``).
* ``notebooks/<name>.md``: the jupytext percent notebooks rendered as pages, not executed.
* ``changelog.md``: ``CHANGELOG.md`` of the repository.
"""

from __future__ import annotations

import logging
import re
import typing
from pathlib import Path

import yaml
from mkdocs.structure.files import File

log = logging.getLogger("mkdocs.hooks.rfpt")
ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"
KEYS_FILE = Path(__file__).resolve().parent / "reference" / "config_keys.yaml"


# ---------------------------------------------------------------------------------------------
# configuration reference


def _type_name(annotation) -> str:
    """A readable type: ``float``, ``int | list[int]``, ``one of "siso", "mimo"``."""
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin is typing.Annotated:
        return _type_name(args[0])
    if origin is typing.Literal:
        return "one of " + ", ".join(f"`{a}`" for a in args)
    if origin is typing.Union or str(origin) == "<class 'types.UnionType'>":
        names = [_type_name(a) for a in args if a is not type(None)]
        return " or ".join(names)
    if origin in (list, tuple, dict):
        inner = ", ".join(_type_name(a) for a in args if a is not Ellipsis)
        return f"{origin.__name__}[{inner}]" if inner else origin.__name__
    if isinstance(annotation, type):
        if hasattr(annotation, "model_fields"):
            anchor = _ANCHORS.get(annotation.__name__)
            return f"[{annotation.__name__}](#{anchor})" if anchor else annotation.__name__
        return annotation.__name__
    return str(annotation).replace("typing.", "")


def _anchor(name: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-")


_ANCHORS: dict[str, str] = {}  #: model class name -> anchor of its section on the reference page


_BOUNDS = {"gt": ">", "ge": ">=", "lt": "<", "le": "<=", "min_length": "length >=", "max_length": "length <="}


def _constraint(field) -> str:
    parts = []
    for meta in field.metadata:
        for attr, sign in _BOUNDS.items():
            value = getattr(meta, attr, None)
            if value is not None:
                parts.append(f"{sign} {value:g}" if isinstance(value, float) else f"{sign} {value}")
        func = getattr(meta, "func", None)
        if func is not None and func.__name__ == "_nonzero":
            parts.append("!= 0")
    for arg in typing.get_args(field.annotation):  # NonZero inside Optional[...]
        for meta in typing.get_args(arg)[1:] if typing.get_origin(arg) is typing.Annotated else ():
            func = getattr(meta, "func", None)
            if func is not None and func.__name__ == "_nonzero":
                parts.append("!= 0")
    return ", ".join(parts)


def _default(field) -> str:
    if field.is_required():
        return "**required**"
    value = field.get_default(call_default_factory=True)
    if value is None:
        return "none"
    if hasattr(value, "model_dump"):
        value = value.model_dump(exclude_defaults=True) or {}
    return f"`{yaml.safe_dump(value, default_flow_style=True).strip().removesuffix('...').strip()}`"


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


PLANT_COMMON = ("name", "module", "q0", "qd0", "x0", "pose0")  #: plant keys described once for every plant


def _model_table(model, section: str, notes: dict, required_descriptions: bool) -> list[str]:
    rows = ["| key | type | default | constraint | description |", "|---|---|---|---|---|"]
    for key, field in model.model_fields.items():
        description = field.description or notes.get(f"{section}.{key}", "")
        if not description and section.startswith("plant.") and key in PLANT_COMMON:
            description = notes.get(f"plant.{key}", "")
        if not description and required_descriptions:
            log.warning(f"config reference: {section}.{key} has no description (add it to {KEYS_FILE.name})")
        rows.append(
            f"| `{field.alias or key}` | {_cell(_type_name(field.annotation))} | {_cell(_default(field))} "
            f"| {_cell(_constraint(field))} | {_cell(description)} |"
        )
    return rows


def _doc(model) -> str:
    return " ".join((model.__doc__ or "").split()).replace("``", "`")


def config_reference() -> str:
    from rfpt_jax.config import closedloop, curves, schema
    from rfpt_jax.controllers import signal_config
    from rfpt_jax.plants.registry import PLANTS

    notes = yaml.safe_load(KEYS_FILE.read_text()) or {}
    core = {
        "controller": schema.ControllerConfig,
        "run": schema.RunConfig,
        "classify": schema.ClassifyConfig,
        "refine": schema.RefineConfig,
        "curves": curves.CurveRequest,
        "simulation": closedloop.SimulationConfig,
        "kinematics": closedloop.KinematicsConfig,
        "tuning": closedloop.TuningConfig,
        "Range": schema.Range,
        "NominalConfig": signal_config.NominalConfig,
        "Sine": signal_config.Sine,
        "Spline": signal_config.Spline,
    }
    known = {f"{s}.{k}" for s, m in core.items() for k in [*m.model_fields, "__doc__"]}
    known |= {f"top.{k}" for k in schema.SweepConfig.model_fields}
    known |= {f"plant.{k}" for k in PLANT_COMMON}
    known |= {f"plant.{n}.{k}" for n, m in PLANTS.items() for k in m.Config.model_fields}
    for key in notes:
        if key not in known:
            log.warning(f"config reference: {KEYS_FILE.name} describes {key!r}, which no model has")

    _ANCHORS.update({model.__name__: _anchor(section) for section, model in core.items()})
    out = [
        "# Configuration reference",
        "",
        "Generated from the pydantic models when the documentation is built "
        "(`rfpt_jax/config/schema.py`, `rfpt_jax/config/closedloop.py`, "
        "`rfpt_jax/controllers/signal_config.py` and each plant's `Config`), so it always matches the "
        "code. Every value must be finite and unknown keys are errors. A grid axis value is checked "
        "against the same constraint as the key it overrides.",
        "",
        "## Top level",
        "",
        *_model_table(schema.SweepConfig, "top", notes, True),
        "",
    ]
    titles = {
        "controller": "`controller:`",
        "run": "`run:`",
        "classify": "`classify:`",
        "refine": "`refine:`",
        "curves": "`curves:` entries",
        "simulation": "`simulation:` (closed-loop plants)",
        "kinematics": "`kinematics:` (closed-loop plants)",
        "tuning": "`tuning:` (closed-loop plants)",
        "Range": "Grid ranges",
        "NominalConfig": "Nominal signals",
        "Sine": "Sine terms",
        "Spline": "Spline terms",
    }
    for section, model in core.items():
        title = titles.get(section, section)
        doc = _doc(model) or notes.get(f"{section}.__doc__", "")
        if not doc:
            log.warning(
                f"config reference: section {section} has no docstring (add {section}.__doc__ to {KEYS_FILE.name})"
            )
        out += [f"## {title} {{#{_anchor(section)}}}", "", doc, "", *_model_table(model, section, notes, True), ""]
    out += [
        "## `plant:`",
        "",
        "`plant.name` picks a registered plant (`plant.module: path.py` loads your own, see "
        "[Your own plant](../guide/own-plant.md)); the other keys are that plant's parameters. "
        "Scalar parameters can be grid axes.",
        "",
    ]
    for name, module in PLANTS.items():
        model = module.Config
        out += [
            f"### `{name}` {{#plant-{name}}}",
            "",
            _doc(model) + f" See [the {name} page](../plants/{name}.md).",
            "",
            *_model_table(model, f"plant.{name}", notes, True),
            "",
        ]
    return "\n".join(out)


# ---------------------------------------------------------------------------------------------
# notebooks


def notebook_markdown(path: Path) -> str:
    """A jupytext percent file as Markdown: markdown cells as text, code cells as Python blocks."""
    import jupytext

    notebook = jupytext.read(path)
    note = (
        f"*Rendered from `notebooks/{path.name}` without running it; run it with Jupyter and jupytext "
        f"(`jupytext --to ipynb notebooks/{path.name}`).*"
    )
    parts = []
    for cell in notebook.cells:
        if cell.cell_type == "markdown":
            parts += [cell.source, ""]
        elif cell.cell_type == "code" and cell.source.strip():
            parts += ["```python", cell.source, "```", ""]
    lines = "\n".join(parts).splitlines()
    heading = next((i for i, line in enumerate(lines) if line.startswith("# ")), None)
    if heading is None:
        lines = [f"# {path.stem}", "", note, "", *lines]
    else:
        lines[heading + 1 : heading + 1] = ["", note, ""]
    return "\n".join(lines) + "\n"


def notebook_pages() -> dict[str, str]:
    return {f"notebooks/{p.stem}.md": notebook_markdown(p) for p in sorted(NOTEBOOKS.glob("*.py"))}


# ---------------------------------------------------------------------------------------------
# hooks


def on_files(files, config):
    pages = {"reference/config.md": config_reference(), "changelog.md": (ROOT / "CHANGELOG.md").read_text()}
    pages.update(notebook_pages())
    for uri, content in pages.items():
        files.append(File.generated(config, uri, content=content))
    return files

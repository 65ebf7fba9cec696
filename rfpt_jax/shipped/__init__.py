"""The configs and examples shipped with the package, found with :mod:`importlib.resources`.

The repository's top-level ``configs/`` and ``examples/`` are installed as the subpackages
``rfpt_jax.shipped.configs`` and ``rfpt_jax.shipped.examples`` (``setup.py``; an editable install
maps the names onto the two folders), so an installed package has them wherever it runs. A
shipped config is named by its file's stem (``affine`` for ``configs/affine.yaml``); a config that
names a module file (``module: ./duffing.py``, in any section) brings that file along.

Bottom layer: imports nothing of rfpt_jax.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Optional

import yaml

FOLDERS = ("configs", "examples")  #: subpackages of rfpt_jax.shipped, in listing order
_SECTION = re.compile(r"\bthesis (?:sections? )?(\d+(?:\.\d+)+(?:(?: ?/ ?|-|, | and )\d+(?:\.\d+)+)*)", re.IGNORECASE)


@dataclass(frozen=True)
class Shipped:
    """One shipped config: ``name`` (``rfpt-sweep init NAME``), its ``folder`` (``configs`` or
    ``examples``), ``files`` (the config's file name first, then the module files it names),
    ``model`` (the plant's name, or the module file a section names), ``section`` (the thesis
    section its header names, ``""`` if none), ``axes`` ((grid axis, number of values) pairs) and
    ``output`` (its result file, relative to the directory the sweep runs in)."""

    name: str
    folder: str
    files: tuple[str, ...]
    model: str
    section: str
    axes: tuple[tuple[str, int], ...]
    output: str

    @property
    def points(self) -> int:
        """Grid points (a grid without axes is one point)."""
        return math.prod(count for _, count in self.axes)

    def read(self, file: str) -> bytes:
        """The bytes of ``file`` (one of :attr:`files`)."""
        return (resources.files(f"{__name__}.{self.folder}") / file).read_bytes()


def shipped_configs() -> dict[str, Shipped]:
    """Every shipped config by name, ``configs/`` first, each folder sorted (the first of two
    configs with the same stem wins; the tests keep stems unique)."""
    found: dict[str, Shipped] = {}
    for folder in FOLDERS:
        try:
            root = resources.files(f"{__name__}.{folder}")
        except ModuleNotFoundError:  # a source tree on sys.path without an install
            continue
        for entry in sorted(root.iterdir(), key=lambda e: e.name):
            if entry.name.endswith(".yaml") and entry.is_file():
                found.setdefault(entry.name[: -len(".yaml")], _describe(folder, entry.name, entry.read_text("utf-8")))
    return found


def suggestion(path: str) -> Optional[str]:
    """The name of the shipped config a missing config path ``path`` names (``configs/tora.yaml``,
    ``tora.yaml`` or ``tora`` -> ``"tora"``), else ``None``."""
    base = path.replace("\\", "/").rsplit("/", 1)[-1]
    stem = base[: -len(".yaml")] if base.endswith(".yaml") else base
    return stem if stem and "." not in stem and stem in shipped_configs() else None


class InitRefused(ValueError):
    """:func:`write_config` refused: an unknown name, a file it would overwrite, a directory it
    cannot make (the message is one line)."""


def write_config(name: str, directory: str | Path = ".", force: bool = False) -> tuple[Shipped, list[Path]]:
    """Write the shipped config ``name`` (and the module files it names) into ``directory``
    (made if missing); returns it and the paths written. Refuses (:class:`InitRefused`) an
    unknown name, and files that exist unless ``force``; writes nothing when it refuses."""
    configs = shipped_configs()
    shipped = configs.get(name[: -len(".yaml")] if name.endswith(".yaml") else name)
    if shipped is None:
        close = difflib.get_close_matches(name, configs, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise InitRefused(
            f"unknown shipped config {name!r}{hint} (allowed: {', '.join(configs)}; rfpt-sweep list describes them)"
        )
    directory = Path(directory)
    targets = [directory / file for file in shipped.files]
    existing = [str(t) for t in targets if t.exists()]
    if existing and not force:
        raise InitRefused(f"{', '.join(existing)} exist{'s' * (len(existing) == 1)}: not overwritten (add --force)")
    if directory.exists() and not directory.is_dir():
        raise InitRefused(f"{str(directory)!r} is not a directory")
    try:
        directory.mkdir(parents=True, exist_ok=True)
        for file, target in zip(shipped.files, targets):
            target.write_bytes(shipped.read(file))
    except OSError as e:
        raise InitRefused(f"{e.filename or directory}: {e.strerror or e}") from None
    return shipped, targets


def _describe(folder: str, file: str, text: str) -> Shipped:
    name = file[: -len(".yaml")]
    raw = _mapping(yaml.safe_load(text))
    modules = _module_files(raw)
    plant = _mapping(raw.get("plant"))
    named = [f"{key} module {files[0]}" for key, value in raw.items() if (files := _module_files(value))]
    model = str(plant.get("name") or (named[0] if named else "-"))
    header = " ".join(line.lstrip("# ") for line in text.splitlines() if line.startswith("#"))
    section = _SECTION.search(header)
    axes = tuple((str(axis), _count(values)) for axis, values in _mapping(raw.get("grid")).items())
    output = raw.get("output")
    output = output.get("path") if isinstance(output, dict) else output
    return Shipped(
        name,
        folder,
        (file, *modules),
        model,
        section.group(1) if section else "",
        axes,
        str(output or f"sweeps/{name}.h5"),
    )


def _mapping(value: Any) -> dict:
    return value if isinstance(value, dict) else {}


def _module_files(node: Any) -> list[str]:
    """The module files (``./name.py`` beside the config) a config's sections name as ``module``."""
    if isinstance(node, list):
        return [f for item in node for f in _module_files(item)]
    if not isinstance(node, dict):
        return []
    out = []
    for key, value in node.items():
        if key == "module" and isinstance(value, str) and value.endswith(".py"):
            name = value[2:] if value.startswith("./") else value
            if "/" not in name:
                out.append(name)
        else:
            out += _module_files(value)
    return list(dict.fromkeys(out))


def _count(values: Any) -> int:
    """Values of one grid axis: a list, or ``{linspace|logspace: [start, stop, n]}``."""
    if isinstance(values, list):
        return len(values)
    spec = next(iter(values.values()), None) if isinstance(values, dict) else None
    return int(spec[2]) if isinstance(spec, list) and len(spec) == 3 else 0

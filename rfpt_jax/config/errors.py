"""Config errors: :class:`ConfigError` holds one line per problem, ``field.path: message (line N)``,
with the line of the YAML document where the field is written."""

from __future__ import annotations

import yaml
from pydantic import ValidationError


class ConfigError(ValueError):
    """Invalid configuration; ``problems`` holds one human-readable line per problem."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("; ".join(self.problems))


class UserCodeError(ConfigError):
    """A user's module (``plant.module``) is wrong: one line naming the file, the line, the hook,
    what went wrong and what to do (:mod:`rfpt_jax.config.userhooks`)."""

    def __init__(self, line: str, *, path=None, hook: str = "", lineno=None):
        super().__init__([line])
        self.path, self.hook, self.lineno = path, hook, lineno


def line_map(text: str) -> dict[tuple, int]:
    """Map each key path of the YAML document to its 1-based line."""
    lines: dict[tuple, int] = {}

    def walk(node, path):
        lines.setdefault(path, node.start_mark.line + 1)
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                key = (*path, k.value)
                lines[key] = k.start_mark.line + 1
                walk(v, key)
        elif isinstance(node, yaml.SequenceNode):
            for i, v in enumerate(node.value):
                walk(v, (*path, i))

    try:
        root = yaml.compose(text)
        if root is not None:
            walk(root, ())
    except Exception:  # line numbers are a courtesy: never fail on them (e.g. unhashable keys)
        pass
    return lines


def line_for(lines: dict[tuple, int], loc) -> str:
    """`` (line N)`` of the nearest written ancestor of key path ``loc``, or ``""``."""
    loc = tuple(loc)
    while loc and loc not in lines:
        loc = loc[:-1]
    return f" (line {lines[loc]})" if loc in lines else ""


def format_loc(loc) -> str:
    """``a.b.c``; keys that are not plain printable words are shown quoted (one line always)."""

    def part(x):
        x = str(x)
        return x if x and x.isprintable() and not any(ch.isspace() for ch in x) else repr(x)

    text = ""
    for i, x in enumerate(loc):
        if isinstance(x, int) and i > 0 and loc[i - 1] in INDEXED:
            text += f"[{x}]"  # curves[1].along
        else:
            text += ("." if text else "") + part(x)
    return text or "<config>"


#: list sections whose entries are named ``section[i]`` in problems
INDEXED = ("curves",)


#: pydantic's names of union members, left out of reported locations
_UNION_TAGS = {"range", "values", "float", "int", "list[float]", "list[list[float]]", "output-path", "output-mapping"}


def short_repr(value, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def pydantic_problems(err: ValidationError, prefix: tuple, lines: dict[tuple, int]) -> list[str]:
    """One line per problem location: ``path: message (got value) (line N)``."""
    out, seen = [], set()
    for e in err.errors():
        loc = prefix + tuple(x for x in e["loc"] if x not in _UNION_TAGS)
        msg = e["msg"].removeprefix("Value error, ")
        got = e.get("input")
        for kind in ("linspace", "logspace"):
            if kind in loc:  # a malformed range: report the range, not its element
                loc = loc[: loc.index(kind) + 1]
                msg = "expected [start, stop, n] with numbers and an integer n"
                got = None
        if e["type"] == "extra_forbidden":
            msg, got = "unknown key", None
        elif e["type"] == "model_type" and (e.get("ctx") or {}).get("class_name") == "Range":
            msg = "expected a list of values, {linspace: [start, stop, n]} or {logspace: [log10 start, log10 stop, n]}"
        elif e["type"] == "model_type" and (e.get("ctx") or {}).get("class_name") == "OutputConfig":
            msg = "expected a file path, or {path: FILE, fields: [regime, ...]}"
        elif e["type"] == "model_type":  # a section given as a scalar or a list
            msg = "expected a section (a mapping of keys to values)"
        elif e["type"] == "dict_type" and loc == ("grid",):
            msg = "expected a mapping of grid axes to their values, e.g. {A_c: [0.1, 0.2]} ({} for one point)"
        elif e["type"] == "literal_error":
            msg, got = f"got {got!r}; allowed: {e['ctx']['expected']}", None
        elif e["type"] == "missing":
            got = None
        if loc in seen:
            continue
        seen.add(loc)
        shown = f" (got {short_repr(got)})" if got is not None and not isinstance(got, dict) else ""
        out.append(f"{format_loc(loc)}: {msg}{shown}{line_for(lines, loc)}")
    return out

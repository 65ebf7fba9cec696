"""Reading the closed-loop traces of a result file (group ``traces``; layout in
:mod:`rfpt_jax.sweep.traces`)."""

from __future__ import annotations

import numpy as np


def read_trace(path, index: int = 0) -> dict[str, np.ndarray]:
    """The series of ``traces/<index>`` of a result file (the adaptive run and ``*_baseline``),
    with its axis values (group attributes) under ``"point"``. ``KeyError`` if there is no such
    trace; :class:`rfpt_jax.io.storage.ResultFileError` (one line) for an unreadable file."""
    from rfpt_jax.io.storage import open_result

    with open_result(path) as f:
        if f"traces/{index}" not in f:
            missing = f"{path} has no trace {index} (traces: {', '.join(f.get('traces', {})) or 'none'})"
        else:
            missing, g = "", f[f"traces/{index}"]
            out = {k: v[()] for k, v in g.items()}
            out["point"] = {k: float(v) for k, v in g.attrs.items() if k not in ("params", "grid_index")}
    if missing:
        raise KeyError(missing)
    return out

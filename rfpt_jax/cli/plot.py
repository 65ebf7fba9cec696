"""``rfpt-plot KIND FILE.h5 [options] -o out.png``: figures of rfpt-sweep result files.

Kinds: ``regime``, ``lyapunov`` (maps over two axes), ``bifurcation`` (tail iterates against one
axis), ``attractor`` (the tail of one point), ``trace`` (closed-loop time series). Axes not
plotted and not given with ``--select`` are fixed at their first value (a note on stderr says so).
"""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from rfpt_jax.cli.sweep import fail

app = typer.Typer(add_completion=False, pretty_exceptions_enable=False, help=__doc__, no_args_is_help=True)
PROG = "rfpt-plot"

FILE = typer.Argument(..., help="result file written by rfpt-sweep")
OUT = typer.Option(None, "--out", "-o", help="PNG to write (default: <file stem>_<kind>.png next to FILE)")
SELECT = typer.Option(
    [], "--select", "-s", help="fix other axes, e.g. --select Lam=0.9 or K_c=-6,B_c=1 (nearest value)"
)
POINT = typer.Option([], "--point", "-p", help="grid point, e.g. --point A_c=2,K_c=-6 (nearest values)")
DPI = typer.Option(150, help="resolution of the PNG")


def _run(kind: str, file: Path, out: Optional[Path], dpi: int, draw, plotted=None, select=None):
    """Parse, note unselected axes, draw, save; every user error becomes one line, exit 2."""
    import matplotlib

    matplotlib.use("Agg")
    from rfpt_jax import plot

    try:
        sel = plot.parse_assignments(select)
        if plotted is not None:
            data = plot.load(file)
            _, notes = plot.select_indices(data, [p for p in plotted(data) if p], sel)
            for n in notes:
                typer.echo(f"{PROG}: note: {n}", err=True)
        else:
            data = file  # type: ignore[assignment]
        fig = draw(data, sel)
    except plot.PlotError as e:
        fail([str(e)], PROG)
    path = out or file.with_name(f"{file.stem}_{kind}.png")
    try:
        fig.savefig(path, dpi=dpi)
    except OSError as e:
        fail([f"cannot write {str(path)!r}: {e.strerror or e}"], PROG)
    typer.echo(str(path))


def map_axes(x, y):
    def plotted(data):
        from rfpt_jax.plot import map_axes as resolve

        return list(resolve(data, x, y))

    return plotted


@app.command()
def regime(
    file: Path = FILE,
    x: Optional[str] = typer.Option(None, help="horizontal axis (default: first grid axis)"),
    y: Optional[str] = typer.Option(None, help="vertical axis (default: next grid axis)"),
    select: List[str] = SELECT,
    out: Optional[Path] = OUT,
    dpi: int = DPI,
    level: Optional[int] = typer.Option(None, help="refinement level (default: the finest in the file; 0: coarse)"),
):
    """Regime map over two axes (categorical colours, legend naming the six regimes); the finest
    refined map where the sweep used refine:."""
    from rfpt_jax.plot.figures import regime_map

    _run("regime", file, out, dpi, lambda d, s: regime_map(d, x, y, s, level), map_axes(x, y), select)


@app.command()
def lyapunov(
    file: Path = FILE,
    x: Optional[str] = typer.Option(None, help="horizontal axis"),
    y: Optional[str] = typer.Option(None, help="vertical axis"),
    select: List[str] = SELECT,
    out: Optional[Path] = OUT,
    dpi: int = DPI,
):
    """Largest Lyapunov exponent over two axes (diverging colours centred on 0)."""
    from rfpt_jax.plot.figures import lyapunov_map

    _run("lyapunov", file, out, dpi, lambda d, s: lyapunov_map(d, x, y, s), map_axes(x, y), select)


@app.command()
def bifurcation(
    file: Path = FILE,
    x: Optional[str] = typer.Option(None, help="parameter axis (default: first grid axis)"),
    select: List[str] = SELECT,
    component: int = typer.Option(0, help="component of vector r"),
    out: Optional[Path] = OUT,
    dpi: int = DPI,
):
    """Tail iterates against one axis coloured by regime, exponent underneath (needs run.store_tail)."""
    from rfpt_jax.plot.figures import bifurcation_diagram

    _run(
        "bifurcation",
        file,
        out,
        dpi,
        lambda d, s: bifurcation_diagram(d, x, s, component),
        lambda d: [x or next(iter(d.axes), None)],
        select,
    )


@app.command()
def attractor(file: Path = FILE, point: List[str] = POINT, out: Optional[Path] = OUT, dpi: int = DPI):
    """The tail of one point: r[0] vs r[1], or r_{n+1} vs r_n for scalar r (needs run.store_tail)."""
    from rfpt_jax.plot.figures import attractor as draw

    _run("attractor", file, out, dpi, lambda d, s: draw(d, s), lambda d: [], point)


@app.command()
def trace(
    file: Path = FILE,
    point: List[str] = POINT,
    name: Optional[str] = typer.Option(None, help="trace group name under traces/"),
    out: Optional[Path] = OUT,
    dpi: int = DPI,
):
    """Closed-loop time-series panels of traces/<name>/ (the one nearest to --point)."""
    from rfpt_jax.plot.figures import trace as draw

    _run("trace", file, out, dpi, lambda d, s: draw(d, s, name), None, point)


def _show_warning(message, category, filename, lineno, file=None, line=None):
    typer.echo(f"{PROG}: warning: {message}", err=True)


def main():
    import warnings

    warnings.showwarning = _show_warning  # one line per warning (e.g. an incomplete result file)
    app(prog_name=PROG)


if __name__ == "__main__":
    main()

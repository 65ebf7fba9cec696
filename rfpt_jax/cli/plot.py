"""``rfpt-plot KIND FILE.h5 [options] -o out.png``: figures of rfpt-sweep result files.

Kinds: ``regime``, ``lyapunov`` (maps over two axes), ``bifurcation`` (tail iterates against one
axis), ``attractor`` (the tail of one point), ``trace`` (closed-loop time series), ``curves``
(continued curves: one- and two-parameter diagrams); ``--curves`` draws a file's continued curves
over its maps and orbit diagram. Axes not
plotted and not given with ``--select`` are fixed at their first value (a note on stderr says so);
a selected value must be a grid value unless ``--nearest`` is given. Reading and drawing never
import JAX.
"""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from rfpt_jax.cli.sweep import fail, version_option

HELP = """Figures of rfpt-sweep result files, written as PNG.

Kinds: regime and lyapunov (maps over two axes), bifurcation (tail iterates against one axis),
attractor (the tail of one point), trace (closed-loop time series), curves (continued curves:
one- and two-parameter diagrams; --curves draws them over the maps and the orbit diagram). Axes that are not plotted
and not given with --select are fixed at their first value (a note on stderr says so); a
selected value must be a grid value unless --nearest is given."""

app = typer.Typer(
    add_completion=True, pretty_exceptions_enable=False, help=HELP, no_args_is_help=True, rich_markup_mode=None
)
PROG = "rfpt-plot"

FILE = typer.Argument(..., help="result file written by rfpt-sweep", metavar="FILE")
OUT = typer.Option(
    None, "--out", "-o", metavar="PNG", help="PNG to write (default: FILE's stem + _KIND.png next to FILE)"
)
SELECT = typer.Option(
    [], "--select", "-s", metavar="AXIS=VALUE", help="fix other axes at grid values, e.g. --select Lam=0.9,K_c=-6"
)
POINT = typer.Option([], "--point", "-p", metavar="AXIS=VALUE", help="grid point, e.g. --point A_c=2,K_c=-6")
NEAREST = typer.Option(False, "--nearest", help="snap --select/--point values to the nearest grid value")
DPI = typer.Option(150, metavar="N", help="resolution of the PNG (1 to 1200)")
CURVES = typer.Option(False, "--curves", help="draw the file's continued curves and labelled special points over it")


@app.callback()
def _main(version: bool = version_option(PROG)):
    """Figures of rfpt-sweep result files."""


#: the resolutions ``--dpi`` accepts
DPI_RANGE = (1, 1200)


def _run(
    kind: str, file: Path, out: Optional[Path], dpi: int, draw, plotted=None, select=None, nearest=False, tail=False
):
    """Parse, check (``tail``: the figure needs the file's ``tail``), note unselected axes, draw,
    save; every user error becomes one line, exit 2."""
    if not DPI_RANGE[0] <= dpi <= DPI_RANGE[1]:
        fail([f"--dpi: got {dpi}; allowed: {DPI_RANGE[0]} to {DPI_RANGE[1]}"], PROG)
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backend_bases import FigureCanvasBase

    from rfpt_jax import plot

    formats = FigureCanvasBase.get_supported_filetypes()
    if out is not None and out.suffix and out.suffix[1:].lower() not in formats:
        fail(
            [f"-o: {str(out)!r} names the image format {out.suffix[1:]!r}; allowed: {', '.join(sorted(formats))}"], PROG
        )
    try:
        sel = plot.parse_assignments(select)
        if plotted is not None:
            data = plot.load(file)
            if tail:
                data.need_tail()
            _, notes = plot.select_indices(data, [p for p in plotted(data) if p], sel, nearest)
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
    x: Optional[str] = typer.Option(None, metavar="AXIS", help="horizontal axis (default: first grid axis)"),
    y: Optional[str] = typer.Option(None, metavar="AXIS", help="vertical axis (default: next grid axis)"),
    select: List[str] = SELECT,
    nearest: bool = NEAREST,
    out: Optional[Path] = OUT,
    dpi: int = DPI,
    level: Optional[int] = typer.Option(
        None, metavar="K", help="refinement level (default: the finest in the file; 0: coarse)"
    ),
    curves: bool = CURVES,
):
    """Regime map over two axes (categorical colours, legend naming the six regimes); the finest
    refined map where the sweep used refine:; --curves: the continued curves over it."""
    from rfpt_jax.plot import regime_map

    draw = lambda d, s: regime_map(d, x, y, s, level, nearest, curves=curves)  # noqa: E731
    _run("regime", file, out, dpi, draw, map_axes(x, y), select, nearest)


@app.command()
def lyapunov(
    file: Path = FILE,
    x: Optional[str] = typer.Option(None, metavar="AXIS", help="horizontal axis"),
    y: Optional[str] = typer.Option(None, metavar="AXIS", help="vertical axis"),
    select: List[str] = SELECT,
    nearest: bool = NEAREST,
    out: Optional[Path] = OUT,
    dpi: int = DPI,
    curves: bool = CURVES,
):
    """Largest Lyapunov exponent over two axes (two-slope colours centred on 0, range from
    percentiles of the bounded points); --curves: the continued curves over it."""
    from rfpt_jax.plot import lyapunov_map

    draw = lambda d, s: lyapunov_map(d, x, y, s, nearest, curves=curves)  # noqa: E731
    _run("lyapunov", file, out, dpi, draw, map_axes(x, y), select, nearest)


@app.command()
def bifurcation(
    file: Path = FILE,
    x: Optional[str] = typer.Option(None, metavar="AXIS", help="parameter axis (default: first grid axis)"),
    select: List[str] = SELECT,
    nearest: bool = NEAREST,
    component: int = typer.Option(0, metavar="I", help="component of vector r"),
    out: Optional[Path] = OUT,
    dpi: int = DPI,
    curves: bool = typer.Option(False, "--curves", help="draw the continued branches along the axis over it"),
):
    """Tail iterates against one axis coloured by regime, exponent underneath (needs
    run.store_tail); --curves: the continued cycles over it (stable solid, unstable dashed)."""
    from rfpt_jax.plot import bifurcation_diagram

    _run(
        "bifurcation",
        file,
        out,
        dpi,
        lambda d, s: bifurcation_diagram(d, x, s, component, nearest=nearest, curves=curves),
        lambda d: [x or next(iter(d.axes), None)],
        select,
        nearest,
        tail=True,
    )


@app.command()
def attractor(
    file: Path = FILE, point: List[str] = POINT, nearest: bool = NEAREST, out: Optional[Path] = OUT, dpi: int = DPI
):
    """The tail of one point: r[0] vs r[1], or r_(n+1) vs r_n for scalar r (needs run.store_tail)."""
    from rfpt_jax.plot import attractor as draw

    _run("attractor", file, out, dpi, lambda d, s: draw(d, s, nearest=nearest), lambda d: [], point, nearest, tail=True)


@app.command()
def trace(
    file: Path = FILE,
    point: List[str] = POINT,
    name: Optional[str] = typer.Option(None, metavar="NAME", help="trace group name under traces/"),
    panels: Optional[str] = typer.Option(
        None,
        metavar="P1,P2,...",
        help="panels in order, e.g. 'trajectory,tracking error,state' (others: non-adaptive response, "
        "non-adaptive force, tuning observer, diverged (frozen), or a dataset name)",
    ),
    out: Optional[Path] = OUT,
    dpi: int = DPI,
):
    """Closed-loop time series of traces/NAME (the one nearest to --point; without either, the
    first whose adaptive run did not diverge, the others listed on stderr)."""
    from rfpt_jax.plot import choose_trace
    from rfpt_jax.plot import trace as draw

    chosen_panels = tuple(p.strip() for p in panels.split(",") if p.strip()) if panels else None

    def run(d, s):
        chosen, notes = choose_trace(d, s, name)
        for n in notes:
            typer.echo(f"{PROG}: note: {n}", err=True)
        return draw(d, None, chosen, panels=chosen_panels)

    _run("trace", file, out, dpi, run, None, point)


@app.command("curves")
def curves_(
    file: Path = FILE,
    x: Optional[str] = typer.Option(
        None, metavar="PARAM", help="only the diagrams along PARAM (and the planes it is first in)"
    ),
    y: Optional[str] = typer.Option(None, metavar="PARAM", help="with --x: the two-parameter diagram of (x, y)"),
    component: int = typer.Option(0, metavar="I", help="state component of the one-parameter diagrams"),
    out: Optional[Path] = OUT,
    dpi: int = DPI,
):
    """Continued curves: one-parameter diagrams (state against parameter, stable solid, unstable
    dashed, special points labelled) and two-parameter diagrams (LP, PD, NS curves); the file's
    config needs a curves: section."""
    from rfpt_jax.plot import curves as draw

    _run("curves", file, out, dpi, lambda d, s: draw(d, x, y, component), None, [])


def _show_warning(message, category, filename, lineno, file=None, line=None):
    typer.echo(f"{PROG}: warning: {message}", err=True)


def main():
    import warnings

    warnings.showwarning = _show_warning  # one line per warning (e.g. an incomplete result file)
    app(prog_name=PROG)


if __name__ == "__main__":
    main()

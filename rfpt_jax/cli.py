"""``rfpt-sweep CONFIG [--out PATH] [--set KEY=VALUE ...] [--resume] [--force]``: run a parameter sweep.

Exit codes: 0 done (or already complete), 2 bad input or refused output file (one line per
problem on stderr, no traceback unless ``--debug``), 130/143 interrupted by SIGINT/SIGTERM (the
finished chunks are kept; the message says how to ``--resume``), 1 internal error.
"""

from __future__ import annotations

import errno
import shlex
import signal
import warnings
from pathlib import Path
from typing import List, Optional

import typer

app = typer.Typer(add_completion=False, pretty_exceptions_enable=False, help=__doc__)


def fail(problems, prog: str = "rfpt-sweep") -> None:
    for p in problems:
        typer.echo(f"{prog}: error: {p}", err=True)
    raise typer.Exit(2)


def _version(value: bool):
    if value:
        from rfpt_jax.storage import package_version

        typer.echo(f"rfpt-sweep {package_version()}")
        raise typer.Exit()


@app.command()
def sweep(
    config: Path = typer.Argument(..., help="YAML sweep config, e.g. configs/affine.yaml"),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="result file (default: config's output, else sweeps/<name>.h5)"),
    set_: List[str] = typer.Option([], "--set", help="override a config value, e.g. --set controller.A_c=0.3"),
    devices: Optional[int] = typer.Option(None, help="number of CPU devices (default: config run.devices, else one per core)"),
    resume: bool = typer.Option(False, "--resume", help="continue an interrupted sweep in the same output file (same config)"),
    force: bool = typer.Option(False, "--force", help="overwrite an existing output file"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress bar"),
    debug: bool = typer.Option(False, "--debug", help="show tracebacks"),
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="print the version"),
):
    """Sweep the grid of CONFIG and write regimes, Lyapunov exponents and attractors to HDF5."""
    from rfpt_jax.config import ConfigError
    from rfpt_jax.runner import Interrupted, SweepRefused

    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            _sweep(config, out, set_, devices, resume, force, quiet)
    except Interrupted as e:
        again = shlex.join(["rfpt-sweep", str(config), *[f"--set={a}" for a in set_], "--out", str(e.path), "--resume"])
        name = signal.Signals(e.signum).name
        typer.echo(f"rfpt-sweep: interrupted by {name}: {e.done} of {e.total} chunks are saved in {e.path}; "
                   f"continue with: {again}", err=True)
        raise typer.Exit(128 + e.signum)
    except KeyboardInterrupt:  # before the sweep started: nothing was written
        typer.echo("rfpt-sweep: interrupted before the sweep started; nothing was written", err=True)
        raise typer.Exit(130)
    except (ConfigError, SweepRefused, OSError, Exception) as e:
        if debug:
            raise
        if isinstance(e, ConfigError):
            fail(e.problems)
        if isinstance(e, SweepRefused):
            fail([str(e)])
        if isinstance(e, OSError):
            where = f"{e.filename}: " if e.filename else ""
            fail([f"{where}{e.strerror or e}" + (" (the partial result can be continued with --resume)"
                                                  if e.errno == errno.ENOSPC else "")])
        typer.echo(f"rfpt-sweep: internal error: {type(e).__name__}: {e} (rerun with --debug for the traceback)", err=True)
        raise typer.Exit(1)


def _sweep(config, out, set_, devices, resume, force, quiet):
    from rfpt_jax.config import load_config
    from rfpt_jax.runner import SweepRefused

    resolved = load_config(config, set_)
    from rfpt_jax.sweep import configure_cpu_devices

    configure_cpu_devices(devices or resolved.cfg.run.devices)
    from rfpt_jax.runner import default_output, sweep_to_file

    path = out or default_output(resolved)
    problem = _check_writable(path)
    if problem:
        raise SweepRefused(problem)
    summary = sweep_to_file(resolved, path, progress=None if quiet else _progress, resume=resume, force=force)
    typer.echo(summary.text())


def _show_warning(message, category, filename, lineno, file=None, line=None):
    typer.echo(f"rfpt-sweep: warning: {message}", err=True)


def _check_writable(path: Path) -> Optional[str]:
    parent = path.parent if str(path.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        return f"output directory {str(parent)!r} cannot be created: {e.strerror}"
    if path.is_dir():
        return f"output {str(path)!r} is a directory"
    import os

    if not os.access(parent, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        return f"output directory {str(parent)!r} is not writable"
    return None


def _progress(total: int, n_chunks: int):
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    console = Console(stderr=True)
    if not console.is_terminal:
        return None
    bar = Progress("sweep", BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(), console=console, transient=True)
    task = bar.add_task("sweep", total=total)
    bar.start()

    def tick(n: int):
        bar.advance(task, n)
        if bar.tasks[0].completed >= total:
            bar.stop()

    return tick


def main():
    app()


if __name__ == "__main__":
    main()

"""``rfpt-sweep CONFIG [--out PATH] [--set KEY=VALUE ...] [--resume] [--force] [--shard I/N] [--dry-run]``: run a parameter sweep.

``rfpt-sweep merge [--virtual] PARTS... -o FILE`` stitches the part files of a sharded sweep into one result
file (:mod:`rfpt_jax.io.parts`); ``rfpt-sweep list`` lists plants, map variants, sigmoids, tuning
rules, kinematic forms and the shipped configs; ``rfpt-sweep info FILE`` describes a result file
(:mod:`rfpt_jax.cli.discover`); ``rfpt-sweep init NAME [DIR]`` writes a shipped config to edit
and run (:mod:`rfpt_jax.shipped`). ``main`` dispatches on the first argument being ``merge``,
``list``, ``info`` or ``init``, so ``rfpt-sweep CONFIG ...`` keeps working as a single command (a
config file named like a subcommand is given as ``./list``).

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

HELP = """Sweep the grid of CONFIG (a YAML file) and write regimes, Lyapunov exponents and
attractors to an HDF5 result file.

Other commands: rfpt-sweep list (plants, variants, sigmoids, tuning rules, kinematic forms,
shipped configs), rfpt-sweep init NAME [DIR] (write a shipped config to edit and run),
rfpt-sweep info FILE (what a result file holds), rfpt-sweep merge PARTS... -o FILE (join the
part files of a sharded sweep). A config file named like a command is given as ./list.

Exit codes: 0 done, 2 bad input (one line per problem), 130/143 interrupted (finished chunks
are kept; continue with --resume), 1 internal error."""

app = typer.Typer(add_completion=True, pretty_exceptions_enable=False, rich_markup_mode=None)
merge_app = typer.Typer(add_completion=False, pretty_exceptions_enable=False, rich_markup_mode=None)
list_app = typer.Typer(add_completion=False, pretty_exceptions_enable=False, rich_markup_mode=None)
info_app = typer.Typer(add_completion=False, pretty_exceptions_enable=False, rich_markup_mode=None)
init_app = typer.Typer(add_completion=False, pretty_exceptions_enable=False, rich_markup_mode=None)
SUBCOMMANDS = {"merge": merge_app, "list": list_app, "info": info_app, "init": init_app}


def fail(problems, prog: str = "rfpt-sweep") -> None:
    for p in problems:
        typer.echo(f"{prog}: error: {p}", err=True)
    raise typer.Exit(2)


def version_option(prog: str):
    """A ``--version`` option printing ``PROG VERSION``."""

    def show(value: bool):
        if value:
            from rfpt_jax.version import package_version

            typer.echo(f"{prog} {package_version()}")
            raise typer.Exit()

    return typer.Option(False, "--version", callback=show, is_eager=True, help="print the version and exit")


@app.command(help=HELP)
def sweep(
    config: Path = typer.Argument(..., help="YAML sweep config, e.g. configs/affine.yaml", metavar="CONFIG"),
    out: Optional[Path] = typer.Option(
        None, "--out", "-o", metavar="PATH", help="result file (default: config's output, else sweeps/NAME.h5)"
    ),
    set_: List[str] = typer.Option(
        [], "--set", metavar="KEY=VALUE", help="override a config value, e.g. --set controller.A_c=0.3"
    ),
    devices: Optional[int] = typer.Option(
        None, metavar="N", help="number of CPU devices (default: config run.devices, else one per core)"
    ),
    resume: bool = typer.Option(
        False, "--resume", help="continue an interrupted sweep in the same output file (same config)"
    ),
    force: bool = typer.Option(False, "--force", help="overwrite an existing output file"),
    shard: Optional[str] = typer.Option(
        None,
        "--shard",
        metavar="I/N",
        help="compute only share I of N (I = 0..N-1) into OUT.part-I-of-N.h5; join with rfpt-sweep merge",
    ),
    coordinator: Optional[str] = typer.Option(
        None,
        "--coordinator",
        metavar="HOST:PORT",
        help="SPMD job: jax.distributed coordinator HOST:PORT ('auto': detect from the cluster environment); each process sweeps its shard, process 0 merges",
    ),
    num_processes: Optional[int] = typer.Option(
        None, "--num-processes", metavar="N", help="SPMD job: number of processes (with --coordinator)"
    ),
    process_id: Optional[int] = typer.Option(
        None, "--process-id", metavar="I", help="SPMD job: this process's id 0..N-1 (with --coordinator)"
    ),
    dry_run: bool = typer.Option(
        False,
        "--dry-run",
        help="print points, chunks, steps, estimated file size and time (from a short probe); write nothing",
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress bar"),
    debug: bool = typer.Option(False, "--debug", help="show tracebacks"),
    version: bool = version_option("rfpt-sweep"),
):
    """Sweep the grid of CONFIG and write regimes, Lyapunov exponents and attractors to HDF5."""
    if dry_run:
        return _dry_run(config, out, set_, devices, debug)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            spmd = (coordinator, num_processes, process_id)
            plan, shard_ids = _validated(config, set_, devices, shard, spmd)  # imports no JAX
            _sweep(plan, shard_ids, (config, out, set_, shard), devices, resume, force, quiet, spmd)
    except typer.Exit:
        raise
    except KeyboardInterrupt:  # before the sweep started: nothing was written
        typer.echo("rfpt-sweep: interrupted before the sweep started; nothing was written", err=True)
        raise typer.Exit(130) from None
    except Exception as e:
        _fail_on(e, debug)


def _fail_on(e: Exception, debug: bool):
    """One line and exit 2 for bad input and OS errors, exit 1 for internal errors."""
    from rfpt_jax.config.errors import ConfigError

    if debug:
        raise
    if isinstance(e, ConfigError):  # before the imports below: a refused config answers without them
        fail(e.problems)
    from rfpt_jax.io.existing import SweepRefused
    from rfpt_jax.io.lock import OutputError
    from rfpt_jax.io.parts import MergeRefused
    from rfpt_jax.io.storage import ResultFileError

    if isinstance(e, (SweepRefused, MergeRefused, OutputError, ResultFileError)):
        fail([str(e)])
    if isinstance(e, OSError):
        where = f"{e.filename}: " if e.filename else ""
        fail(
            [
                f"{where}{e.strerror or e}"
                + (" (the partial result can be continued with --resume)" if e.errno == errno.ENOSPC else "")
            ]
        )
    typer.echo(f"rfpt-sweep: internal error: {type(e).__name__}: {e} (rerun with --debug for the traceback)", err=True)
    raise typer.Exit(1)


def _dry_run(config, out, set_, devices, debug):
    from rfpt_jax.config.schema import load_config

    try:
        resolved = load_config(config, set_, check_code=False)
        _check_devices(devices)
        from rfpt_jax.cli.discover import dry_run_text
        from rfpt_jax.config.userhooks import check_plan
        from rfpt_jax.sweep.driver import configure_cpu_devices, local_devices
        from rfpt_jax.sweep.runner import default_output

        configure_cpu_devices(devices or resolved.devices)
        check_plan(resolved)
        typer.echo(dry_run_text(resolved, out or default_output(resolved), len(local_devices())))
    except Exception as e:
        _fail_on(e, debug)


def _check_devices(devices: Optional[int]) -> None:
    """``--devices``: at least one (as the config's ``run.devices``); ``None``: the default."""
    from rfpt_jax.config.errors import ConfigError
    from rfpt_jax.config.schema import MAX_DEVICES

    if devices is not None and not 1 <= devices <= MAX_DEVICES:
        raise ConfigError([f"--devices: got {devices}; allowed: 1 to {MAX_DEVICES} (default: one per core)"])


def _validated(config, set_, devices, shard_text, spmd):
    """The config's plan and the shard ``(i, n)`` (or ``None``); imports no JAX, so a refused
    config or option answers at once."""
    from rfpt_jax.config.errors import ConfigError
    from rfpt_jax.config.schema import load_config

    plan = load_config(config, set_, check_code=False)  # a user's plant module is checked in _sweep
    _check_devices(devices)
    coordinator, n_proc, proc_id = spmd
    if coordinator is None and (n_proc is not None or proc_id is not None):
        raise ConfigError(["--num-processes/--process-id: only with --coordinator HOST:PORT"])
    if coordinator is not None and shard_text is not None:
        raise ConfigError(["--shard: not with --coordinator (each process computes shard process-id/num-processes)"])
    if shard_text is None:
        return plan, None
    from rfpt_jax.io.parts import parse_shard

    try:
        return plan, parse_shard(shard_text)
    except ValueError as e:
        raise ConfigError([str(e)]) from None


def _sweep(resolved, shard, request, devices, resume, force, quiet, spmd):
    """Run the validated plan ``resolved``; ``request``: ``(config, out, set_, shard_text)`` as
    given (the ``--resume`` hint of an interruption names them)."""
    from rfpt_jax.io.existing import check_existing
    from rfpt_jax.io.lock import output_lock
    from rfpt_jax.io.parts import part_path

    config, out, set_, shard_text = request
    coordinator, n_proc, proc_id = spmd
    final = out or resolved.output
    if coordinator is None:  # a refused output answers before JAX is imported (checked again when sweeping)
        path = part_path(final, shard) if shard else final
        _refuse_unusable(path)
        with output_lock(path):  # also refuses a place where no file can be made
            if not force and path.exists():
                check_existing(path, resolved.config_hash, resume=resume, force=force)

    from rfpt_jax.config.userhooks import check_plan
    from rfpt_jax.sweep.driver import configure_cpu_devices, enable_compilation_cache
    from rfpt_jax.sweep.runner import Interrupted, sweep_to_file

    configure_cpu_devices(devices or resolved.devices)
    enable_compilation_cache()
    if coordinator is not None:
        shard = _initialize_distributed(coordinator, n_proc, proc_id)
        path = part_path(final, shard)
        _refuse_unusable(path)
    check_plan(resolved)  # after the devices are chosen (tracing starts JAX); before anything is written
    try:
        summary = sweep_to_file(
            resolved, path, progress=None if quiet else _progress, resume=resume, force=force, shard=shard
        )
    except Interrupted as e:
        where = ["--shard", shard_text, *(["--out", str(out)] if out else [])] if shard_text else ["--out", str(e.path)]
        again = shlex.join(["rfpt-sweep", str(config), *[f"--set={a}" for a in set_], *where, "--resume"])
        name = signal.Signals(e.signum).name
        typer.echo(
            f"rfpt-sweep: interrupted by {name}: {e.done} of {e.total} chunks are saved in {e.path}; "
            f"continue with: {again}",
            err=True,
        )
        raise typer.Exit(128 + e.signum) from None
    typer.echo(summary.text())
    if coordinator is not None:
        from jax.experimental import multihost_utils

        multihost_utils.sync_global_devices("rfpt-sweep parts written")  # every part is complete
        if shard[0] == 0:
            from rfpt_jax.io.parts import merge_parts

            parts = [part_path(final, (k, shard[1])) for k in range(shard[1])]
            merge_parts(parts, final, force=force or resume)
            typer.echo(f"Merged {len(parts)} parts into {final}")


def _initialize_distributed(coordinator: str, n_proc, proc_id) -> tuple[int, int]:
    """``jax.distributed.initialize``; returns this process's shard ``(process_index, process_count)``."""
    import jax

    from rfpt_jax.config.schema import ConfigError

    if coordinator == "auto":  # SLURM, Open MPI, ...: JAX reads the cluster environment
        jax.distributed.initialize()
    else:
        if n_proc is None or proc_id is None or not (0 <= proc_id < n_proc):
            raise ConfigError(["--coordinator: needs --num-processes N and --process-id I with 0 <= I < N"])
        loopback = coordinator.rsplit(":", 1)[0] in ("127.0.0.1", "localhost")
        jax.distributed.initialize(
            coordinator_address=coordinator,
            num_processes=n_proc,
            process_id=proc_id,
            coordinator_bind_address=coordinator if loopback else None,
        )
    return jax.process_index(), jax.process_count()


@merge_app.command()
def merge(
    parts: List[Path] = typer.Argument(
        ..., metavar="PARTS...", help="part files (rfpt-sweep CONFIG --shard I/N), in any order"
    ),
    out: Path = typer.Option(..., "--out", "-o", metavar="FILE", help="merged result file"),
    force: bool = typer.Option(False, "--force", help="overwrite an existing output file"),
    virtual: bool = typer.Option(
        False, "--virtual", help="write HDF5 virtual datasets over the parts instead of copying (parts must stay put)"
    ),
    debug: bool = typer.Option(False, "--debug", help="show tracebacks"),
    version: bool = version_option("rfpt-sweep"),
):
    """Stitch the part files of a sharded sweep into one result file (bit-identical to one run)."""
    from rfpt_jax.io.parts import merge_parts

    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            merge_parts(parts, out, force=force, virtual=virtual)
    except KeyboardInterrupt:
        typer.echo(f"rfpt-sweep merge: interrupted; {out} was not written", err=True)
        raise typer.Exit(130) from None
    except Exception as e:
        _fail_on(e, debug)
    typer.echo(f"{'Virtually merged' if virtual else 'Merged'} {len(parts)} part{'s' * (len(parts) != 1)} into {out}")


@list_app.command("list")
def list_(version: bool = version_option("rfpt-sweep")):
    """List the plants (thesis section, open or closed loop, parameters with defaults and units),
    map variants, sigmoids, tuning rules and kinematic forms a config can name, and the shipped
    configs (plant, thesis section, grid) that rfpt-sweep init writes."""
    from rfpt_jax.cli.discover import list_text

    typer.echo(list_text())


@info_app.command()
def info(
    file: Path = typer.Argument(..., help="result file written by rfpt-sweep", metavar="FILE"),
    version: bool = version_option("rfpt-sweep"),
):
    """Describe a result file: grid, completeness, regime counts, versions, creation and wall
    time, traces, refinement levels and the resolved config."""
    from rfpt_jax.cli.discover import info_text
    from rfpt_jax.io.storage import ResultFileError

    if not file.is_file():
        fail([f"result file {str(file)!r} does not exist" if not file.exists() else f"{str(file)!r} is not a file"])
    try:
        typer.echo(info_text(file))
    except ResultFileError as e:  # already one line saying what the file is
        fail([str(e)])
    except (OSError, ValueError, KeyError) as e:
        fail([f"{file}: not an rfpt-sweep result file ({e})"])


@init_app.command()
def init(
    name: str = typer.Argument(..., help="a shipped config (rfpt-sweep list names them), e.g. affine", metavar="NAME"),
    directory: Path = typer.Argument(
        Path("."), help="where to write it (made if missing; default: here)", metavar="DIR", show_default=False
    ),
    force: bool = typer.Option(False, "--force", help="overwrite files that exist"),
    version: bool = version_option("rfpt-sweep"),
):
    """Write the shipped config NAME (and the plant module an example needs) into DIR, to edit and
    run with rfpt-sweep DIR/NAME.yaml; refuses to overwrite a file unless --force."""
    from rfpt_jax.shipped import InitRefused, write_config

    try:
        shipped, written = write_config(name, directory, force=force)
    except InitRefused as e:
        fail([str(e)])
    for path in written:
        typer.echo(f"wrote {path}")
    config = shlex.quote(str(written[0]))
    typer.echo(f"run it: rfpt-sweep {config}  (writes {shipped.output} below the directory it runs in)")


def _show_warning(message, category, filename, lineno, file=None, line=None):
    typer.echo(f"rfpt-sweep: warning: {message}", err=True)


def _refuse_unusable(path: Path) -> None:
    """Raise ``SweepRefused`` (one line) if ``path`` cannot be written."""
    import os

    from rfpt_jax.io.existing import SweepRefused

    parent = path.parent if str(path.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise SweepRefused(f"output directory {str(parent)!r} cannot be created: {e.strerror}") from None
    if path.is_dir():
        raise SweepRefused(f"output {str(path)!r} is a directory")
    if not os.access(parent, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise SweepRefused(f"output directory {str(parent)!r} is not writable")


def _progress(total: float):
    """A progress bar on stderr (only on a terminal) counting point-steps, with rate and ETA."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeRemainingColumn

    console = Console(stderr=True)
    if not console.is_terminal:
        return None
    bar = Progress(
        "sweep",
        BarColumn(),
        TaskProgressColumn(),
        TextColumn("{task.fields[rate]}"),
        TimeRemainingColumn(),
        console=console,
        transient=True,
    )
    task = bar.add_task("sweep", total=total, rate="")
    bar.start()

    def tick(n: float):
        bar.advance(task, n)
        speed = bar.tasks[0].speed
        bar.update(task, rate=f"{speed:.3g} point-steps/s" if speed else "")
        if bar.tasks[0].completed >= total:
            bar.stop()

    return tick


def main(argv=None):
    import sys

    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] and argv[0] in SUBCOMMANDS:
        SUBCOMMANDS[argv[0]](argv[1:], prog_name=f"rfpt-sweep {argv[0]}")
    else:
        app(argv, prog_name="rfpt-sweep")


def script() -> None:
    """The ``rfpt-sweep`` command: :func:`main`; once it has returned (every file written and
    closed, its lock released) a process that imported JAX ends at once, without tearing down
    XLA's runtime and compiled programs (0.2-0.3 s of a cold sweep's 5 s)."""
    import os
    import sys

    try:
        main()
        code = 0
    except SystemExit as e:
        if "jax" not in sys.modules:
            raise
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
        if isinstance(e.code, str):
            print(e.code, file=sys.stderr)
    if "jax" in sys.modules:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


if __name__ == "__main__":
    script()

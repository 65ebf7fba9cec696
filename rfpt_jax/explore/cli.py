"""``rfpt-explore TARGET [--set KEY=VALUE ...] [--port N] [--host 127.0.0.1] [--no-browser]``: serve the explorer.

TARGET: a YAML config (live session; ``--set`` changes it as ``rfpt-sweep --set`` does) or an
``rfpt-sweep`` result file (file session). The
server binds to 127.0.0.1 unless ``--host`` names another address (then a warning line: anyone who
can reach that address can drive the session). The page can reach only the session's own target
and the files it saves into ``--save-dir``; a result file whose stored config names a plant
module (``plant: {module: ...}``, which runs code) loads it only with ``--trust-plant-module``.

Exit codes: 0 stopped (Ctrl-C), 2 bad target, port in use or bad option (one line on stderr).
"""

from __future__ import annotations

import socket
from pathlib import Path
from typing import List, Optional

import typer

LOOPBACK = ("127.0.0.1", "localhost", "::1")

app = typer.Typer(add_completion=False, pretty_exceptions_enable=False, help=__doc__, rich_markup_mode=None)


def fail(message: str) -> None:
    typer.echo(f"rfpt-explore: error: {message}", err=True)
    raise typer.Exit(2)


def port_problem(host: str, port: int) -> Optional[str]:
    """Why ``host:port`` cannot be served (in use, or not an address here), or ``None``."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, port))
        except OSError as e:
            if e.errno in (98, 48):  # EADDRINUSE (Linux, macOS)
                return f"port {port} on {host} is in use (choose another with --port)"
            return f"cannot listen on {host}:{port}: {e.strerror or e}"
    return None


@app.command()
def explore(
    target: Path = typer.Argument(..., help="YAML config (live session) or rfpt-sweep result file (file session)"),
    set_: List[str] = typer.Option(
        [], "--set", metavar="KEY=VALUE", help="override a config value, as rfpt-sweep --set"
    ),
    port: int = typer.Option(5006, "--port", help="port to serve on"),
    host: str = typer.Option("127.0.0.1", "--host", help="address to bind (default loopback only)"),
    no_browser: bool = typer.Option(False, "--no-browser", help="do not open a browser"),
    save_dir: Path = typer.Option(Path("explore-views"), "--save-dir", help="folder 'Save this view' writes to"),
    resolution: int = typer.Option(200, "--resolution", help="points per axis of a zoomed window"),
    trust_plant_module: bool = typer.Option(
        False, "--trust-plant-module", help="load the plant module a result file's config names (runs its code)"
    ),
):
    """Serve the interactive regime map of TARGET."""
    if not 1 <= port <= 65535:
        fail(f"--port: got {port}; allowed: 1..65535")
    if not 2 <= resolution <= 2000:
        fail(f"--resolution: got {resolution}; allowed: 2..2000")
    if host not in LOOPBACK:
        typer.echo(
            f"rfpt-explore: warning: serving on {host}, not loopback: anyone who can reach it can run sweeps here",
            err=True,
        )
    problem = port_problem(host, port)
    if problem:
        fail(problem)
    import importlib.util

    missing = [m for m in ("panel", "bokeh") if importlib.util.find_spec(m) is None]
    if missing:
        fail(f"{' and '.join(missing)} not installed: pip install 'rfpt-jax[explore]'")
    from rfpt_jax.config.schema import ConfigError
    from rfpt_jax.explore.adapter import check_target, configure_devices, load_target

    try:  # fails before JAX starts; a user's plant module is traced once the devices are chosen
        loaded = load_target(target, trust_plant_module=trust_plant_module, overrides=set_, check_code=False)
        configure_devices()
        check_target(loaded)
    except ConfigError as e:
        fail(e.problems[0])
    import threading

    from rfpt_jax.explore.session import Session

    opened: dict = {}

    def open_session():  # the first sweep runs while Panel and Bokeh are imported
        try:
            opened["session"] = Session.open(loaded, save_dir=save_dir, resolution=resolution)
        except BaseException as e:  # noqa: BLE001 - re-raised below, in the main thread
            opened["error"] = e

    worker = threading.Thread(target=open_session, daemon=True)
    worker.start()
    import panel as pn

    from rfpt_jax.explore.app import build

    worker.join()
    if "error" in opened:
        if isinstance(opened["error"], ConfigError):
            fail(opened["error"].problems[0])
        raise opened["error"]
    session = opened["session"]
    if session.view.error:
        typer.echo(f"rfpt-explore: warning: {session.view.error} (shown in the page)", err=True)
    threading.Thread(target=session.warm_up, daemon=True).start()  # the first click then only runs
    origins = [f"{host}:{port}"] + ([f"localhost:{port}", f"127.0.0.1:{port}"] if host in LOOPBACK else [])

    def page():
        pn.extension()
        return build(session)

    url = f"http://{'[' + host + ']' if ':' in host else host}:{port}/"
    typer.echo(f"rfpt-explore: serving {target} at {url} (Ctrl-C to stop)", err=True)
    try:
        pn.serve(
            {"/": page},
            port=port,
            address=host,
            websocket_origin=origins,
            show=not no_browser,
            title=f"rfpt-explore: {target.name}",
            print_url=False,
            start=True,
        )
    except KeyboardInterrupt:
        pass


def main(argv=None):
    import sys

    app(sys.argv[1:] if argv is None else list(argv), prog_name="rfpt-explore")


if __name__ == "__main__":
    main()

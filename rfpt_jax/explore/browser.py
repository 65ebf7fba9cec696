"""Drive an explorer page in headless Chromium (selenium): for its tests, benchmark and screenshots.

Needs the Debian packages ``chromium`` and ``chromium-driver`` (``/usr/bin/chromium``,
``/usr/bin/chromedriver``) and the ``selenium`` package (the ``dev`` extra). :class:`Server` runs
``rfpt-explore`` in a subprocess on 127.0.0.1; :class:`Page` opens it and clicks or zooms at
*data* coordinates of the map (BokehJS maps them to pixels), reads the JSON the page shows
(the current window, the clicked point) and presses buttons. Panel and Bokeh render inside
shadow roots, so elements are found by a JavaScript walk over them. Every wait is bounded.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Optional

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"

_WALK = """
function walk(root, out) {
  for (const el of root.querySelectorAll('*')) { out.push(el); if (el.shadowRoot) walk(el.shadowRoot, out); }
  return out;
}
"""

_MAP_VIEW = """
const views = [...Bokeh.index.query(v => v.model && v.model.name === 'rfpt-map' && v.el && v.el.isConnected)];
const view = views[views.length - 1];
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """``rfpt-explore TARGET --no-browser`` on a free loopback port, stopped on exit."""

    def __init__(
        self, target, *args: str, port: Optional[int] = None, cwd=None, timeout: float = 120, wait: bool = True
    ):
        self.port = port or free_port()
        self.url = f"http://127.0.0.1:{self.port}/"
        cmd = [
            sys.executable,
            "-m",
            "rfpt_jax.explore.cli",
            str(target),
            "--port",
            str(self.port),
            "--no-browser",
            *args,
        ]
        self.log = Path(cwd or ".") / f"explore-server-{self.port}.log"
        self._out = open(self.log, "w")
        self.proc = subprocess.Popen(cmd, cwd=cwd, stdout=self._out, stderr=subprocess.STDOUT, env=os.environ.copy())
        self.started = time.perf_counter()
        if wait:
            self.wait(timeout)

    def wait(self, timeout: float = 120):
        """Until the server listens (bounded)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"rfpt-explore exited with {self.proc.returncode}: {self.log.read_text()[-2000:]}")
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", self.port)) == 0:
                    return
            time.sleep(0.2)
        self.close()
        raise TimeoutError(f"rfpt-explore did not listen within {timeout} s: {self.log.read_text()[-2000:]}")

    def close(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(10)
        self._out.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class Page:
    """A headless Chromium window on an explorer page."""

    def __init__(self, url: str, width: int = 1500, height: int = 1000, timeout: float = 60):
        from selenium import webdriver
        from selenium.webdriver.chrome.options import Options
        from selenium.webdriver.chrome.service import Service

        options = Options()
        options.binary_location = CHROMIUM
        for arg in (
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            f"--window-size={width},{height}",
        ):
            options.add_argument(arg)
        self.driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
        self.driver.set_script_timeout(30)
        self.driver.get(url)
        self.wait_for(lambda: self.json("rfpt-view"), timeout, "the map")

    def close(self):
        self.driver.quit()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def wait_for(self, predicate, timeout: float, what: str):
        deadline = time.monotonic() + timeout
        while True:
            try:
                value = predicate()
            except Exception:  # noqa: BLE001 - the page is still building
                value = None
            if value:
                return value
            if time.monotonic() > deadline:
                raise TimeoutError(f"waited {timeout} s for {what}")
            time.sleep(0.1)

    def json(self, css_class: str):
        """The JSON text of the (last) element with ``css_class`` (``rfpt-view``, ``rfpt-point``), or None."""
        text = self.driver.execute_script(
            _WALK + "const els = walk(document, []).filter(e => e.classList && e.classList.contains(arguments[0]));"
            "return els.length ? els[els.length - 1].textContent : null;",
            css_class,
        )
        return json.loads(text) if text else None

    def text(self) -> str:
        return self.driver.execute_script(
            _WALK
            + "return walk(document, []).map(e => e.shadowRoot ? '' : (e.children.length ? '' : e.textContent)).join(' ');"
        )

    def _viewport(self, x: float, y: float) -> tuple[float, float]:
        """Viewport pixel of the map's data point ``(x, y)``."""
        xy = self.driver.execute_script(
            _MAP_VIEW + "const r = view.canvas_view.el.getBoundingClientRect();"
            "return [r.left + view.frame.x_scale.compute(arguments[0]), r.top + view.frame.y_scale.compute(arguments[1])];",
            x,
            y,
        )
        return float(xy[0]), float(xy[1])

    def _pointer(self):
        from selenium.webdriver.common.action_chains import ActionChains

        chain = ActionChains(self.driver, duration=50)
        return chain, chain.w3c_actions.pointer_action

    def click_map(self, x: float, y: float):
        """Click the map at data coordinates ``(x, y)`` (the tap tool)."""
        self.hover_map(x, y)
        self.click_here()

    def hover_map(self, x: float, y: float):
        """Move the pointer over the map's data point ``(x, y)`` without clicking."""
        px, py = self._viewport(x, y)
        chain, ptr = self._pointer()
        ptr.move_to_location(int(round(px)), int(round(py)))
        chain.perform()

    def click_here(self):
        """Click where the pointer is."""
        from selenium.webdriver.common.action_chains import ActionChains

        ActionChains(self.driver).click().perform()

    def zoom_map(self, x0: float, y0: float, x1: float, y1: float):
        """Box-zoom the map to the data rectangle ``[x0, x1] x [y0, y1]`` (a mouse drag)."""
        a, b = self._viewport(x0, y0), self._viewport(x1, y1)
        chain, ptr = self._pointer()
        ptr.move_to_location(int(round(a[0])), int(round(a[1])))
        ptr.pointer_down()
        for f in (0.25, 0.5, 0.75, 1.0):
            ptr.move_to_location(int(round(a[0] + f * (b[0] - a[0]))), int(round(a[1] + f * (b[1] - a[1]))))
        ptr.pointer_up()
        chain.perform()

    def move_away(self):
        """Move the pointer to the page's top-left corner (no hover tooltip in a screenshot)."""
        chain, ptr = self._pointer()
        ptr.move_to_location(2, 2)
        chain.perform()

    def map_range(self) -> tuple[float, float, float, float]:
        """The map's visible data window ``(x0, x1, y0, y1)``."""
        return tuple(
            self.driver.execute_script(
                _MAP_VIEW
                + "const f = view.model; return [f.x_range.start, f.x_range.end, f.y_range.start, f.y_range.end];"
            )
        )

    def _click_last(self, condition: str, arg: str, what: str):
        """Click the last element (shadow roots included) for which the JS ``condition`` on ``e`` holds."""
        found = self.driver.execute_script(
            _WALK + f"const m = walk(document, []).filter(e => {condition});"
            "if (!m.length) return false; m[m.length - 1].click(); return true;",
            arg,
        )
        if not found:
            raise LookupError(f"no {what} {arg!r} in the page")

    def press(self, label: str):
        """Click the button whose text is ``label``."""
        self._click_last("e.tagName === 'BUTTON' && e.textContent.trim() === arguments[0]", label, "button")

    def click_text(self, text: str):
        """Click the innermost element whose text is ``text`` (e.g. a tab title)."""
        self._click_last("e.children.length === 0 && e.textContent.trim() === arguments[0]", text, "element with text")

    def type_into(self, placeholder: str, text: str):
        """Type ``text`` into the input with ``placeholder`` and commit it (Enter)."""
        from selenium.webdriver.common.keys import Keys

        el = self.driver.execute_script(
            _WALK + "const i = walk(document, []).filter(e => e.tagName === 'INPUT' && e.placeholder === arguments[0]);"
            "return i.length ? i[i.length - 1] : null;",
            placeholder,
        )
        if el is None:
            raise LookupError(f"no input with placeholder {placeholder!r}")
        el.clear()
        el.send_keys(text, Keys.ENTER)

    def screenshot(self, path) -> None:
        self.driver.save_screenshot(str(path))

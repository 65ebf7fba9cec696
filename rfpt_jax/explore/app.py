"""The explorer page (Panel on the Bokeh server): the map, the point detail, the orbit diagram.

Callbacks only wire widgets to :class:`rfpt_jax.explore.session.Session` and
:mod:`rfpt_jax.explore.detail`; long work (sweeps of a zoomed window, details) runs in a worker
thread and the page is updated on the server's next tick, so the page stays responsive and the
previous picture stays until the new one is ready. Every error is shown in the page.
"""

from __future__ import annotations

import html
import json
import math
import threading
import traceback
from typing import Any, Optional

import numpy as np
import panel as pn
from bokeh.events import RangesUpdate, Tap
from bokeh.models import (  # type: ignore[attr-defined]
    BasicTicker,
    ColorBar,
    ColumnDataSource,
    HoverTool,
    LinearColorMapper,
    LogColorMapper,
    LogTicker,
    Range1d,
    Span,
)
from bokeh.palettes import Category10, RdBu11, Viridis256
from bokeh.plotting import figure

from rfpt_jax.explore import detail
from rfpt_jax.explore.adapter import Cancelled
from rfpt_jax.explore.session import Session, View, cell_edges

#: regime colours of the static figures (rfpt-plot), by regime code
REGIME_COLORS = ["#2c7fb8", "#7fcdbb", "#fdae61", "#d7191c", "#404040", "#984ea3"]
REGIME_LABELS = ["monotone", "precursor", "periodic", "chaotic", "divergent", "spurious"]
MISSING_COLOR = "#ffffff"  # points not computed (an incomplete file): regime -1
MAX_LINE_POINTS = 4000  #: samples per detail line (longer series are strided)
CONTROL_WIDTH = 250  #: pixels of the widgets left of the map


def _fmt(v) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, float):
        return "NaN" if math.isnan(v) else f"{v:.6g}"
    return str(v)


def _stride(n: int) -> int:
    return max(1, -(-n // MAX_LINE_POINTS))


class Explorer:
    """One browser page on a :class:`Session` (each page has its own view; windows are shared)."""

    def __init__(self, session: Session):
        self.s = session
        self.doc: Any = None
        self.point_index: Optional[tuple] = None
        self._detail_generation = 0
        self.open_figures: Optional[OpenLoopFigures] = None
        self.closed_figures: Optional[ClosedLoopFigures] = None
        view = session.view
        axes = list(view.axes)
        multi = [a for a in axes if len(view.axes[a]) > 1] or axes
        fields = session.fields() if view.data else ["regime"]
        self.field = pn.widgets.Select(
            name="Map field", options=fields, value="regime" if "regime" in fields else fields[0]
        )
        self.x = pn.widgets.Select(name="x axis", options=axes, value=multi[0] if multi else None)
        y_opts = ["(none)"] + axes
        self.y = pn.widgets.Select(name="y axis", options=y_opts, value=multi[1] if len(multi) > 1 else "(none)")
        self.sliders = pn.Column()
        self.resolution = pn.widgets.IntInput(
            name="Zoom resolution (points per axis)", value=session.resolution, start=2, end=2000
        )
        self.reset = pn.widgets.Button(name="Reset view", button_type="default")
        self.save_name = pn.widgets.TextInput(name="View name", placeholder="view-N")
        self.save = pn.widgets.Button(name="Save this view", button_type="primary", disabled=not session.live)
        self.progress = pn.indicators.Progress(name="sweep", value=0, max=100, active=False, visible=False, width=260)
        self.status = pn.pane.HTML("", sizing_mode="stretch_width")
        self.save_status = pn.pane.HTML("", sizing_mode="stretch_width")
        self.legend = pn.pane.HTML("")
        self.map_pane = pn.pane.Bokeh(sizing_mode="fixed")
        self.point_info = pn.pane.HTML("<i>Click a point of the map.</i>", sizing_mode="stretch_width")
        self.point_plots = pn.Column()
        self.diagram_axis = pn.widgets.Select(name="Axis", options=axes, value=self.x.value)
        self.diagram_mode = pn.widgets.Select(
            name="Starts", options=["independent", "continuation"], value="independent"
        )
        self.diagram_go = pn.widgets.Button(name="Draw orbit diagram through the point", disabled=True)
        self.diagram_pane = pn.Column()
        self.diagram_status = pn.pane.HTML("")

        self.field.param.watch(lambda e: self.redraw(rebuild=False), "value")
        self.x.param.watch(lambda e: self.redraw(rebuild=True), "value")
        self.y.param.watch(lambda e: self.redraw(rebuild=True), "value")
        self.reset.on_click(self._on_reset)
        self.save.on_click(self._on_save)
        self.diagram_go.on_click(self._on_diagram)
        self._make_sliders()
        self.redraw(rebuild=True)

        kind = "live session (zoom recomputes)" if session.target.kind == "config" else "file session"
        if session.target.kind == "result" and session.live:
            kind += " (zoom recomputes with the stored config)"
        note = (
            f"<p style='color:#a33'>{html.escape(session.target.problem_note)}</p>"
            if session.target.problem_note
            else ""
        )
        header = pn.pane.HTML(
            f"<h2 style='margin:4px 0'>rfpt-explore: {html.escape(session.target.path.name)}</h2>"
            f"<div>{kind}</div>{note}",
            sizing_mode="stretch_width",
        )
        for w in (self.field, self.x, self.y, self.resolution, self.save_name):
            w.width = CONTROL_WIDTH
        controls = pn.Column(
            self.field, self.x, self.y, self.sliders, self.resolution, self.reset, self.save_name, self.save,
            self.save_status, width=CONTROL_WIDTH + 20,
        )  # fmt: skip
        diagram = pn.Column(
            pn.Row(self.diagram_axis, self.diagram_mode), self.diagram_go, self.diagram_status, self.diagram_pane
        )
        self.tabs = pn.Tabs(
            ("Point", pn.Column(self.point_info, self.point_plots)), ("Orbit diagram", diagram), dynamic=False
        )
        self.layout = pn.Column(
            header,
            pn.Row(controls, pn.Column(self.map_pane, self.legend, self.progress, self.status), self.tabs),
        )

    # ------------------------------------------------------------------ helpers
    def _later(self, fn):
        """Run ``fn`` on the page's event loop (from a worker thread)."""
        doc = self.doc
        if doc is not None and doc.session_context is not None:
            doc.add_next_tick_callback(fn)
        else:
            fn()

    def _fixed(self) -> dict[str, int]:
        view = self.s.view
        out: dict[str, int] = {}
        w: Any
        for w in self.sliders:
            values = view.axes.get(w.name)
            if values is not None:
                out[w.name] = int(np.argmin(np.abs(values - float(w.value))))
        return out

    def _make_sliders(self):
        view = self.s.view
        plotted = {self.x.value, self.y.value}
        widgets = []
        for a, v in view.axes.items():
            if a in plotted or len(v) < 1:
                continue
            opts = [float(x) for x in v]
            w = pn.widgets.DiscreteSlider(
                name=a, options=opts, value=opts[0], disabled=len(opts) == 1, width=CONTROL_WIDTH
            )
            w.param.watch(lambda e: self.redraw(rebuild=False), "value")
            widgets.append(w)
        self.sliders.objects = widgets

    def _y_axis(self) -> Optional[str]:
        return None if self.y.value in (None, "(none)") or self.y.value == self.x.value else self.y.value

    # ------------------------------------------------------------------ the map
    def redraw(self, rebuild: bool):
        """Draw the current view (``rebuild``: new axes or scales, so a new figure)."""
        view = self.s.view
        if view.error:
            self.status.object = f"<p style='color:#a33'>{html.escape(view.error)}</p>"
            return
        x, y = self.x.value, self._y_axis()
        if x is None:
            self.status.object = "<p>This target has no grid axes: nothing to map.</p>"
            return
        if rebuild or getattr(self, "fig", None) is None:
            self._make_sliders()
            self.fig = self._figure(view, x, y)
            self.map_pane.object = self.fig
        else:
            self._update_image(view, x, y)
        self._show_status(view)

    def _image_data(self, view: View, x: str, y: Optional[str]) -> dict:
        fixed = self._fixed()
        xs = view.axes[x]
        ys = view.axes[y] if y else np.zeros(1)
        x0, x1 = cell_edges(xs, view.log.get(x, False))
        y0, y1 = cell_edges(ys, view.log.get(y, False)) if y else (0.0, 1.0)
        data: dict[str, Any] = {"x": [x0], "y": [y0], "dw": [x1 - x0], "dh": [y1 - y0]}
        data["image"] = [np.asarray(self.s.slice2d(self.field.value, x, y, fixed, view), float)]
        for name in self.s.fields(view):
            data[name] = [np.asarray(self.s.slice2d(name, x, y, fixed, view), float)]
        gx, gy = np.meshgrid(xs, ys)
        data["_x"], data["_y"] = [gx], [gy]
        return data

    def _mapper(self, values: np.ndarray):
        name = self.field.value
        if name == "regime":
            self.legend.object = " ".join(
                f"<span style='display:inline-block;width:12px;height:12px;background:{c};margin-left:8px'></span> {n}"
                for c, n in zip(REGIME_COLORS, REGIME_LABELS)
            )
            return LinearColorMapper(palette=REGIME_COLORS, low=-0.5, high=5.5, low_color=MISSING_COLOR), False
        self.legend.object = ""
        finite = values[np.isfinite(values)]
        lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
        if lo == hi:
            lo, hi = lo - 0.5, hi + 0.5
        if name.startswith("lyapunov") or name == "deformation_slope":
            m = max(abs(lo), abs(hi))
            return LinearColorMapper(palette=list(reversed(RdBu11)), low=-m, high=m, nan_color="#bbbbbb"), False
        if lo > 0 and hi / lo > 100:
            return LogColorMapper(palette=Viridis256, low=lo, high=hi, nan_color="#bbbbbb"), True
        return LinearColorMapper(palette=Viridis256, low=lo, high=hi, nan_color="#bbbbbb"), False

    def _figure(self, view: View, x: str, y: Optional[str]):
        data = self._image_data(view, x, y)
        x0, x1 = data["x"][0], data["x"][0] + data["dw"][0]
        y0, y1 = data["y"][0], data["y"][0] + data["dh"][0]
        fig = figure(
            width=620,
            height=520 if y else 200,
            x_axis_type="log" if view.log.get(x) else "linear",
            y_axis_type="log" if y and view.log.get(y) else "linear",
            x_range=Range1d(x0, x1),
            y_range=Range1d(y0, y1),
            tools="box_zoom,wheel_zoom,pan,tap,save",
            active_drag="box_zoom",
            x_axis_label=x,
            y_axis_label=y or "",
            toolbar_location="above",
            name="rfpt-map",
        )
        self.source = ColumnDataSource(data)
        mapper, log = self._mapper(data["image"][0])
        self.image = fig.image(image="image", x="x", y="y", dw="dw", dh="dh", source=self.source, color_mapper=mapper)
        tips = [(x, "@_x")] + ([(y, "@_y")] if y else [])
        tips += [(name, f"@{{{name}}}") for name in self.s.fields(view)]
        fig.add_tools(HoverTool(renderers=[self.image], tooltips=tips))
        self.colorbar = ColorBar(color_mapper=mapper, ticker=LogTicker() if log else BasicTicker(), width=10)
        fig.add_layout(self.colorbar, "right")
        self.marker = ColumnDataSource({"x": [], "y": []})
        fig.scatter("x", "y", source=self.marker, marker="x", size=14, line_width=3, color="black")
        fig.on_event(Tap, self._on_tap)
        fig.on_event(RangesUpdate, self._on_zoom)
        return fig

    def _update_image(self, view: View, x: str, y: Optional[str]):
        data = self._image_data(view, x, y)
        mapper, log = self._mapper(data["image"][0])
        self.image.glyph.color_mapper = mapper
        self.colorbar.color_mapper = mapper
        self.colorbar.ticker = LogTicker() if log else BasicTicker()
        self.source.data = data

    def _show_status(self, view: View, extra: str = ""):
        parts = []
        for a, v in view.axes.items():
            scale = " (log)" if view.log.get(a) else ""
            parts.append(f"{a} [{v[0]:.6g}, {v[-1]:.6g}]{scale} {len(v)}")
        shape = " x ".join(str(n) for n in view.shape)
        info = {a: {"min": float(v[0]), "max": float(v[-1]), "n": len(v)} for a, v in view.axes.items()}
        self.status.object = (
            f"<div>{html.escape(', '.join(parts))} ({shape} points){extra}</div>"
            f"<pre class='rfpt-view' style='display:none'>{html.escape(json.dumps(info))}</pre>"
        )

    # ------------------------------------------------------------------ zoom
    def _on_zoom(self, event):
        if not self.s.live:
            return
        x, y = self.x.value, self._y_axis()
        view = self.s.view
        xr = (event.x0, event.x1)
        yr = (event.y0, event.y1) if y else None
        if self._same_window(view, x, xr) and (y is None or self._same_window(view, y, yr)):
            return
        try:
            grid = self.s.window_grid(x, y, xr, yr, self._fixed(), self.resolution.value)
        except ValueError as e:
            self.status.object = f"<p style='color:#a33'>{html.escape(str(e))}</p>"
            return
        generation = self.s.new_generation()
        cached = self.s.cached(grid)
        self.progress.value, self.progress.visible, self.progress.active = 0, not cached, True

        def progress(done, total):
            self._later(lambda: setattr(self.progress, "value", int(100 * done / max(total, 1))))

        def work():
            try:
                new = self.s.sweep_window(grid, progress, generation)
            except Cancelled:
                return
            except Exception as e:  # noqa: BLE001 - shown in the page
                new = View({}, {}, {}, grid=grid, error=f"{type(e).__name__}: {e}")
            self._later(lambda: self._show_window(new, generation))

        threading.Thread(target=work, daemon=True).start()

    @staticmethod
    def _same_window(view: View, axis: str, rng) -> bool:
        lo, hi = cell_edges(view.axes[axis], view.log.get(axis, False))
        n = max(len(view.axes[axis]), 1)
        tol = (np.log10(hi) - np.log10(lo) if view.log.get(axis) and lo > 0 else hi - lo) / n
        a, b = (np.log10(r) if view.log.get(axis) and r > 0 else r for r in rng)
        A, B = (np.log10(r) if view.log.get(axis) and r > 0 else r for r in (lo, hi))
        return abs(a - A) <= tol and abs(b - B) <= tol

    def _show_window(self, view: View, generation: int):
        if not self.s.is_current(generation):
            return
        self.progress.visible, self.progress.active = False, False
        if view.error:
            self.status.object = f"<p style='color:#a33'>{html.escape(view.error)}</p>"
            return
        self.s.view = view
        self._make_sliders()
        self._update_image(view, self.x.value, self._y_axis())
        self._show_status(view)

    def _on_reset(self, event=None):
        self.s.new_generation()
        self.s.view = self.s.home
        self.progress.visible = False
        self.redraw(rebuild=True)

    # ------------------------------------------------------------------ save
    def _on_save(self, event=None):
        name = self.save_name.value.strip() or None
        self.save_status.object = "<i>saving...</i>"
        view = self.s.view

        def work():
            try:
                config, h5 = self.s.save_view(name, view)
                saved = html.escape(json.dumps({"config": str(config), "result": str(h5)}))
                text = (
                    f"Saved <code>{html.escape(str(config))}</code> and <code>{html.escape(str(h5))}</code>; "
                    f"reproduce with <code>rfpt-sweep {html.escape(str(config))}</code>"
                    f"<pre class='rfpt-saved' style='display:none'>{saved}</pre>"
                )
            except Exception as e:  # noqa: BLE001 - shown in the page
                err = html.escape(json.dumps({"error": str(e)}))
                text = (
                    f"<span style='color:#a33'>not saved: {html.escape(str(e))}</span>"
                    f"<pre class='rfpt-saved' style='display:none'>{err}</pre>"
                )
            self._later(lambda: setattr(self.save_status, "object", text))

        threading.Thread(target=work, daemon=True).start()

    # ------------------------------------------------------------------ point detail
    def _on_tap(self, event):
        view = self.s.view
        x, y = self.x.value, self._y_axis()
        coords = {x: event.x, **({y: event.y} if y else {})}
        index = self.s.lookup(coords, self._fixed(), view)
        self.point_index = index
        pv = self.s.point_values(index, view)
        self.marker.data = {"x": [pv["point"][x]], "y": [pv["point"][y] if y else 0.5]}
        self._detail_generation += 1
        generation = self._detail_generation
        self.diagram_go.disabled = not self.s.live or self.s.closed_loop
        if not self.s.live:
            self.point_info.object = self._point_html(pv, None)
            return
        if not self.s.closed_loop:  # an orbit takes milliseconds once compiled: one update of the page
            self._show_detail(generation, pv, *self._detail_or_error(view, index))
            return
        self.point_info.object = self._point_html(pv, None, computing=True)

        def work():
            payload, err = self._detail_or_error(view, index)
            self._later(lambda: self._show_detail(generation, pv, payload, err))

        threading.Thread(target=work, daemon=True).start()

    def _detail_or_error(self, view: View, index):
        """``(payload, None)`` or ``(None, message)``: a failing detail is shown in the page."""
        try:
            kind, result = self.s.detail(index, view)
            return (kind, result, self.s.problem(view)), None
        except Exception as e:  # noqa: BLE001
            traceback.print_exc()
            return None, f"{type(e).__name__}: {e}"

    def _point_html(self, pv: dict, summary: Optional[dict], computing: bool = False) -> str:
        rows = "".join(
            f"<tr><td>{html.escape(k)}</td><td>{html.escape(_fmt(v))}</td></tr>" for k, v in pv["point"].items()
        )
        rows += "".join(
            f"<tr><td><b>{html.escape(k)}</b></td><td>{html.escape(_fmt(v))}</td></tr>" for k, v in pv["values"].items()
        )
        if summary:
            rows += "".join(
                f"<tr><td><i>{html.escape(k)}</i></td><td>{html.escape(_fmt(v))}</td></tr>" for k, v in summary.items()
                if not isinstance(v, dict)
            )  # fmt: skip
        payload = dict(pv, detail=summary)
        state = "<div><i>computing the detail...</i></div>" if computing else ""
        return (
            f"{state}<table style='font-size:12px'>{rows}</table>"
            f"<pre class='rfpt-point' style='display:none'>{html.escape(json.dumps(payload))}</pre>"
        )

    def _show_detail(self, generation, pv, payload, err):
        if generation != self._detail_generation:
            return
        if err is not None:
            self.point_info.object = self._point_html(pv, {"detail error": err})
            self.point_plots.objects = []
            return
        kind, result, problem = payload
        if kind == "open":
            dim, state = result["r"].shape[1], result["state"]
            if self.open_figures is None or (self.open_figures.dim, self.open_figures.state) != (dim, state):
                self.open_figures = OpenLoopFigures(dim, state)
            summary, plots = self.open_figures.update(result), [self.open_figures.panel]
        else:
            if self.closed_figures is None or self.closed_figures.signature != ClosedLoopFigures.shape_of(result):
                self.closed_figures = ClosedLoopFigures(result)
            transient = int(problem.transient)
            summary, plots = self.closed_figures.update(result, transient), [self.closed_figures.panel]
        self.point_info.object = self._point_html(pv, summary)
        if list(self.point_plots.objects) != plots:
            self.point_plots.objects = plots

    # ------------------------------------------------------------------ orbit diagram
    def _on_diagram(self, event=None):
        if self.point_index is None or not self.s.live:
            return
        view, index = self.s.view, self.point_index
        axis, mode = self.diagram_axis.value, self.diagram_mode.value
        self.diagram_status.object = "<i>computing...</i>"

        def work():
            try:
                values = view.axes[axis]
                log = view.log.get(axis, False)
                lo, hi = float(values.min()), float(values.max())
                if lo == hi:  # a pinned axis: a decade (or a unit) around it
                    lo, hi = (lo / 3, hi * 3) if log and lo > 0 else (lo - 1, hi + 1)
                grid_values = detail.axis_values(values, log, lo, hi)
                params = self.s.params(index, view)
                res = detail.orbit_diagram(self.s.problem(view), params, axis, grid_values, mode)
                self._later(lambda: self._show_diagram(res, axis, log, params))
            except Exception as e:  # noqa: BLE001 - shown in the page
                msg = f"<span style='color:#a33'>{html.escape(f'{type(e).__name__}: {e}')}</span>"
                self._later(lambda: setattr(self.diagram_status, "object", msg))

        threading.Thread(target=work, daemon=True).start()

    def _show_diagram(self, res, axis, log, params):
        vals, tail, reg = res["values"], np.asarray(res["tail"], float), np.asarray(res["regime"])
        kind = "log" if log else "linear"
        top = figure(
            width=560,
            height=320,
            x_axis_type=kind,
            title=f"orbit diagram along {axis}",
            tools="pan,wheel_zoom,box_zoom,reset",
        )
        for code, (color, label) in enumerate(zip(REGIME_COLORS, REGIME_LABELS)):
            keep = reg == code
            if code == 4 or not keep.any():
                continue
            xs = np.repeat(vals[keep], tail.shape[1])
            ys = tail[keep][..., 0].ravel()
            top.scatter(xs, ys, size=1.5, color=color, legend_label=label)
        top.legend.label_text_font_size = "8pt"
        bottom = figure(
            width=560,
            height=160,
            x_axis_type=kind,
            x_range=top.x_range,
            x_axis_label=axis,
            title="Lyapunov exponent",
            tools="pan,wheel_zoom,box_zoom,reset",
        )
        bottom.line(vals, np.asarray(res["lyapunov"], float), color="black")
        bottom.line([vals[0], vals[-1]], [0, 0], color="grey")
        where = ", ".join(
            f"{k} = {v:.6g}" for k, v in params.items() if k != axis and k != "_index" and k in self.s.view.axes
        )
        info = html.escape(json.dumps({"axis": axis, "values": len(vals), "regimes": sorted({int(c) for c in reg})}))
        self.diagram_status.object = (
            f"<div>through {html.escape(where)}</div><pre class='rfpt-diagram' style='display:none'>{info}</pre>"
        )
        self.diagram_pane.objects = [pn.pane.Bokeh(top), pn.pane.Bokeh(bottom)]


def open_loop_summary(o: dict) -> dict:
    """The numbers of an open-loop detail shown beside the point's values."""
    lam = o["lyapunov_running"]
    summary = {"steps": int(len(o["n"]) - 1), "diverged_at_step": o["diverged_at"]}
    summary["lyapunov_running_final"] = float(lam[-1]) if len(lam) else float("nan")
    if o["slope_eigenvalues"] is not None:
        eig = o["slope_eigenvalues"]
        summary["r_star"] = [float(v) for v in np.ravel(o["r_star"])]
        summary["G'(r*)"] = float(np.real(eig[0])) if len(eig) == 1 else [f"{complex(v):.6g}" for v in eig]
    return summary


class OpenLoopFigures:
    """Orbit ``r_n``, return map (scalar ``r``) or 2-D attractor, running Lyapunov estimate:
    made once per page, a click only replaces their data (little to send, nothing to rebuild)."""

    TOOLS = "pan,wheel_zoom,box_zoom,reset"

    def __init__(self, dim: int, state: str = "r"):
        self.dim, self.state = dim, state  # state: the iterated quantity's name (r, or a map's x)
        self.orbit_src = [ColumnDataSource({"n": [], "r": []}) for _ in range(dim)]
        self.tail_src = ColumnDataSource({"a": [], "b": []})
        self.diag_src = ColumnDataSource({"a": [], "b": []})
        self.lyap_src = ColumnDataSource({"n": [], "lam": []})
        self.orbit = figure(width=520, height=220, title=f"orbit {state}_n", x_axis_label="n", tools=self.TOOLS)
        for c, src in enumerate(self.orbit_src):
            label = f"{state}[{c}]" if dim > 1 else state
            self.orbit.line("n", "r", source=src, color=Category10[10][c % 10], legend_label=label)
        two = dim >= 2
        title = "attractor (last 1000)" if two else "return map (last 1000)"
        self.attractor = figure(width=260, height=240, title=title, tools=self.TOOLS)
        self.attractor.scatter("a", "b", source=self.tail_src, size=3)
        if not two:
            self.attractor.line("a", "b", source=self.diag_src, color="grey")
        self.attractor.xaxis.axis_label = f"{state}[0]" if two else f"{state}_n"
        self.attractor.yaxis.axis_label = f"{state}[1]" if two else f"{state}_n+1"
        self.lyap = figure(width=260, height=240, title="running Lyapunov estimate", x_axis_label="n", tools=self.TOOLS)
        self.lyap.line("n", "lam", source=self.lyap_src, color="black")
        self.lyap.add_layout(Span(location=0, dimension="width", line_color="grey"))
        self.panel = pn.Column(
            pn.pane.Bokeh(self.orbit), pn.Row(pn.pane.Bokeh(self.attractor), pn.pane.Bokeh(self.lyap))
        )

    def update(self, o: dict) -> dict:
        """Show the detail ``o`` (:func:`rfpt_jax.explore.detail.orbit`); returns its summary."""
        r, n, lam = o["r"], o["n"], o["lyapunov_running"]
        k = _stride(len(n))
        for c, src in enumerate(self.orbit_src):
            src.data = {"n": n[::k], "r": r[::k, c]}
        tail = r[-min(len(r), 1000) :]
        tail = tail[np.all(np.isfinite(tail), axis=1)]
        if self.dim >= 2:
            self.tail_src.data = {"a": tail[:, 0], "b": tail[:, 1]}
        else:
            self.tail_src.data = {"a": tail[:-1, 0], "b": tail[1:, 0]}
            lo, hi = (float(tail.min()), float(tail.max())) if len(tail) else (0.0, 1.0)
            self.diag_src.data = {"a": [lo, hi], "b": [lo, hi]}
        self.lyap_src.data = {"n": n[1::k], "lam": lam[::k]}
        return open_loop_summary(o)


#: the thesis trace panels (title, log y, lines: label, run, series, dash, colour offset)
CLOSED_LOOP_PANELS = (
    ("trajectory", False, (
        ("nominal", "adaptive", "y_nominal", "dotted", 0), ("adaptive", "adaptive", "y", "solid", 2),
        ("non-adaptive", "non-adaptive", "y", "dashed", 4),
    )),
    ("|error| (log)", True, (
        ("adaptive", "adaptive", "error", "solid", 2), ("non-adaptive", "non-adaptive", "error", "dashed", 4),
    )),
    ("responses: desired / deformed / realized", False, (
        ("desired", "adaptive", "r_des", "dotted", 0), ("deformed", "adaptive", "r", "solid", 2),
        ("realized", "adaptive", "f", "dashed", 4), ("realized, non-adaptive", "non-adaptive", "f", "dotdash", 6),
    )),
    ("forces: desired / recalculated / exerted", False, (
        ("desired", "adaptive", "u_desired", "dotted", 0), ("recalculated", "adaptive", "u_recalculated", "dashed", 2),
        ("exerted", "adaptive", "u_exerted", "solid", 4),
        ("exerted, non-adaptive", "non-adaptive", "u_exerted", "dotdash", 6),
    )),
    ("adaptive A_c", False, (("A_c", "adaptive", "A_c", "solid", 0),)),
    ("forgetting integral", False, (("forgetting integral", "adaptive", "F_hat", "solid", 2),)),
)  # fmt: skip


def closed_loop_summary(runs: dict, transient: int) -> dict:
    """Tracking RMS over the evaluation window (cycles ``>= transient``, before a divergence) and
    whether it diverged, per run: the numbers the map summarises for this point."""
    summary: dict[str, Any] = {}
    for name, run in runs.items():
        frozen = np.asarray(run["frozen"], bool)
        err = np.abs(np.asarray(run["y_nominal"]) - np.asarray(run["y"])).reshape(len(frozen), -1)
        ok = ~frozen[transient:]
        sq = (err[transient:][ok] ** 2).sum(axis=0)
        rms = np.sqrt(sq / max(int(ok.sum()), 1)) if ok.any() else np.full(err.shape[1], np.nan)
        summary[f"{name} tracking_rms"] = [float(v) for v in rms]
        summary[f"{name} diverged"] = bool(frozen.any())
    summary["runs"] = list(runs)
    return summary


def _series(run: dict, key: str) -> np.ndarray:
    if key == "error":  # |y_nominal - y|; exact zeros (before the start) are left out of the log axis
        err = np.abs(np.asarray(run["y_nominal"], float) - np.asarray(run["y"], float))
        return np.where(err > 0, err, np.nan)
    return np.asarray(run[key], float)


class ClosedLoopFigures:
    """The thesis trace panels (:data:`CLOSED_LOOP_PANELS`), adaptive and non-adaptive: made once
    per page and series shape, a click only replaces their data."""

    def __init__(self, runs: dict):
        self.signature = self.shape_of(runs)
        self.sources, figures = [], []
        for title, log, lines in CLOSED_LOOP_PANELS:
            fig = figure(
                width=640, height=170, title=title, x_axis_label="t", y_axis_type="log" if log else "linear",
                tools="pan,wheel_zoom,box_zoom,reset",
            )  # fmt: skip
            for label, run, key, dash, offset in lines:
                comps = _series(runs[run], key).reshape(len(runs[run]["t"]), -1).shape[1]
                for c in range(comps):
                    src = ColumnDataSource({"t": [], "y": []})
                    color = Category10[10][(c + offset) % 10]
                    name = label if comps == 1 else f"{label}[{c}]"
                    fig.line("t", "y", source=src, line_dash=dash, color=color, legend_label=name)
                    self.sources.append((run, key, c, src))
            legend = fig.legend[0]
            legend.label_text_font_size, legend.click_policy = "8pt", "hide"
            legend.spacing, legend.padding, legend.glyph_height = 0, 2, 12  # type: ignore[assignment]
            fig.add_layout(legend, "right")  # beside the panel, not over the curves
            figures.append(pn.pane.Bokeh(fig))
        self.panel = pn.Column(*figures)

    @staticmethod
    def shape_of(runs: dict) -> tuple:
        return tuple(np.shape(runs[r][k]) for r in runs for k in ("t", "y", "r", "u_exerted"))

    def update(self, runs: dict, transient: int) -> dict:
        """Show the runs (:func:`rfpt_jax.explore.detail.closed_loop`); returns their summary."""
        t = np.asarray(runs["adaptive"]["t"], float)
        k = _stride(len(t))
        for run, key, c, src in self.sources:
            y = _series(runs[run], key).reshape(len(t), -1)
            src.data = {"t": t[::k], "y": y[::k, c]}
        return closed_loop_summary(runs, transient)


def build(session: Session):
    """The page of one browser connection: its own view of the shared session."""
    page = Explorer(session.fork())
    page.doc = pn.state.curdoc
    return page.layout

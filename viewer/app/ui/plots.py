"""Live plots in the panel (ImPlot, shipped with imgui-bundle) and the display controls.

- The specular lobe at the picked point: S against the angle alpha between v and the mirror
  direction r, v swept through the plane of incidence (the plane of n and l). Phong gives
  (v.r)^s = cos^s(alpha); Blinn (n.h)^s, and in that plane h sits at alpha/2 from n, so
  (n.h)^s = cos^s(alpha/2): wider, close to Phong with 4s, which is overlaid.
- Per point light, F_att(d) for its model and coefficients beside the physical 1/d^2, with
  the picked point's distance marked.
- A histogram of the frame's radiance (the largest channel of each covered pixel) and the
  share of pixels above 1: what clamping throws away and a tone map keeps.
- The display controls: a term view, exposure in stops and the tone-mapping operator.

The curves come from the reference's twin of lighting.glsl (viewer/reference/lighting.py),
the same functions the vector overlay uses, so the plots show the equations the shaders run.
The data functions are GL- and imgui-free (tests call them); ``draw_*`` draw them.
"""

from __future__ import annotations

import math

import numpy as np

from ...features import TERM_NAMES
from ...reference import lighting as L
from ...tonemap import EXPOSURE_STOPS_LIMIT, TONEMAP_CODES

LOBE_SAMPLES = 361
ATTENUATION_SAMPLES = 256
HISTOGRAM_BINS = 64
PLOT_HEIGHT = 170
# Without a picked point the lobe is drawn for light arriving at this angle from n.
DEFAULT_INCIDENCE_DEG = 30.0
# 1/d^2 is drawn from this share of the plotted range on (it is infinite at 0).
INVERSE_SQUARE_START = 0.02


def lobe_curves(shininess: float, incidence_deg: float = DEFAULT_INCIDENCE_DEG, samples: int = LOBE_SAMPLES) -> dict:
    """S over the plane of incidence for light at ``incidence_deg`` from n: ``alpha_deg``, the
    signed angle from r to v, over every v above the surface; ``phong`` (v.r)^s, ``blinn``
    (n.h)^s and ``blinn_4s`` (n.h)^(4s), from the reference's phong_specular/blinn_specular."""
    theta = math.radians(min(max(incidence_deg, 0.0), 89.9))
    # v at angle theta + alpha from n, on r's side; above the surface while |theta + alpha| < 90 deg.
    alpha = np.linspace(-math.pi / 2 - theta, math.pi / 2 - theta, samples)[1:-1]
    n = np.array([0.0, 0.0, 1.0])
    l = np.array([-math.sin(theta), 0.0, math.cos(theta)])
    view_angle = theta + alpha
    v = np.stack([np.sin(view_angle), np.zeros_like(alpha), np.cos(view_angle)], axis=-1)
    s = float(shininess)
    return {
        "alpha_deg": np.degrees(alpha),
        "phong": L.phong_specular(n, l, v, s),
        "blinn": L.blinn_specular(n, l, v, s),
        "blinn_4s": L.blinn_specular(n, l, v, 4.0 * s),
    }


def attenuation_curves(coefficients, d_max: float, samples: int = ATTENUATION_SAMPLES) -> dict:
    """``d`` in (0, d_max], ``f_att`` = 1/(F0 + F1 d + F2 d^2) (the reference's
    distance_attenuation) and ``inverse_square`` = 1/d^2, from INVERSE_SQUARE_START d_max on."""
    d = np.linspace(d_max / samples, d_max, samples)
    inverse_square = np.where(d >= INVERSE_SQUARE_START * d_max, 1.0 / (d * d), np.nan)
    return {
        "d": d,
        "f_att": L.distance_attenuation(d, np.asarray(coefficients, float)),
        "inverse_square": inverse_square,
    }


def radiance_histogram(image: np.ndarray, bins: int = HISTOGRAM_BINS) -> dict:
    """Histogram of max(R, G, B) over covered pixels (alpha > 0.5): ``edges``, ``counts``,
    ``above_one`` the share of them beyond 1 (clamped to white by the clamp operator)."""
    covered = image[..., 3] > 0.5
    peak = np.nan_to_num(
        image[..., :3].max(axis=-1)[covered].astype(np.float64), nan=0.0, posinf=np.finfo(np.float32).max
    )
    top = max(2.0, float(np.percentile(peak, 99.5)) if peak.size else 2.0)
    counts, edges = np.histogram(np.clip(peak, 0.0, top), bins=bins, range=(0.0, top))
    return {
        "edges": edges,
        "counts": counts,
        "pixels": int(peak.size),
        "above_one": float((peak > 1.0).mean()) if peak.size else 0.0,
    }


def picked_distance(scene, report, light) -> float | None:
    """|light - x| for the picked point x (world space), or None without a pick."""
    if report is None:
        return None
    return float(np.linalg.norm(np.subtract(light.position, report.hit.point)))


# -- drawing (imgui + ImPlot) ---------------------------------------------------------------


class Plots:
    """The panel's "Display" and "Plots" sections; one per :class:`~viewer.app.ui.panel.Panel`
    (ImPlot keeps its own context beside imgui's)."""

    def __init__(self, imgui):
        from imgui_bundle import implot

        self.imgui, self.implot = imgui, implot
        self.context = implot.create_context()
        self.histogram: dict | None = None
        self._histogram_key = None
        self.drawn: list[str] = []  # the plots drawn this frame (tests read it)

    def draw_display(self, panel, app) -> None:
        """Term view, exposure and tone map: the view and screenshots show what these give."""
        imgui, options = self.imgui, app.options
        terms = [t for t in TERM_NAMES if t != "light"] + [
            f"light:{i + 1}" for i, light in enumerate(app.scene.lights) if light.enabled
        ]
        current = terms.index(options.term) if options.term in terms else 0
        changed, index = imgui.combo("term", current, terms)
        panel._track("view.term")
        if changed:
            options.term = terms[index]
            app.clock.wake()
        # a drag field, not a slider: a slider's grab sits on the centred "0.000" at launch and reads
        # as a text cursor in a focused field (issue 23); drag to change, double-click to type
        changed, stops = imgui.drag_float("exposure (stops)", options.exposure, 0.02, -8.0, 8.0, "%+.2f")
        panel._track("view.exposure")
        if changed and math.isfinite(stops):
            options.exposure = float(min(max(stops, -EXPOSURE_STOPS_LIMIT), EXPOSURE_STOPS_LIMIT))
            app.clock.wake()
        operators = list(TONEMAP_CODES)
        changed, index = imgui.combo("tone map", operators.index(options.tonemap), operators)
        panel._track("view.tonemap")
        if changed:
            options.tonemap = operators[index]
            app.clock.wake()

    def draw_plots(self, panel, app) -> None:
        implot, imgui = self.implot, self.imgui
        implot.set_current_context(self.context)
        self.drawn = []
        report = app.picking.report
        obj = app.scene.objects[report.hit.object_index if report is not None else 0]
        incidence = DEFAULT_INCIDENCE_DEG
        if report is not None and report.lights:
            incidence = math.degrees(math.acos(min(max(report.lights[0].n_dot_l, -1.0), 1.0)))
        width = -1.0
        lobe = lobe_curves(obj.material.shininess, incidence)
        imgui.text_wrapped(f"specular lobe, s = {obj.material.shininess:g}, light at {incidence:.0f} deg from n")
        if implot.begin_plot("##lobe", (width, PLOT_HEIGHT)):
            implot.setup_axes("angle between v and r (deg)", "S / k_s")
            implot.setup_axis_limits(implot.ImAxis_.y1, 0.0, 1.05, implot.Cond_.always)
            # Blinn at 4s nearly coincides with Phong (the lesson): drawn first and wide, so the
            # Phong line on top of it stays visible.
            wide = implot.Spec()
            wide.line_weight = 5.0
            implot.plot_line("Blinn (n.h)^4s", lobe["alpha_deg"], lobe["blinn_4s"], wide)
            implot.plot_line("Phong (v.r)^s", lobe["alpha_deg"], lobe["phong"])
            implot.plot_line("Blinn (n.h)^s", lobe["alpha_deg"], lobe["blinn"])
            implot.end_plot()
            self.drawn.append("lobe")
        points = [(i, light) for i, light in enumerate(app.scene.lights) if light.enabled and light.type == "point"]
        for i, light in points:
            d_pick = picked_distance(app.scene, report, light)
            d_max = max(
                2.0 * (d_pick or 0.0),
                float(np.linalg.norm(np.subtract(light.position, app.view_camera.target))) * 2.0,
                1.0,
            )
            curves = attenuation_curves(light.attenuation.polynomial(), d_max)
            f0, f1, f2 = light.attenuation.polynomial()
            imgui.text_wrapped(f"light {i + 1}: {light.attenuation.model}, F = ({f0:g}, {f1:g}, {f2:g})")
            if implot.begin_plot(f"##attenuation{i}", (width, PLOT_HEIGHT)):
                implot.setup_axes("d", "F_att(d)")
                implot.setup_axis_limits(implot.ImAxis_.y1, 0.0, 1.2, implot.Cond_.always)
                implot.plot_line("F_att(d)", curves["d"], curves["f_att"])
                implot.plot_line("1/d^2", curves["d"], curves["inverse_square"])
                if d_pick is not None:
                    implot.plot_inf_lines("picked d", np.array([d_pick]))
                implot.end_plot()
                self.drawn.append(f"attenuation{i}")
        self._draw_histogram(app)

    def _draw_histogram(self, app) -> None:
        implot, imgui = self.implot, self.imgui
        key = (app.signature, app.view.renders)  # a new frame was drawn: read it back once
        if key != self._histogram_key and app.view.target is not None:
            self.histogram = radiance_histogram(app.view.target.read())
            self._histogram_key = key
        if self.histogram is None:
            return
        h = self.histogram
        imgui.text_wrapped(f"radiance: {h['above_one']:.1%} of {h['pixels']} covered pixels exceed 1")
        if implot.begin_plot("##histogram", (-1.0, PLOT_HEIGHT)):
            implot.setup_axes("max(R, G, B)", "pixels")
            centres = (h["edges"][:-1] + h["edges"][1:]) / 2.0
            implot.plot_bars("pixels", centres, h["counts"].astype(np.float64), float(h["edges"][1] - h["edges"][0]))
            implot.plot_inf_lines("1", np.array([1.0]))
            implot.end_plot()
            self.drawn.append("histogram")

    def release(self) -> None:
        self.implot.destroy_context(self.context)

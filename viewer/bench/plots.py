"""The accuracy study's plots (matplotlib, Agg backend: no display needed).

pareto.png        error vs whole-frame time, every variant, Pareto front marked
tessellation.png  error vs faces, Gouraud and per-fragment (and not renormalised), per shininess
shininess.png     highlight error vs shininess, per approximation
sampling.png      silhouette-band error vs time: 1 sample, MSAA, supersampling
"""

from __future__ import annotations

import os

import numpy as np

from ..errors import ViewerError
from ..io.atomic import atomic_write
from .accuracy.metrics import pareto_front
from .accuracy.pareto import in_front

GROUP_STYLE = {  # colour, marker
    "tessellation": ("tab:blue", "o"),
    "normalisation": ("tab:cyan", "v"),
    "specular": ("tab:purple", "D"),
    "precision": ("tab:red", "s"),
    "power": ("tab:orange", "^"),
    "sampling": ("tab:green", "P"),
    "reference": ("black", "X"),
}


def pyplot():
    """matplotlib.pyplot on the Agg backend, or a one-line error naming the extra to install."""
    try:
        import matplotlib
    except ImportError:
        raise ViewerError("the bench plots need matplotlib: pip install '.[bench]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _ok(rows):
    return [r for r in rows if r["status"] == "ok"]


def save_figure(fig, path: str, dpi: int = 110) -> None:
    """``fig`` as a PNG at ``path``, written atomically (:mod:`viewer.io.atomic`)."""
    atomic_write(path, lambda fh: fig.savefig(fh, dpi=dpi, format="png"), "a figure")


def _save(fig, out_dir: str, name: str) -> str:
    save_figure(fig, os.path.join(out_dir, name))
    return name


def _log_log(ax, xlabel: str, ylabel: str) -> None:
    """Log axes; times as plain numbers (1, 2, 5 ms rather than 10^0, 2x10^0)."""
    from matplotlib.ticker import FuncFormatter

    ax.set_xscale("log")
    ax.set_yscale("log")
    plain = FuncFormatter(lambda x, _: f"{x:g}")
    ax.xaxis.set_major_formatter(plain)
    low, high = ax.get_xlim()
    if high < 300 * low:  # label 2 and 5 between the decades where there is room
        ax.xaxis.set_minor_formatter(FuncFormatter(lambda x, _: f"{x:g}" if f"{x:g}"[0] in "25" else ""))
    else:
        ax.xaxis.set_minor_formatter(FuncFormatter(lambda x, _: ""))
    ax.tick_params(axis="x", which="minor", labelsize=7)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.25)


def _positive(values):
    return np.array([v if v is not None and v > 0 else np.nan for v in values], dtype=float)


def plot_pareto(plt, rows, out_dir: str) -> str:
    """Rows: object RMS, highlight RMS; columns: shininess. The front runs over the GPU variants
    that render Blinn-Phong at that shininess (pareto.in_front); the rest is shown for scale."""
    rows = _ok(rows)
    shininess = sorted({r["truth_shininess"] for r in rows})
    panels = (("rms", "object RMS error (linear)"), ("highlight_rms", "highlight RMS error (linear)"))
    fig, axes = plt.subplots(2, len(shininess), figsize=(5.6 * len(shininess), 10), squeeze=False)
    for col, s in enumerate(shininess):
        picked = [r for r in rows if r["truth_shininess"] == s]
        cost = _positive([r["wall_ms"] for r in picked])
        for row_index, (key, label) in enumerate(panels):
            ax = axes[row_index][col]
            error = _positive([r.get(key) for r in picked])
            for group, (colour, marker) in GROUP_STYLE.items():
                idx = [i for i, r in enumerate(picked) if r["group"] == group]
                if idx:
                    ax.scatter(cost[idx], error[idx], c=colour, marker=marker, s=22, alpha=0.75, label=group)
            choice = np.array([in_front(r, s) for r in picked])
            front = pareto_front(np.where(choice, cost, np.nan), error)
            ax.step(
                cost[front],
                error[front],
                where="post",
                color="crimson",
                lw=1.2,
                zorder=0,
                label="Pareto front (GPU, Blinn-Phong)",
            )
            ax.scatter(cost[front], error[front], facecolors="none", edgecolors="crimson", s=90, lw=1.2)
            for i in front:
                ax.annotate(
                    picked[i]["variant"].replace(f" s={s:g}", ""),
                    (cost[i], error[i]),
                    fontsize=6.5,
                    xytext=(4, 3),
                    textcoords="offset points",
                )
            _log_log(ax, "whole-frame time, ms (GPU: render + readback; NumPy: render)", label)
            ax.set_title(f"shininess {s:g} (each variant against its own exact model)", fontsize=10)
    axes[0][0].legend(fontsize=7, loc="lower left")
    fig.suptitle("What accuracy costs: error vs time per frame")
    fig.tight_layout()
    name = _save(fig, out_dir, "pareto.png")
    plt.close(fig)
    return name


def _series(rows, **match):
    picked = [r for r in _ok(rows) if all(r.get(k) == v for k, v in match.items())]
    return sorted(picked, key=lambda r: (r["faces"], r["shininess"]))


def plot_tessellation(plt, rows, out_dir: str) -> str:
    shininess = sorted({r["shininess"] for r in _ok(rows) if r["group"] == "tessellation"})
    fig, axes = plt.subplots(2, len(shininess), figsize=(4.3 * len(shininess), 7.5), squeeze=False)
    lines = (
        ("per-fragment", dict(group="tessellation", shading="fragment"), "tab:blue", "o"),
        ("Gouraud", dict(group="tessellation", shading="vertex"), "tab:red", "s"),
        ("per-fragment, not renormalised", dict(group="normalisation"), "tab:cyan", "v"),
    )
    for col, s in enumerate(shininess):
        for row_index, (key, label) in enumerate(
            (("highlight_rms", "highlight RMS error"), ("interior_rms", "interior RMS error"))
        ):
            ax = axes[row_index][col]
            for name, match, colour, marker in lines:
                series = _series(rows, shininess=s, **match)
                ax.plot(
                    [r["faces"] for r in series],
                    _positive([r[key] for r in series]),
                    marker=marker,
                    color=colour,
                    label=name,
                )
            _log_log(ax, "triangles (icosphere)", label)
            ax.set_title(f"shininess {s:g}")
    axes[0][0].legend(fontsize=8)
    fig.suptitle("Error vs tessellation (Blinn-Phong, 1 sample)")
    fig.tight_layout()
    name = _save(fig, out_dir, "tessellation.png")
    plt.close(fig)
    return name


def plot_shininess(plt, rows, out_dir: str, base_mesh: int) -> str:
    mesh = f"icosphere{base_mesh}"
    lines = (
        ("per-fragment Blinn", dict(group="tessellation", shading="fragment", mesh=mesh), "tab:blue", "o"),
        ("Gouraud Blinn", dict(group="tessellation", shading="vertex", mesh=mesh), "tab:red", "s"),
        ("not renormalised", dict(group="normalisation", mesh=mesh), "tab:cyan", "v"),
        ("half precision", dict(group="precision"), "darkred", "s"),
        ("Schlick power", dict(group="power"), "tab:orange", "^"),
        ("Phong vs Phong", dict(group="specular", specular="phong"), "tab:purple", "D"),
        ("Blinn s vs Phong s", dict(group="specular", specular="blinn", truth_specular="phong"), "tab:pink", "x"),
        ("Blinn 4s vs Phong s", dict(group="specular", specular="blinn"), "tab:green", "P"),
    )
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    for name, match, colour, marker in lines:
        series = [r for r in _series(rows, **match)]
        if name == "Blinn s vs Phong s":
            series = [r for r in series if r["shininess"] == r["truth_shininess"]]
        elif name == "Blinn 4s vs Phong s":
            series = [r for r in series if r["shininess"] == 4 * r["truth_shininess"]]
        series.sort(key=lambda r: r["truth_shininess"])
        ax.plot(
            [r["truth_shininess"] for r in series],
            _positive([r["highlight_rms"] for r in series]),
            marker=marker,
            color=colour,
            label=name,
        )
    _log_log(ax, "shininess s (of the exact model)", "highlight RMS error (linear)")
    ax.set_title(f"Error vs shininess ({mesh}, 1 sample)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    name = _save(fig, out_dir, "shininess.png")
    plt.close(fig)
    return name


def plot_sampling(plt, rows, out_dir: str, base_mesh: int) -> str:
    mesh = f"icosphere{base_mesh}"
    shininess = sorted({r["shininess"] for r in _ok(rows) if r["group"] == "sampling"})
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8))
    for s, marker in zip(shininess, "os^"):
        series = [
            r
            for r in _ok(rows)
            if r["shininess"] == s
            and r["mesh"] == mesh
            and r["renderer"] == "gpu"
            and r["shading"] == "fragment"
            and r["precision"] == "float32"
            and r["specular_power"] == "pow"
            and r["renormalize"]
            and r["specular"] == "blinn"
            and r["truth_specular"] == "blinn"
            and r["group"] in ("tessellation", "sampling")
        ]
        for ax, key in zip(axes, ("edge_rms", "highlight_rms")):
            ax.scatter(
                [r["wall_ms"] for r in series], _positive([r[key] for r in series]), marker=marker, label=f"s={s:g}"
            )
            for r in series:
                label = (
                    "1 sample"
                    if r["samples"] == 1 and r["supersample"] == 1
                    else f"MSAA {r['samples']}x"
                    if r["samples"] > 1
                    else f"SSAA {r['supersample']}x{r['supersample']}"
                )
                ax.annotate(label, (r["wall_ms"], r[key]), fontsize=7, xytext=(4, 2), textcoords="offset points")
    for ax, label in zip(axes, ("silhouette-band RMS error", "highlight RMS error")):
        _log_log(ax, "whole-frame time, ms", label)
        ax.legend(fontsize=8)
    fig.suptitle(f"Sampling: one sample, MSAA, supersampling ({mesh}, per-fragment Blinn)")
    fig.tight_layout()
    name = _save(fig, out_dir, "sampling.png")
    plt.close(fig)
    return name


def write_plots(rows, out_dir: str, base_mesh: int = 4) -> list[str]:
    plt = pyplot()
    return [
        plot_pareto(plt, rows, out_dir),
        plot_tessellation(plt, rows, out_dir),
        plot_shininess(plt, rows, out_dir, base_mesh),
        plot_sampling(plt, rows, out_dir, base_mesh),
    ]

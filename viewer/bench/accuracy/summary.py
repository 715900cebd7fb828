"""The accuracy study's summary.md: the Pareto tables, the NumPy renderers, what could not run."""

from __future__ import annotations

import statistics

import numpy as np

from .pareto import ok_rows, pareto_rows
from .variants import Settings, fmt_shininess


def _fmt(x, digits=3) -> str:
    if x is None or (isinstance(x, float) and np.isnan(x)):
        return "-"
    return f"{x:.{digits}g}"


def combined_front(rows, shininess: float) -> list[str]:
    """The short table: every variant on the object-RMS or the highlight-RMS front, by time."""
    fronts = {"object": pareto_rows(rows, "rms", shininess), "highlight": pareto_rows(rows, "highlight_rms", shininess)}
    names = {r["variant"]: r for front in fronts.values() for r in front}
    lines = [
        f"Pareto-optimal choices, Blinn-Phong with shininess {fmt_shininess(shininess)} (on the front of object RMS "
        "error, of highlight RMS error, or both, against whole-frame time):",
        "",
        "| choice | ms / frame | RMS | highlight RMS | edge RMS | PSNR dB | off >1/255 | front |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in sorted(names.values(), key=lambda r: r["wall_ms"]):
        on = [k for k, front in fronts.items() if any(x["variant"] == r["variant"] for x in front)]
        name = r["variant"].replace(f" s={fmt_shininess(shininess)}", "")
        if r["samples"] > 1 and r["samples_effective"] != r["samples"]:
            name += f" ({r['samples_effective']} samples as rendered)"
        lines.append(
            f"| {name} | {_fmt(r['wall_ms'])} | {_fmt(r['rms'])} | {_fmt(r['highlight_rms'])} | "
            f"{_fmt(r['edge_rms'])} | {_fmt(r['psnr_srgb'])} | {r['share_off_srgb']:.1%} | "
            f"{' + '.join(on)} |"
        )
    return lines + [""]


def summarize(rows, settings: Settings, machine: dict, elapsed: float, quick: bool, study) -> str:
    command = "python -m viewer bench" + (" --quick" if quick else "")
    truth_s = statistics.median(t.seconds for t in study.truths.values())
    lines = [
        f"# What accuracy costs ({'quick' if quick else 'full'} sweep)",
        "",
        f"`{command}`, {machine['date']}; {machine['machine']}; GL: {machine['renderer']}.",
        f"{settings.size}x{settings.size} frames; ground truth: analytic sphere, float64, "
        f"{settings.truth_samples}x{settings.truth_samples} samples per pixel ({truth_s:.1f} s a frame); "
        f"{len(rows)} variants, {elapsed:.0f} s in all.",
        f"Times: medians over {settings.frames * settings.rounds} frames a variant (NumPy: "
        f"{settings.rounds} renders), taken in {settings.rounds} interleaved rounds over all variants; "
        f"load average (1, 5, 15 min) {machine['load']}.",
        "",
    ]
    lines += combined_front(rows, settings.base_shininess)
    for shininess in settings.shininess:
        for title, error in (("object RMS error", "rms"), ("highlight RMS error", "highlight_rms")):
            lines += [
                f"Blinn-Phong, shininess {fmt_shininess(shininess)}: Pareto-optimal GPU variants for {title} "
                "vs whole-frame time:",
                "",
                "| variant | wall ms | frame ms | RMS | highlight RMS | edge RMS | PSNR dB | off >1/255 |",
                "|---|---|---|---|---|---|---|---|",
            ]
            for r in pareto_rows(rows, error, shininess):
                lines.append(
                    f"| {r['variant']} | {_fmt(r['wall_ms'])} | {_fmt(r['frame_ms'])} | {_fmt(r['rms'])} | "
                    f"{_fmt(r['highlight_rms'])} | {_fmt(r['edge_rms'])} | {_fmt(r['psnr_srgb'])} | "
                    f"{r['share_off_srgb']:.1%} |"
                )
            lines.append("")
    lines += [
        "The NumPy renderers (not choices for the viewer; their time per frame):",
        "",
        "| variant | time ms | RMS | highlight RMS | RMS vs float64, same mesh |",
        "|---|---|---|---|---|",
    ]
    for r in ok_rows(rows):
        if r["renderer"] != "gpu":
            lines.append(
                f"| {r['variant']} | {_fmt(r['wall_ms'])} | {_fmt(r['rms'])} | {_fmt(r['highlight_rms'])} | "
                f"{_fmt(r.get('rms_vs_f64_same_mesh'))} |"
            )
    lines.append("")
    skipped = [r for r in rows if r["status"] != "ok"]
    for r in skipped:
        lines.append(f"- {r['variant']}: {r['status']}")
    return "\n".join(lines) + "\n"

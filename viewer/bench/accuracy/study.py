"""Study "accuracy": what each cheaper way to shade costs in error, and what accuracy costs in time.

    python -m viewer bench [--quick] [--out DIR]      # DIR/results.csv, DIR/*.png, DIR/summary.md

One scene, a sphere lit by one point light, rendered by every variant on the same machine in
one run, each compared with the same ground truth: the analytic sphere (rays meet the true
sphere, exact normals), float64, k x k samples per pixel (16 x 16 in the full sweep), with
the variant's own exact lighting model (Blinn-Phong with shininess 4s is judged against Phong
with s, the look it imitates). Variants: :mod:`viewer.bench.accuracy.variants`; regions and metrics:
:mod:`viewer.bench.accuracy.metrics`; times: :mod:`viewer.bench.accuracy.timed_frames` and :class:`Timing`; results.csv:
:mod:`viewer.bench.results`; Pareto fronts: :mod:`viewer.bench.accuracy.pareto`; summary.md:
:mod:`viewer.bench.accuracy.summary`; plots: :mod:`viewer.bench.plots`.
"""

from __future__ import annotations

import datetime
import os
import platform
import statistics
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from ... import reference
from ...features import derive_features
from ..plots import write_plots
from ..progress import Progress
from ..results import COLUMN_NAMES, write_csv, write_text
from . import metrics
from .analytic import render_sphere
from .summary import summarize
from .timed_frames import GpuBench, Unavailable
from .variants import FULL, QUICK, Settings, Variant, build_variants, fmt_shininess, study_scene, variant_features


@dataclass
class Truth:
    frame: np.ndarray
    regions: metrics.Regions
    seconds: float


@dataclass
class Study:
    settings: Settings
    variants: list[Variant]
    truths: dict = field(default_factory=dict)  # (specular, shininess) -> Truth
    same_mesh: dict = field(default_factory=dict)  # (mesh, specular, shininess) -> (image, silhouette)

    def truth(self, key) -> Truth:
        hit = self.truths.get(key)
        if hit is None:
            specular, shininess = key
            scene = study_scene(self.settings.base_mesh, shininess, self.settings.size)
            start = time.perf_counter()
            sphere = render_sphere(
                scene,
                derive_features(scene, specular=specular, shading="fragment"),
                samples=self.settings.truth_samples,
            )
            seconds = time.perf_counter() - start
            hit = self.truths[key] = Truth(
                sphere.image, metrics.Regions.from_truth(sphere.image[..., 3], sphere.specular), seconds
            )
        return hit

    def same_mesh_reference(self, key):
        hit = self.same_mesh.get(key)
        if hit is None:
            mesh, specular, shininess = key
            scene = study_scene(mesh, shininess, self.settings.size)
            image, buffers = reference.render_buffers(
                scene, features=derive_features(scene, specular=specular, shading="fragment")
            )
            hit = self.same_mesh[key] = (image, reference.silhouette_mask(buffers))
        return hit


@dataclass
class Timing:
    """How to time one variant in a round, and its samples so far (seconds).

    The study times every variant in a few short interleaved rounds instead of all at once:
    on a shared machine the load from other processes changes over minutes, and interleaving
    spreads it evenly over the variants, so their ratios stay fair.
    """

    frame: object = None  # GpuFrame, for GPU variants
    render: object = None  # a callable, for NumPy renderers timed per round
    samples: dict = field(default_factory=lambda: {"gpu": [], "frame": [], "wall": []})
    rounds: int = 0

    def run_round(self, frames: int) -> None:
        if self.frame is not None:
            self.frame.warm_up(1)  # another variant ran in between: its program, its caches
            for key, values in self.frame.time_frames(frames).items():
                self.samples[key] += values
        else:
            start = time.perf_counter()
            self.render()
            self.samples["wall"].append(time.perf_counter() - start)
        self.rounds += 1

    def medians(self) -> dict:
        def ms(key):
            values = self.samples[key]
            return statistics.median(values) * 1e3 if values else float("nan")

        wall = ms("wall")
        return {
            "gpu_ms": ms("gpu"),
            "frame_ms": ms("frame") if self.frame is not None else wall,
            "wall_ms": wall,
            "frames": len(self.samples["wall"]),
            "rounds": max(1, self.rounds),
        }


def render_variant(study: Study, gpu: GpuBench, v: Variant) -> tuple[np.ndarray, Timing]:
    """The variant's image, and how to time it; raises Unavailable."""
    settings = study.settings
    size = (settings.size, settings.size)
    scene = study_scene(max(v.mesh, 0), v.shininess, settings.size)
    features = variant_features(scene, v)
    if v.renderer == "gpu":
        frame = gpu.frame(scene, size, features, samples=v.samples, supersample=v.supersample)
        frame.warm_up(settings.warmup)
        return frame.whole_frame(), Timing(frame=frame)
    if v.renderer == "reference":

        def render():
            return reference.render(scene, features=features, supersample=v.supersample, dtype=np.dtype(v.dtype).type)
    else:

        def render():
            return render_sphere(scene, features, samples=1).image

    start = time.perf_counter()
    image = render()
    seconds = time.perf_counter() - start
    if v.supersample > 1:  # seconds a frame: timed once, not again in the rounds
        timing = Timing()
        timing.samples["wall"].append(seconds)
        return image, timing
    return image, Timing(render=render)


def run_variant(study: Study, gpu: GpuBench, v: Variant) -> tuple[dict, Timing | None]:
    """The variant's CSV row (parameters, errors against the truth; times come later)."""
    settings = study.settings
    scene = study_scene(max(v.mesh, 0), v.shininess, settings.size)
    truth_specular, truth_shininess = v.truth
    row = {name: value for name, value in asdict(v).items() if name in COLUMN_NAMES}
    row.update(
        variant=v.name,
        mesh=f"icosphere{v.mesh}" if v.renderer != "analytic" else "exact",
        faces=scene.objects[0].geometry.face_count if v.renderer != "analytic" else 0,
        truth_specular=truth_specular,
        truth_shininess=truth_shininess,
        width=settings.size,
        height=settings.size,
        status="ok",
    )
    try:
        image, timing = render_variant(study, gpu, v)
    except Unavailable as exc:
        row["status"] = f"unavailable: {exc}"
        return row, None
    truth = study.truth(v.truth)
    row["samples_effective"] = metrics.effective_samples(image[..., 3])
    row.update(metrics.frame_errors(image, truth.frame, truth.regions))
    if v.one_sample and v.renderer != "analytic":
        same, silhouette = study.same_mesh_reference((v.mesh, truth_specular, truth_shininess))
        row["rms_vs_f64_same_mesh"] = metrics.interior_rms(image, same, silhouette)
    return row, timing


def _load_average() -> str:
    try:
        return ", ".join(f"{x:.1f}" for x in os.getloadavg())
    except OSError:
        return "?"


def machine_description(gpu: GpuBench) -> dict[str, str]:
    return {
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.system()} {platform.release()}",
        "renderer": gpu.renderer_name(),
        "date": datetime.date.today().isoformat(),
        "load": _load_average(),
    }


def run(quick: bool, out_dir: str) -> int:
    settings = QUICK if quick else FULL
    variants = build_variants(settings)
    study = Study(settings, variants)
    truth_keys = sorted({v.truth for v in variants})
    same_mesh_keys = sorted({(v.mesh, *v.truth) for v in variants if v.one_sample and v.renderer != "analytic"})
    steps = len(truth_keys) + len(same_mesh_keys) + len(variants) * (1 + settings.rounds)
    rows, timings = [], []
    started = time.perf_counter()
    with GpuBench() as gpu, Progress(steps, "accuracy") as bar:
        machine = machine_description(gpu)
        for key in truth_keys:
            study.truth(key)
            bar.step(f"ground truth {key[0]} s={fmt_shininess(key[1])}")
        for key in same_mesh_keys:
            study.same_mesh_reference(key)
            bar.step(f"float64 reference icosphere{key[0]} {key[1]} s={fmt_shininess(key[2])}")
        for v in variants:
            row, timing = run_variant(study, gpu, v)
            rows.append(row)
            timings.append(timing)
            bar.step(v.name)
        for timing_round in range(1, settings.rounds + 1):
            for v, timing in zip(variants, timings):
                if timing is not None and (timing.frame is not None or timing.render is not None):
                    timing.run_round(settings.frames)
                bar.step(f"timing round {timing_round}/{settings.rounds}: {v.name}")
        for row, timing in zip(rows, timings):
            if timing is not None:
                row.update(timing.medians())
        machine["load"] += f" at the start, {_load_average()} at the end"
    elapsed = time.perf_counter() - started

    os.makedirs(out_dir, exist_ok=True)
    write_csv(os.path.join(out_dir, "results.csv"), rows)
    plots = write_plots(rows, out_dir, base_mesh=settings.base_mesh)
    summary = summarize(rows, settings, machine, elapsed, quick, study)
    write_text(os.path.join(out_dir, "summary.md"), summary)
    print(summary)
    print(f"wrote {os.path.join(out_dir, 'results.csv')}, {', '.join(plots)} and summary.md in {out_dir}")
    return 0

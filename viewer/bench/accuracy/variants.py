"""The accuracy study's scene, its settings (full and quick sweeps) and its variants: every
cheaper way to shade that the study measures, each a :class:`Variant`."""

from __future__ import annotations

from dataclasses import dataclass, replace

from ...features import derive_features
from ...io.scene_load import scene_from_dict

LIGHT_POSITION = [2.5, 2.0, 3.0]
EYE = [0.0, 0.0, 3.2]
MATERIAL = {"ka": 1.0, "kd": [0.5, 0.2, 0.1], "ks": 0.45}  # peak L_e ~0.95: nothing clips in 8 bits
AMBIENT = 0.05


def study_scene(subdivisions: int, shininess: float, size: int):
    """The unit sphere (builtin icosphere) with one white point light above right of the eye."""
    return scene_from_dict(
        {
            "render": {"size": [size, size], "background": [0.0, 0.0, 0.0]},
            "camera": {"eye": EYE, "target": [0.0, 0.0, 0.0], "fov_y": 40.0},
            "ambient": {"color": AMBIENT},
            "lights": [{"type": "point", "position": LIGHT_POSITION, "color": 1.0}],
            "objects": [
                {"mesh": f"builtin:icosphere{subdivisions}", "material": dict(MATERIAL, shininess=float(shininess))}
            ],
        }
    )


# -- sweeps ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Settings:
    size: int  # frame width = height, pixels
    truth_samples: int  # ground truth: k x k rays per pixel
    meshes: tuple[int, ...]  # icosphere subdivisions swept
    shininess: tuple[float, ...]
    base_mesh: int  # tessellation of every sweep but the tessellation one
    base_shininess: float
    msaa: tuple[int, ...]
    supersample: tuple[int, ...]
    mesh_truth: tuple[int, int]  # (subdivisions, supersampling) of the reference-based truth
    warmup: int  # untimed frames before a variant's first image
    frames: int  # timed frames per GPU variant and round, for each of the three times
    rounds: int  # timing rounds over all variants (NumPy: one render a round)


FULL = Settings(
    size=256,
    truth_samples=16,
    meshes=(1, 2, 3, 4, 5, 6),
    shininess=(8.0, 64.0, 512.0),
    base_mesh=4,
    base_shininess=64.0,
    msaa=(2, 4, 8),
    supersample=(2, 3, 4),
    mesh_truth=(6, 4),
    warmup=3,
    frames=5,
    rounds=6,
)
QUICK = Settings(
    size=96,
    truth_samples=8,
    meshes=(1, 2, 3, 4),
    shininess=(8.0, 64.0, 512.0),
    base_mesh=4,
    base_shininess=64.0,
    msaa=(2, 4, 8),
    supersample=(2, 4),
    mesh_truth=(5, 2),
    warmup=2,
    frames=5,
    rounds=1,
)


@dataclass(frozen=True)
class Variant:
    name: str
    group: str  # the question it answers
    renderer: str = "gpu"  # "gpu" | "reference" (NumPy rasteriser) | "analytic"
    mesh: int = 4  # icosphere subdivisions
    shading: str = "fragment"
    specular: str = "blinn"
    shininess: float = 64.0
    renormalize: bool = True
    precision: str = "float32"
    specular_power: str = "pow"
    samples: int = 1  # MSAA
    supersample: int = 1  # k x k the size, box-filtered
    dtype: str = "float32"  # the arithmetic (reference: float32 or float64)
    truth_specular: str = ""  # the exact model judged against ("" = the variant's own)
    truth_shininess: float = 0.0  # 0 = the variant's own

    @property
    def truth(self) -> tuple[str, float]:
        return (self.truth_specular or self.specular, self.truth_shininess or self.shininess)

    @property
    def one_sample(self) -> bool:
        return self.samples == 1 and self.supersample == 1


def fmt_shininess(x: float) -> str:
    """A shininess as the variant names write it (64, not 64.0)."""
    return f"{x:g}"


def build_variants(settings: Settings) -> list[Variant]:
    base = Variant("", "", mesh=settings.base_mesh, shininess=settings.base_shininess)
    out: list[Variant] = []
    for s in settings.shininess:
        for k in settings.meshes:
            for shading in ("fragment", "vertex"):
                label = "per-fragment" if shading == "fragment" else "Gouraud"
                out.append(
                    replace(
                        base,
                        name=f"{label} icosphere{k} s={fmt_shininess(s)}",
                        group="tessellation",
                        mesh=k,
                        shading=shading,
                        shininess=s,
                    )
                )
    for s in settings.shininess:
        for k in settings.meshes:
            out.append(
                replace(
                    base,
                    name=f"per-fragment, normal not renormalised, icosphere{k} s={fmt_shininess(s)}",
                    group="normalisation",
                    mesh=k,
                    shininess=s,
                    renormalize=False,
                )
            )
    for s in settings.shininess:
        out.append(replace(base, name=f"Phong s={fmt_shininess(s)}", group="specular", specular="phong", shininess=s))
        out.append(
            replace(
                base,
                name=f"Blinn s={fmt_shininess(s)} vs Phong s={fmt_shininess(s)}",
                group="specular",
                shininess=s,
                truth_specular="phong",
            )
        )
        out.append(
            replace(
                base,
                name=f"Blinn s={fmt_shininess(4 * s)} (4x) vs Phong s={fmt_shininess(s)}",
                group="specular",
                shininess=4 * s,
                truth_specular="phong",
                truth_shininess=s,
            )
        )
        out.append(
            replace(base, name=f"half precision s={fmt_shininess(s)}", group="precision", shininess=s, precision="half")
        )
        out.append(
            replace(
                base, name=f"Schlick power s={fmt_shininess(s)}", group="power", shininess=s, specular_power="schlick"
            )
        )
    for s in sorted({settings.base_shininess, max(settings.shininess)}):
        for m in settings.msaa:
            out.append(replace(base, name=f"MSAA {m}x s={fmt_shininess(s)}", group="sampling", shininess=s, samples=m))
        for k in settings.supersample:
            out.append(
                replace(
                    base,
                    name=f"supersampling {k}x{k} s={fmt_shininess(s)}",
                    group="sampling",
                    shininess=s,
                    supersample=k,
                )
            )
    for dtype in ("float32", "float64"):
        out.append(replace(base, name=f"NumPy reference {dtype}", group="reference", renderer="reference", dtype=dtype))
    k, ss = settings.mesh_truth
    out.append(
        replace(
            base,
            name=f"NumPy reference float64 icosphere{k} {ss}x{ss}",
            group="reference",
            renderer="reference",
            dtype="float64",
            mesh=k,
            supersample=ss,
        )
    )
    out.append(
        replace(
            base,
            name="analytic sphere float64, 1 sample",
            group="reference",
            renderer="analytic",
            dtype="float64",
            mesh=0,
        )
    )
    return out


def variant_features(scene, v: Variant):
    """The Features the variant renders ``scene`` with."""
    return derive_features(scene, specular=v.specular, shading=v.shading).with_(
        renormalize_normal=v.renormalize, precision=v.precision, specular_power=v.specular_power
    )

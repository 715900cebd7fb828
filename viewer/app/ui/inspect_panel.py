"""The panel's sections about what the view shows (imgui): the lighting vectors at the picked
surface point and the error view's figures. UI only; the panel (:mod:`viewer.app.ui.panel`)
calls these functions where the sections sit.
"""

from __future__ import annotations

from .hud import DIM


def _vec(v) -> str:
    return "(" + ", ".join(f"{x:+.3f}" for x in v) + ")"


def vectors_section(panel) -> None:
    """The picked point's vectors and terms (viewer/app/input/picking.py's SurfaceReport)."""
    imgui, report = panel.imgui, panel.app.picking.report
    hit = report.hit
    imgui.text(
        f"object {hit.object_index + 1}, triangle {hit.triangle}, {'front' if report.front_facing else 'back'} face"
    )
    imgui.text_colored(DIM, "view space; colours as drawn in the scene")
    m = report.material
    if m is not None:
        imgui.text(f"{'part ' + report.part + ': ' if report.part else ''}material at the point")
        panel._track("vectors.material")
        imgui.text(f"  k_d {_vec(m.kd)}   k_a {_vec(m.ka)}")
        imgui.text(f"  k_s {_vec(m.ks)}   shininess {float(m.shininess):.4g}")
    imgui.text(f"n {_vec(report.n)}")
    imgui.text(f"v {_vec(report.v)}")
    for t in report.lights:
        imgui.separator()
        imgui.text(f"light {t.index + 1} ({t.type})   F_att {t.attenuation:.4g}")
        imgui.text(f"  l {_vec(t.l)}")
        imgui.text(f"  r {_vec(t.r)}   v.r {t.v_dot_r:+.4f}")
        imgui.text(f"  h {_vec(t.h)}   n.h {t.n_dot_h:+.4f}")
        imgui.text(f"  n.l {t.n_dot_l:+.4f}")
        imgui.text(f"  diffuse  {_vec(t.diffuse)}")
        imgui.text(f"  specular {_vec(t.specular)}")
    imgui.separator()
    imgui.text(f"k_a L_a {_vec(report.ambient)}   F_eye {report.eye_attenuation:.4g}")
    imgui.text(f"L_e {_vec(report.radiance)}")
    if panel.app.scene.render.shading == "vertex":
        imgui.text_colored(DIM, "Gouraud: the pixel interpolates vertex colours; these are the per-fragment terms")


def error_view_section(panel) -> None:
    """The error view's size, its reference's progress and its figures."""
    imgui, app = panel.imgui, panel.app
    changed, scale = imgui.slider_int("size 1/k", app.options.error_scale, 1, 8)
    if changed:
        app.options.error_scale = scale
    progress = panel.status.error_progress
    if progress is not None:
        imgui.progress_bar(progress, (-1, 0), f"reference {progress * 100:.0f}%")
    result = panel.status.error_stats
    if result is not None:
        imgui.text(f"max {result.max_error:.3g}   RMS {result.rms_error:.3g}   ({result.covered} px covered)")
        imgui.text(f"max away from silhouettes {result.max_off_silhouette:.3g}")
        imgui.text(f"worst pixel (row, column) {result.worst_pixel}")
        imgui.text_colored(DIM, "log scale: black 1e-7, purple, red,")
        imgui.text_colored(DIM, "yellow, white 1 (relative error)")

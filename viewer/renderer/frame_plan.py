"""One frame's plan and its per-object draw loop: each part with its own program.

:func:`plan_frame` is the CPU side of a frame (:meth:`Renderer.prepare`): the program of each
drawable (its variant, :mod:`viewer.renderer.variants`), the Frame block, one Object block per
drawable and its draw state; :func:`draw_plan` binds each part's block, maps and program and
draws it. The blocks' layout is the frame's alone, so every variant of a frame reads the same bytes.
"""

from __future__ import annotations

import numpy as np

from ..features import Features
from ..scene import MAX_LIGHTS, Camera, Scene
from .programs import FRAME_BINDING, MAP_UNITS, OBJECT_BINDING
from .uniforms import OBJECT_MATERIAL, frame_dtype, materials_dtype, object_dtype, pack_frame, pack_objects, padded


class FramePlan:
    """What :meth:`Renderer.prepare` computed for one frame: the programs, the packed
    uniform blocks (bytes, :mod:`viewer.renderer.uniforms`), and per object (GPU mesh, byte offset of its Object block, front
    face winding, whether back faces may be culled)."""

    __slots__ = (
        "program",
        "data",
        "frame_bytes",
        "object_bytes",
        "draws",
        "materials_offset",
        "materials_bytes",
        "textures",
        "programs",
        "features",
    )

    def __init__(
        self,
        program,
        data,
        frame_bytes,
        object_bytes,
        draws,
        materials_offset,
        materials_bytes,
        textures=None,
        programs=None,
        features=None,
    ):
        self.program, self.data, self.frame_bytes = program, data, frame_bytes
        self.object_bytes, self.draws = object_bytes, draws
        self.materials_offset, self.materials_bytes = materials_offset, materials_bytes
        self.textures = textures  # per draw: the GL textures of its variant's maps, in MAP_NAMES order
        self.programs = programs or []  # per draw: the program it is drawn with (the first: ``program``)
        self.features = features or []  # per draw: the Features of that program


def plan_frame(
    renderer,
    scene: Scene,
    size: tuple[int, int],
    features: Features,
    camera: Camera | None,
    flip_y: bool,
    program: str,
) -> FramePlan:
    """The plan of a frame of ``scene`` drawn by ``renderer`` with the frame's ``features``."""
    camera = camera or scene.camera
    width, height = size
    view, projection = renderer._camera(camera, width / height, flip_y)

    lights = scene.active_lights
    point = [light for light in lights if light.type == "point"]
    directional = [light for light in lights if light.type == "directional"]
    # The uber shader declares MAX_LIGHTS of each; a specialised one exactly the scene's counts.
    # The blocks' layout is the frame's alone: every variant of a frame reads the same bytes.
    n_point = MAX_LIGHTS if features.uber else len(point)
    frame_type = frame_dtype(n_point, MAX_LIGHTS if features.uber else len(directional))
    object_type = padded(object_dtype(n_point), renderer._ubo_alignment)
    objects_offset = padded(frame_type, renderer._ubo_alignment).itemsize
    drawables = scene.drawables()
    draw_features = renderer.variants.features_for(scene, features, program)
    programs = renderer.variants.programs_for(draw_features, features, program)
    materials_offset = objects_offset + object_type.itemsize * len(drawables)  # the deferred pass's
    materials_type = materials_dtype(n_point) if program == "gbuffer" else None
    data = renderer._staging_bytes(materials_offset + (materials_type.itemsize if materials_type else 0))
    point_positions = pack_frame(
        data[: frame_type.itemsize].view(frame_type)[0], scene, features, view, point, directional
    )
    objects = data[objects_offset:materials_offset].view(object_type)

    # One Object block per drawn part (Scene.drawables: an object, or each material of one).
    gpus = [renderer.gpu_mesh(mesh, width * height) for _, mesh, _ in drawables]
    model_views = view @ np.array(
        [renderer._model(scene.objects[i], gpu) for (i, _, _), gpu in zip(drawables, gpus)]
    ).reshape(-1, 4, 4)
    # Shading coordinates: view axes, origin at each object's centre (or at the eye: view space).
    origins = model_views[:, :3, 3] if renderer.policy.shading_origin == "object" else np.zeros((len(gpus), 3))
    # one product for the Object blocks and the covering pass (coverage.py) alike
    model_view_projections = projection @ model_views
    pack_objects(objects, model_views, model_view_projections, origins, point_positions, [m for _, _, m in drawables])
    # Front faces are CCW on screen; a mirrored transform or the y flip reverses that.
    mirrored = np.linalg.det(model_views[:, :3, :3]) < 0.0
    # Wholly beyond the near plane: the eye is outside the mesh and nothing is clipped.
    farthest_z = model_views[:, 2, 3] + np.einsum(
        "ij,ij->i", np.abs(model_views[:, 2, :3]), np.array([gpu.half_extent for gpu in gpus])
    )
    beyond_near = farthest_z < -camera.near
    draws = [
        (
            gpu,
            objects_offset + object_type.itemsize * i,
            "cw" if (mirrored[i] != flip_y) else "ccw",
            bool(renderer.policy.cull_closed_back_faces and gpu.closed and beyond_near[i]),
            model_view_projections[i],
        )
        for i, gpu in enumerate(gpus)
    ]
    textures = None
    if features.maps:  # each part's maps its own variant samples (units in features.maps order)
        textures = [
            [renderer.gl_texture(m.maps().get(name)) for name in own.maps]
            for (_, _, m), own in zip(drawables, draw_features)
        ]
    if materials_type is not None:
        materials = data[materials_offset:].view(materials_type)[0]
        count = len(drawables)
        for name in OBJECT_MATERIAL.names:
            materials["materials"][name][:count] = objects[name]
        materials["shading_frames"][:count] = objects["shading"]
    return FramePlan(
        programs[0] if programs else renderer.programs.get(features, program),
        data,
        frame_type.itemsize,
        object_dtype(n_point).itemsize,
        draws,
        materials_offset,
        materials_type.itemsize if materials_type else 0,
        textures,
        programs,
        draw_features,
    )


def draw_plan(renderer, plan: FramePlan, size) -> None:
    """Draw every part of ``plan`` into the bound framebuffer, each with its own program."""
    ubo = renderer._upload(plan.data)
    ctx = renderer.ctx
    ctx.viewport = (0, 0, size[0], size[1])
    ctx.enable_only(ctx.DEPTH_TEST)
    culling = False
    ubo.bind_to_uniform_block(FRAME_BINDING, offset=0, size=plan.frame_bytes)
    for k, (gpu, offset, front, cull, model_view_projection) in enumerate(plan.draws):
        program = plan.programs[k]
        if plan.textures is not None:
            for unit, texture in zip(MAP_UNITS, plan.textures[k]):
                texture.use(unit)
        ctx.front_face = front
        if cull != culling:
            ctx.enable_only(ctx.DEPTH_TEST | ctx.CULL_FACE if cull else ctx.DEPTH_TEST)
            culling = cull
        ubo.bind_to_uniform_block(OBJECT_BINDING, offset=offset, size=plan.object_bytes)
        renderer.trials.draw(
            gpu,
            program,
            model_view_projection,
            size,
            front,
            cull,
            renderer.policy,
            renderer.programs.transforms_plainly(program),
        )
    ctx.front_face = "ccw"
    if culling:
        ctx.enable_only(ctx.DEPTH_TEST)

// The web figure (viewer/figures/webfig.py): the scene drawn with the desktop's GLSL in WebGL2.
// The std140 blocks are packed as viewer/renderer/uniforms.py packs them: every product in
// float64 (JavaScript numbers), rounded once into the Float32Array.
"use strict";
(function () {
  const D = JSON.parse(document.getElementById("figure-data").textContent);
  const [W, H] = D.size;
  const canvas = document.getElementById("figure");
  const status = document.getElementById("status");
  canvas.width = W; canvas.height = H;
  canvas.style.width = W + "px"; canvas.style.height = H + "px";
  const gl = canvas.getContext("webgl2", {antialias: false, alpha: false, depth: false, preserveDrawingBuffer: true,
                                          premultipliedAlpha: false});
  function fail(message) { status.textContent = message; throw new Error(message); }
  if (!gl) fail("This browser has no WebGL2.");
  if (!gl.getExtension("EXT_color_buffer_float")) fail("This browser's WebGL2 cannot draw into float images.");

  // -- float64 4x4 matrices, row-major arrays (m[4 r + c]) as NumPy's -------------------------
  const I4 = () => [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
  function mul(a, b) {
    const m = new Array(16).fill(0);
    for (let r = 0; r < 4; ++r) for (let c = 0; c < 4; ++c) {
      let s = 0; for (let k = 0; k < 4; ++k) s += a[4 * r + k] * b[4 * k + c]; m[4 * r + c] = s;
    }
    return m;
  }
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
  const scale3 = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const norm = (a) => Math.sqrt(dot(a, a));
  const unit = (a) => scale3(a, 1 / norm(a));
  function translation(t) { const m = I4(); m[3] = t[0]; m[7] = t[1]; m[11] = t[2]; return m; }
  const rad = (deg) => deg * Math.PI / 180;
  function rotation(axis, deg) {  // transforms.rotation_x/y/z
    const c = Math.cos(rad(deg)), s = Math.sin(rad(deg));
    if (axis === 0) return [1, 0, 0, 0, 0, c, -s, 0, 0, s, c, 0, 0, 0, 0, 1];
    if (axis === 1) return [c, 0, s, 0, 0, 1, 0, 0, -s, 0, c, 0, 0, 0, 0, 1];
    return [c, -s, 0, 0, s, c, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
  }
  function modelMatrix(p) {  // T Rz Ry Rx S, then T(centre) (positions are stored less the centre)
    const s = [p.scale[0], 0, 0, 0, 0, p.scale[1], 0, 0, 0, 0, p.scale[2], 0, 0, 0, 0, 1];
    const m = mul(mul(mul(mul(translation(p.translate), rotation(2, p.rotate[2])), rotation(1, p.rotate[1])),
                      rotation(0, p.rotate[0])), s);
    return mul(m, translation(D.meshes[p.mesh].center));
  }
  function lookAt(eye, target, up) {  // transforms.look_at
    const f = unit(sub(target, eye)), s = unit(cross(f, up)), u = cross(s, f);
    const m = [s[0], s[1], s[2], 0, u[0], u[1], u[2], 0, -f[0], -f[1], -f[2], 0, 0, 0, 0, 1];
    for (let r = 0; r < 3; ++r) m[4 * r + 3] = -(m[4 * r] * eye[0] + m[4 * r + 1] * eye[1] + m[4 * r + 2] * eye[2]);
    return m;
  }
  function perspective(fov, aspect, near, far) {  // transforms.perspective
    const f = 1 / Math.tan(rad(fov) / 2), m = new Array(16).fill(0);
    m[0] = f / aspect; m[5] = f; m[10] = (far + near) / (near - far); m[11] = 2 * far * near / (near - far); m[14] = -1;
    return m;
  }
  function normal3(m) {  // (M_3x3^-1)^T
    const a = m[0], b = m[1], c = m[2], d = m[4], e = m[5], f = m[6], g = m[8], h = m[9], i = m[10];
    const A = e * i - f * h, B = -(d * i - f * g), C = d * h - e * g;
    const det = a * A + b * B + c * C;
    const inv = [A, -(b * i - c * h), b * f - c * e, B, a * i - c * g, -(a * f - c * d), C, -(a * h - b * g), a * e - b * d]
      .map((x) => x / det);
    return [inv[0], inv[3], inv[6], inv[1], inv[4], inv[7], inv[2], inv[5], inv[8]];  // transposed
  }
  const det3 = (m) => m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8])
    + m[2] * (m[4] * m[9] - m[5] * m[8]);

  // -- GL resources ----------------------------------------------------------------------------
  function bytes(b64) { const s = atob(b64), out = new Uint8Array(s.length); for (let i = 0; i < s.length; ++i) out[i] = s.charCodeAt(i); return out.buffer; }
  function compile(type, text, label) {
    const shader = gl.createShader(type);
    gl.shaderSource(shader, text); gl.compileShader(shader);
    if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) fail(label + ": " + gl.getShaderInfoLog(shader));
    return shader;
  }
  function link(pair, label) {
    const program = gl.createProgram();
    gl.attachShader(program, compile(gl.VERTEX_SHADER, pair.vert, label + " (vertex)"));
    gl.attachShader(program, compile(gl.FRAGMENT_SHADER, pair.frag, label + " (fragment)"));
    gl.linkProgram(program);
    if (!gl.getProgramParameter(program, gl.LINK_STATUS)) fail(label + ": " + gl.getProgramInfoLog(program));
    return program;
  }
  const programs = {};
  function meshProgram(key) {
    let entry = programs[key];
    if (entry) return entry;
    const program = link(D.programs[key], key);
    [["Frame", D.bindings.frame], ["Object", D.bindings.object]].forEach(([name, binding]) => {
      const index = gl.getUniformBlockIndex(program, name);
      if (index !== gl.INVALID_INDEX) gl.uniformBlockBinding(program, index, binding);
    });
    gl.useProgram(program);
    D.maps.forEach((name, k) => { const at = gl.getUniformLocation(program, name + "_map"); if (at) gl.uniform1i(at, D.map_units[k]); });
    entry = programs[key] = {program, vaos: {}};
    return entry;
  }
  const buffers = {};
  for (const key in D.meshes) {
    const m = D.meshes[key], make = (target, data) => { const b = gl.createBuffer(); gl.bindBuffer(target, b); gl.bufferData(target, data, gl.STATIC_DRAW); return b; };
    buffers[key] = {position: make(gl.ARRAY_BUFFER, bytes(m.positions)), normal: make(gl.ARRAY_BUFFER, bytes(m.normals)),
                    material: m.material ? make(gl.ARRAY_BUFFER, bytes(m.material)) : null,
                    index: make(gl.ELEMENT_ARRAY_BUFFER, bytes(m.indices)), count: bytes(m.indices).byteLength / 4};
  }
  function vao(entry, key) {
    if (entry.vaos[key]) return entry.vaos[key];
    const v = gl.createVertexArray(), b = buffers[key], p = entry.program;
    gl.bindVertexArray(v);
    const attribute = (name, buffer, size, stride, offset) => {
      const at = gl.getAttribLocation(p, name);
      if (at < 0 || !buffer) return;
      gl.bindBuffer(gl.ARRAY_BUFFER, buffer); gl.enableVertexAttribArray(at);
      gl.vertexAttribPointer(at, size, gl.FLOAT, false, stride, offset);
    };
    attribute("in_position", b.position, 3, 12, 0);
    attribute("in_normal", b.normal, 3, 12, 0);
    attribute("in_uv", b.material, 2, 20, 0);
    attribute("in_color", b.material, 3, 20, 8);
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, b.index);
    gl.bindVertexArray(null);
    return (entry.vaos[key] = v);
  }
  const textures = D.parts.map((part) => part.maps.map((map) => {
    const t = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, t);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, map.width, map.height, 0, gl.RGBA, gl.FLOAT, new Float32Array(bytes(map.texels)));
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST); gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    return t;
  }));
  // The float target: L_e, alpha = coverage, drawn upside down so row 0 is the picture's top.
  const image = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, image);
  gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, W, H, 0, gl.RGBA, gl.FLOAT, null);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST); gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  const depth = gl.createRenderbuffer();
  gl.bindRenderbuffer(gl.RENDERBUFFER, depth);
  gl.renderbufferStorage(gl.RENDERBUFFER, gl.DEPTH_COMPONENT32F, W, H);
  const target = gl.createFramebuffer();
  gl.bindFramebuffer(gl.FRAMEBUFFER, target);
  gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, image, 0);
  gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, depth);
  if (gl.checkFramebufferStatus(gl.FRAMEBUFFER) !== gl.FRAMEBUFFER_COMPLETE) fail("The float target is incomplete here.");
  const present = link(D.present, "present");
  const presentVao = gl.createVertexArray();
  const L = D.layout;
  const frameData = new ArrayBuffer(L.frame_size), frameUbo = gl.createBuffer();
  const objectData = new ArrayBuffer(L.object_size), objectUbos = D.parts.map(() => gl.createBuffer());

  // -- state the controls change -------------------------------------------------------------
  const state = {camera: JSON.parse(JSON.stringify(D.camera)), specular: D.specular, term: "all",
                 parts: JSON.parse(JSON.stringify(D.parts)), lights: JSON.parse(JSON.stringify(D.lights))};
  const home = JSON.parse(JSON.stringify(D.camera));

  function draw() {
    const cam = state.camera;
    const view = lookAt(cam.eye, cam.target, cam.up);
    const projection = mul([1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1], perspective(cam.fov_y, W / H, cam.near, cam.far));
    // Frame block (uniforms.pack_frame)
    const ff = new Float32Array(frameData), fi = new Int32Array(frameData);
    ff.fill(0);
    const put = (array, offset, values) => { for (let k = 0; k < values.length; ++k) array[offset / 4 + k] = values[k]; };
    put(ff, L.ambient, D.ambient); put(ff, L.eye_attenuation, D.eye_attenuation);
    const point = state.lights.filter((l) => l.type === "point"), directional = state.lights.filter((l) => l.type !== "point");
    put(fi, L.switches, [point.length, directional.length, D.specular_codes[state.specular], D.gouraud ? 1 : 0]);
    const positions = point.map((l) => [0, 1, 2].map((r) => view[4 * r] * l.position[0] + view[4 * r + 1] * l.position[1]
                                                       + view[4 * r + 2] * l.position[2] + view[4 * r + 3]));
    point.forEach((l, j) => {
      put(ff, L.point_lights + j * L.point_stride, l.color.map((c) => c * l.intensity));
      put(ff, L.point_lights + j * L.point_stride + 16, l.attenuation);
    });
    directional.forEach((l, j) => {
      const d = scale3(l.direction, 1 / Math.max(norm(l.direction), 1e-300));
      put(ff, L.directional_lights + j * L.directional_stride,
          [0, 1, 2].map((r) => -(d[0] * view[4 * r] + d[1] * view[4 * r + 1] + d[2] * view[4 * r + 2])));
      put(ff, L.directional_lights + j * L.directional_stride + 16, l.color.map((c) => c * l.intensity));
    });
    gl.bindBuffer(gl.UNIFORM_BUFFER, frameUbo); gl.bufferData(gl.UNIFORM_BUFFER, frameData, gl.DYNAMIC_DRAW);
    gl.bindBufferBase(gl.UNIFORM_BUFFER, D.bindings.frame, frameUbo);

    const entry = meshProgram(state.specular + "/" + state.term);
    gl.bindFramebuffer(gl.FRAMEBUFFER, target);
    gl.viewport(0, 0, W, H);
    const bg = D.background;
    gl.clearColor(bg[0], bg[1], bg[2], 0); gl.clearDepth(1); gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST); gl.depthFunc(gl.LESS); gl.disable(gl.CULL_FACE); gl.disable(gl.BLEND);
    gl.useProgram(entry.program);
    state.parts.forEach((part, k) => {
      const mv = mul(view, modelMatrix(part)), mvp = mul(projection, mv);
      const origin = [mv[3], mv[7], mv[11]];
      const of = new Float32Array(objectData);
      of.fill(0);
      const column = (offset, m) => { for (let c = 0; c < 4; ++c) for (let r = 0; r < 4; ++r) of[offset / 4 + 4 * c + r] = m[4 * r + c]; };
      column(L.model_view_projection, mvp);
      const toShading = mv.slice(); toShading[3] -= origin[0]; toShading[7] -= origin[1]; toShading[11] -= origin[2];
      column(L.model_to_shading, toShading);
      const n = normal3(mv);
      column(L.normal_matrix, [n[0], n[1], n[2], 0, n[3], n[4], n[5], 0, n[6], n[7], n[8], 0, 0, 0, 0, 1]);
      put(of, L.ka, [...part.ka, k]); put(of, L.kd, part.kd); put(of, L.ks, [...part.ks, part.shininess]);
      put(of, L.eye, scale3(origin, -1));
      positions.forEach((p, j) => put(of, L.point_positions + 16 * j, sub(p, origin)));
      gl.bindBuffer(gl.UNIFORM_BUFFER, objectUbos[k]); gl.bufferData(gl.UNIFORM_BUFFER, objectData, gl.DYNAMIC_DRAW);
      gl.bindBufferBase(gl.UNIFORM_BUFFER, D.bindings.object, objectUbos[k]);
      textures[k].forEach((t, u) => { gl.activeTexture(gl.TEXTURE0 + D.map_units[u]); gl.bindTexture(gl.TEXTURE_2D, t); });
      // Front faces are CCW on screen; the y flip (and a mirroring transform) reverses that.
      gl.frontFace(det3(mv) < 0 ? gl.CCW : gl.CW);
      gl.bindVertexArray(vao(entry, part.mesh));
      gl.drawElements(gl.TRIANGLES, buffers[part.mesh].count, gl.UNSIGNED_INT, 0);
    });
    gl.bindVertexArray(null);
    // present.frag: tone map, then the sRGB curve, onto the canvas
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.viewport(0, 0, W, H); gl.disable(gl.DEPTH_TEST); gl.frontFace(gl.CCW);
    gl.useProgram(present);
    gl.activeTexture(gl.TEXTURE0); gl.bindTexture(gl.TEXTURE_2D, image);
    gl.uniform1i(gl.getUniformLocation(present, "image"), 0);
    gl.uniform1i(gl.getUniformLocation(present, "mode"), 0);
    gl.uniform1f(gl.getUniformLocation(present, "exposure_stops"), 0);
    gl.uniform1i(gl.getUniformLocation(present, "tonemap_operator"), D.tonemap);
    gl.bindVertexArray(presentVao);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    gl.bindVertexArray(null);
    const error = gl.getError();
    if (error !== gl.NO_ERROR) fail("WebGL error " + error);
  }
  let pending = false;
  function redraw() { if (!pending) { pending = true; requestAnimationFrame(() => { pending = false; draw(); }); } }

  // -- the mouse: viewer/app/camera.py's turntable orbit and wheel zoom ------------------------
  function rotate(v, axis, angle) {  // Rodrigues: v turned by angle about the unit axis
    const c = Math.cos(angle), s = Math.sin(angle), k = cross(axis, v), d = dot(axis, v);
    return [0, 1, 2].map((i) => v[i] * c + k[i] * s + axis[i] * d * (1 - c));
  }
  function orbit(dx, dy) {
    const cam = state.camera, step = D.orbit.radians_per_pixel, up = unit(cam.up);
    let offset = sub(cam.eye, cam.target);
    offset = rotate(offset, up, D.orbit.yaw_sign * -dx * step);
    const polar = Math.acos(Math.min(Math.max(dot(unit(offset), up), -1), 1));
    const limit = D.orbit.min_polar, newPolar = Math.min(Math.max(polar - dy * step, limit), Math.PI - limit);
    const right = unit(cross(scale3(offset, -1), up));
    offset = rotate(offset, right, D.orbit.yaw_sign * (newPolar - polar));
    cam.eye = add(cam.target, offset);
  }
  function zoom(steps) {
    const cam = state.camera, homeDistance = norm(sub(home.eye, home.target));
    const distance = Math.min(Math.max(norm(sub(cam.eye, cam.target)) * Math.pow(D.orbit.zoom_per_step, steps),
                                       1e-3 * homeDistance), 1e3 * homeDistance);
    cam.eye = add(cam.target, scale3(unit(sub(cam.eye, cam.target)), distance));
  }
  let dragging = null;
  canvas.addEventListener("mousedown", (e) => { dragging = [e.clientX, e.clientY]; e.preventDefault(); });
  window.addEventListener("mouseup", () => { dragging = null; });
  window.addEventListener("mousemove", (e) => {
    if (!dragging) return;
    orbit(e.clientX - dragging[0], e.clientY - dragging[1]);
    dragging = [e.clientX, e.clientY];
    redraw();
  });
  canvas.addEventListener("wheel", (e) => { zoom(-Math.sign(e.deltaY)); redraw(); e.preventDefault(); }, {passive: false});
  canvas.addEventListener("dblclick", () => { state.camera = JSON.parse(JSON.stringify(home)); redraw(); });

  // -- the controls ---------------------------------------------------------------------------
  const panel = document.getElementById("controls");
  let into = panel;  // where row() puts the next control
  function row(label, element) {
    const div = document.createElement("div"), name = document.createElement("label");
    name.textContent = label; div.append(name, element); into.append(div); return element;
  }
  function select(id, label, options, value, onchange) {
    const s = document.createElement("select"); s.id = id;
    options.forEach(([v, text]) => { const o = document.createElement("option"); o.value = v; o.textContent = text; s.append(o); });
    s.value = value; s.addEventListener("change", () => onchange(s.value)); return row(label, s);
  }
  function slider(id, label, min, max, step, get, set) {
    const r = document.createElement("input"); r.type = "range"; r.id = id;
    r.min = min; r.max = max; r.step = step; r.value = get();
    const out = document.createElement("output"); out.textContent = get();
    r.addEventListener("input", () => { set(parseFloat(r.value)); out.textContent = r.value; redraw(); });
    row(label, r).after(out); return r;
  }
  if (D.specular !== "none")
    select("specular", "specular", [["phong", "Phong"], ["blinn", "Blinn-Phong"]], state.specular, (v) => { state.specular = v; redraw(); });
  select("term", "term view", D.terms.map((t) => [t, t]), "all", (v) => { state.term = v; redraw(); });
  function buildPart(k) {
    const part = state.parts[k];
    slider("shininess", "shininess", 1, Math.max(512, part.shininess), 1, () => part.shininess, (v) => { part.shininess = v; });
    ["kd", "ks"].forEach((field) => ["R", "G", "B"].forEach((channel, c) =>
      slider(`${field}_${channel.toLowerCase()}`, `k_${field[1]} ${channel}`, 0, Math.max(1, part[field][c]), 0.01,
             () => part[field][c], (v) => { part[field][c] = v; })));
  }
  function buildLight(k) {
    const light = state.lights[k], extent = Math.max(10, 2 * norm(D.camera.eye));
    ["R", "G", "B"].forEach((channel, c) => slider(`light_${channel.toLowerCase()}`, `colour ${channel}`, 0,
      Math.max(1, light.color[c]), 0.01, () => light.color[c], (v) => { light.color[c] = v; }));
    const field = light.type === "point" ? "position" : "direction";
    ["x", "y", "z"].forEach((axis, c) => slider(`light_${axis}`, `${field} ${axis}`, -extent, extent, 0.05,
      () => light[field][c], (v) => { light[field][c] = v; }));
  }
  function section(title, names, build) {
    if (!names.length) return;
    const heading = document.createElement("h3"); heading.textContent = title; panel.append(heading);
    const choose = select(title + "_choice", title, names.map((n, k) => [k, n]), 0, (v) => { fill(+v); });
    const box = document.createElement("section"); panel.append(box);
    function fill(k) { box.replaceChildren(); into = box; build(k); into = panel; }
    fill(0);
    return choose;
  }
  section("object", state.parts.map((p) => p.name), buildPart);
  section("light", state.lights.map((l, k) => `${k + 1}: ${l.type}`), buildLight);

  // -- hooks for tests (tests/test_webfig_browser.py) ------------------------------------------
  function base64(bytesArray) { let s = ""; for (let i = 0; i < bytesArray.length; i += 32768) s += String.fromCharCode.apply(null, bytesArray.subarray(i, i + 32768)); return btoa(s); }
  window.figure = {
    draw,
    // the canvas as RGBA8, row 0 on top (GL reads the default framebuffer bottom-up)
    canvasPixels() {
      draw();
      const out = new Uint8Array(W * H * 4), flipped = new Uint8Array(W * H * 4);
      gl.bindFramebuffer(gl.FRAMEBUFFER, null);
      gl.readPixels(0, 0, W, H, gl.RGBA, gl.UNSIGNED_BYTE, out);
      for (let y = 0; y < H; ++y) flipped.set(out.subarray((H - 1 - y) * W * 4, (H - y) * W * 4), y * W * 4);
      return base64(flipped);
    },
    // the float target of the latest draw (the canvas's frame) as float32 RGBA, row 0 on top
    // (it is drawn upside down)
    floatPixels() {
      const out = new Float32Array(W * H * 4);
      gl.bindFramebuffer(gl.FRAMEBUFFER, target);
      gl.readPixels(0, 0, W, H, gl.RGBA, gl.FLOAT, out);
      gl.bindFramebuffer(gl.FRAMEBUFFER, null);
      return base64(new Uint8Array(out.buffer));
    },
    state,
  };
  draw();
  status.textContent = `${D.faces.toLocaleString()} triangles. Drag to orbit, wheel to zoom, double-click for the home view.`;
})();

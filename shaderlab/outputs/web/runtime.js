// shaderlab's WebGL2 executor: runs the plan embedded in the page (#shaderlab-data) the way the
// lab's executor runs it, and wires the controls. Everything it needs is in the page.
(function () {
  "use strict";

  const data = JSON.parse(document.getElementById("shaderlab-data").textContent);
  const canvas = document.getElementById("view");
  const errorBox = document.getElementById("errors");
  const gl = canvas.getContext("webgl2", { antialias: false, alpha: false, preserveDrawingBuffer: true });
  const LINE_STRIDE = 100000; // the planner's #line tags: file id * LINE_STRIDE + line
  const MAGENTA = [1, 0, 1, 1];
  const DEFAULT_CLEAR = [0, 0, 0, 1];

  // ------------------------------------------------------------------ built-in uniforms
  // One entry per per-frame uniform of the registry (base/uniforms.py), same names, same values.
  const FRAME_VALUES = {
    iTime: (f) => f.time,
    iGlobalTime: (f) => f.time,
    iTimeDelta: (f) => f.timeDelta,
    iFrame: (f) => f.frame,
    iFrameRate: (f) => (f.timeDelta > 0 ? 1 / f.timeDelta : 0),
    iMouse: (f) => f.mouse,
    iDate: (f) => f.date,
    iChannelTime: (f) => [f.time, f.time, f.time, f.time],
    iSampleRate: (f) => 44100,
    uCameraPos: (f, cam) => cam.uCameraPos,
    uView: (f, cam) => cam.uView,
    uProjection: (f, cam) => cam.uProjection,
    uInvViewProjection: (f, cam) => cam.uInvViewProjection,
    uCameraFov: (f, cam) => cam.uCameraFov,
    u_time: (f) => f.time,
    u_delta: (f) => f.timeDelta,
    u_frame: (f) => f.frame,
    u_date: (f) => f.date,
    u_mouse: (f) => [f.mouse[0], f.mouse[1]],
  };

  function showErrors(lines) {
    if (!lines.length) {
      errorBox.hidden = true;
      errorBox.textContent = "";
      return;
    }
    errorBox.hidden = false;
    errorBox.textContent = lines.join("\n");
  }

  if (!gl) {
    showErrors(["This browser has no WebGL2: the scene cannot run here."]);
    window.shaderlab = { ready: Promise.reject(new Error("no WebGL2")), errors: () => ["no WebGL2"] };
    return;
  }
  const floatTargets = !!gl.getExtension("EXT_color_buffer_float");
  const floatLinear = !!gl.getExtension("OES_texture_float_linear");

  // ------------------------------------------------------------------ curves, camera (pyrr's matrices)

  function evaluate(keys, time) {
    // keys: [[time, [values], interpolation]], as scene/keys.py evaluates them
    if (keys.length === 1 || time <= keys[0][0]) return keys[0][1];
    if (time >= keys[keys.length - 1][0]) return keys[keys.length - 1][1];
    let i = 0;
    for (let j = 0; j < keys.length - 1; j++) if (keys[j][0] <= time) i = j;
    const a = keys[i], b = keys[i + 1];
    const u = (time - a[0]) / (b[0] - a[0]);
    const mode = a[2];
    if (mode === "step") return a[1];
    if (mode === "catmull-rom") {
      const p0 = keys[Math.max(i - 1, 0)][1], p3 = keys[Math.min(i + 2, keys.length - 1)][1];
      const u2 = u * u, u3 = u2 * u;
      return a[1].map((v1, k) => {
        const v0 = p0[k], v2 = b[1][k], v3 = p3[k];
        return 0.5 * (2 * v1 + (-v0 + v2) * u + (2 * v0 - 5 * v1 + 4 * v2 - v3) * u2 + (-v0 + 3 * v1 - 3 * v2 + v3) * u3);
      });
    }
    const w = mode === "smooth" ? u * u * (3 - 2 * u) : u;
    return a[1].map((va, k) => va + (b[1][k] - va) * w);
  }

  function paramAt(param, time) {
    let values = evaluate(param.keys, time);
    if (param.range) values = values.map((v) => Math.min(Math.max(v, param.range[0]), param.range[1]));
    if (param.type === "bool") return values[0] >= 0.5;
    if (param.type === "int") return Math.floor(values[0] + 0.5);
    return param.components === 1 ? values[0] : values.slice();
  }

  function cameraAt(camera, time) {
    let position = camera.position, target = camera.target, fov = camera.fov;
    const keys = camera.keyframes;
    if (keys.length) {
      position = evaluate(keys.map((k) => [k.time, k.position, k.interpolation]), time);
      target = evaluate(keys.map((k) => [k.time, k.target, k.interpolation]), time);
      if (keys.some((k) => k.fov !== null)) {
        const fovs = keys.map((k) => [k.time, [k.fov !== null ? k.fov : camera.fov], k.interpolation]);
        fov = Math.min(Math.max(evaluate(fovs, time)[0], 1e-3), 179);
      }
    }
    return { position, target, up: camera.up, fov, near: camera.near, far: camera.far };
  }

  function orbit(state, dYaw, dPitch, zoom) {
    // planning/camera.py orbit: turn about the target, scale the distance
    const off = [0, 1, 2].map((i) => state.position[i] - state.target[i]);
    const length = Math.hypot(off[0], off[1], off[2]);
    const radius = length * zoom;
    const yaw = Math.atan2(off[0], off[2]) + dYaw;
    let pitch = Math.asin(Math.max(-1, Math.min(1, off[1] / Math.max(length, 1e-9)))) + dPitch;
    pitch = Math.max(-1.5, Math.min(1.5, pitch));
    const dir = [Math.cos(pitch) * Math.sin(yaw), Math.sin(pitch), Math.cos(pitch) * Math.cos(yaw)];
    return Object.assign({}, state, { position: dir.map((d, i) => state.target[i] + radius * d) });
  }

  const sub = (a, b) => a.map((v, i) => v - b[i]);
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const normalize = (a) => { const n = Math.hypot(a[0], a[1], a[2]); return a.map((v) => v / n); };

  function mul4(a, b) {
    // column-major a * b
    const out = new Float64Array(16);
    for (let c = 0; c < 4; c++) for (let r = 0; r < 4; r++) {
      let s = 0;
      for (let k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k];
      out[c * 4 + r] = s;
    }
    return out;
  }

  function invert4(m) {
    const inv = new Float64Array(16);
    const a = Array.from(m);
    const n = 4, aug = [];
    for (let r = 0; r < n; r++) {
      aug.push([]);
      for (let c = 0; c < n; c++) aug[r].push(a[c * 4 + r]);
      for (let c = 0; c < n; c++) aug[r].push(r === c ? 1 : 0);
    }
    for (let c = 0; c < n; c++) {
      let pivot = c;
      for (let r = c + 1; r < n; r++) if (Math.abs(aug[r][c]) > Math.abs(aug[pivot][c])) pivot = r;
      [aug[c], aug[pivot]] = [aug[pivot], aug[c]];
      const p = aug[c][c];
      for (let k = 0; k < 2 * n; k++) aug[c][k] /= p;
      for (let r = 0; r < n; r++) if (r !== c) {
        const f = aug[r][c];
        for (let k = 0; k < 2 * n; k++) aug[r][k] -= f * aug[c][k];
      }
    }
    for (let r = 0; r < n; r++) for (let c = 0; c < n; c++) inv[c * 4 + r] = aug[r][n + c];
    return inv;
  }

  function cameraMatrices(state, aspect) {
    // pyrr's look_at and perspective_projection, column-major as GL takes them
    const f32 = (v) => Math.fround(v);
    const eye = state.position.map(f32), target = state.target.map(f32), up = state.up.map(f32);
    const forward = normalize(sub(target, eye));
    const side = normalize(cross(forward, up));
    const upv = normalize(cross(side, forward));
    const view = new Float64Array([
      side[0], upv[0], -forward[0], 0,
      side[1], upv[1], -forward[1], 0,
      side[2], upv[2], -forward[2], 0,
      -dot(side, eye), -dot(upv, eye), dot(forward, eye), 1,
    ]);
    const near = state.near, far = state.far;
    const ymax = near * Math.tan((state.fov * Math.PI) / 360);
    const xmax = ymax * aspect;
    const proj = new Float64Array([
      near / xmax, 0, 0, 0,
      0, near / ymax, 0, 0,
      0, 0, -(far + near) / (far - near), -1,
      0, 0, (-2 * far * near) / (far - near), 0,
    ]);
    return {
      uView: new Float32Array(view),
      uProjection: new Float32Array(proj),
      uInvViewProjection: new Float32Array(invert4(mul4(proj, view))),
      uCameraPos: new Float32Array(state.position),
      uCameraFov: state.fov,
    };
  }

  // ------------------------------------------------------------------ targets

  const GL_FORMATS = {
    rgba8: [gl.RGBA8, gl.RGBA, gl.UNSIGNED_BYTE],
    r8: [gl.R8, gl.RED, gl.UNSIGNED_BYTE],
    rgba16f: [gl.RGBA16F, gl.RGBA, gl.FLOAT],
    rg16f: [gl.RG16F, gl.RG, gl.FLOAT],
    r16f: [gl.R16F, gl.RED, gl.FLOAT],
    rgba32f: [gl.RGBA32F, gl.RGBA, gl.FLOAT],
    rg32f: [gl.RG32F, gl.RG, gl.FLOAT],
    r32f: [gl.R32F, gl.RED, gl.FLOAT],
  };

  function roundHalfEven(x) {
    const r = Math.round(x);
    return Math.abs(x % 1) === 0.5 && r % 2 !== 0 ? r - 1 : r;
  }

  function resolvedSize(t, screen) {
    if (t.kind === "keyboard") return [256, 3];
    if (t.faces) return [t.faces[0].width, t.faces[0].width];
    if (t.image) return [t.image.width, t.image.height];
    if (t.size) return t.kind === "cube" ? [t.size[0], t.size[0]] : t.size.slice();
    const scale = t.scale === null ? 1 : t.scale;
    return [Math.max(1, roundHalfEven(screen[0] * scale)), Math.max(1, roundHalfEven(screen[1] * scale))];
  }

  function decodeBase64(text) {
    const raw = atob(text);
    const bytes = new Uint8Array(raw.length);
    for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
    return bytes;
  }

  async function decodeImage(image) {
    // texels in the array's row order (row 0 first), as the lab uploads them
    if (image.float32) return new Float32Array(decodeBase64(image.float32).buffer);
    const blob = new Blob([decodeBase64(image.png)], { type: "image/png" });
    const bitmap = await createImageBitmap(blob, { premultiplyAlpha: "none", colorSpaceConversion: "none" });
    return bitmap;
  }

  class Target {
    constructor(name, t, size, decoded) {
      this.name = name;
      this.t = t;
      this.size = size;
      this.format = GL_FORMATS[t.format];
      this.isFloat = t.format.endsWith("f");
      if (this.isFloat && !floatTargets && t.kind !== "keyboard") {
        throw new Error(`target '${name}': ${t.format} needs EXT_color_buffer_float, which this browser lacks`);
      }
      this.bindPoint = t.kind === "3d" ? gl.TEXTURE_3D : t.kind === "cube" ? gl.TEXTURE_CUBE_MAP : gl.TEXTURE_2D;
      this.textures = [];
      this.framebuffers = [];
      this.front = 0;
      this.decoded = decoded;
      for (let i = 0; i < (t.ping_pong ? 2 : 1); i++) this.textures.push(this.makeTexture());
      if (t.kind === "2d") {
        for (const tex of this.textures) this.framebuffers.push(framebufferFor(tex));
      } else if (t.kind === "cube") {
        // a cube pass draws its six faces stacked in one image, then copies them in
        this.faceTexture = gl.createTexture();
        gl.bindTexture(gl.TEXTURE_2D, this.faceTexture);
        gl.texStorage2D(gl.TEXTURE_2D, 1, this.format[0], size[0], 6 * size[0]);
        this.faceFramebuffer = framebufferFor(this.faceTexture);
      } else if (t.kind === "3d") {
        this.layerFramebuffer = gl.createFramebuffer();
      }
    }

    makeTexture() {
      const t = this.t, size = this.size, [internal, format, type] = this.format;
      const tex = gl.createTexture();
      const point = this.bindPoint;
      gl.bindTexture(point, tex);
      gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
      gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
      gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
      gl.pixelStorei(gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE);
      const mip = t.filter === "mipmap";
      const levels = mip ? Math.floor(Math.log2(Math.max(...size))) + 1 : 1;
      if (t.kind === "3d") {
        gl.texStorage3D(point, levels, internal, size[0], size[1], size[2]);
        if (t.volume) {
          const texels = t.volume.uint8 ? decodeBase64(t.volume.uint8) : new Float32Array(decodeBase64(t.volume.float32).buffer);
          gl.texSubImage3D(point, 0, 0, 0, 0, size[0], size[1], size[2], format, type, texels);
        }
      } else if (t.kind === "cube") {
        gl.texStorage2D(point, levels, internal, size[0], size[1]);
        for (let face = 0; face < 6; face++) {
          const target = gl.TEXTURE_CUBE_MAP_POSITIVE_X + face;
          if (this.decoded) gl.texSubImage2D(target, 0, 0, 0, size[0], size[1], format, type, this.decoded[face]);
          else gl.texSubImage2D(target, 0, 0, 0, size[0], size[1], format, type, zeros(t.format, size[0] * size[1]));
        }
      } else {
        gl.texStorage2D(point, levels, internal, size[0], size[1]);
        if (this.decoded) gl.texSubImage2D(point, 0, 0, 0, size[0], size[1], format, type, this.decoded);
      }
      let filter = t.filter === "nearest" ? gl.NEAREST : gl.LINEAR;
      if (this.t.format.endsWith("32f") && !floatLinear) filter = gl.NEAREST;
      gl.texParameteri(point, gl.TEXTURE_MAG_FILTER, filter);
      gl.texParameteri(point, gl.TEXTURE_MIN_FILTER, mip ? gl.LINEAR_MIPMAP_LINEAR : filter);
      if (t.kind !== "cube") {
        const wrap = t.wrap === "repeat" ? gl.REPEAT : t.wrap === "mirror" ? gl.MIRRORED_REPEAT : gl.CLAMP_TO_EDGE;
        gl.texParameteri(point, gl.TEXTURE_WRAP_S, wrap);
        gl.texParameteri(point, gl.TEXTURE_WRAP_T, wrap);
        if (t.kind === "3d") gl.texParameteri(point, gl.TEXTURE_WRAP_R, wrap);
      } else {
        for (const p of [gl.TEXTURE_WRAP_S, gl.TEXTURE_WRAP_T, gl.TEXTURE_WRAP_R]) gl.texParameteri(point, p, gl.CLAMP_TO_EDGE);
      }
      if (mip) gl.generateMipmap(point);
      return tex;
    }

    get frontTexture() { return this.textures[this.front]; }
    get backIndex() { return this.t.ping_pong ? 1 - this.front : 0; }
    swap() { if (this.t.ping_pong) this.front = 1 - this.front; }

    withDepth() {
      if (!this.depth) {
        this.depth = gl.createRenderbuffer();
        gl.bindRenderbuffer(gl.RENDERBUFFER, this.depth);
        gl.renderbufferStorage(gl.RENDERBUFFER, gl.DEPTH_COMPONENT24, this.size[0], this.size[1]);
        for (const fb of this.framebuffers) {
          gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
          gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, this.depth);
        }
      }
      return this.framebuffers;
    }

    afterWrite() {
      const back = this.textures[this.backIndex];
      if (this.t.kind === "cube") {
        const s = this.size[0];
        gl.bindFramebuffer(gl.READ_FRAMEBUFFER, this.faceFramebuffer);
        gl.bindTexture(gl.TEXTURE_CUBE_MAP, back);
        for (let face = 0; face < 6; face++) {
          gl.copyTexSubImage2D(gl.TEXTURE_CUBE_MAP_POSITIVE_X + face, 0, 0, 0, 0, face * s, s, s);
        }
        gl.bindFramebuffer(gl.READ_FRAMEBUFFER, null);
      }
      if (this.t.filter === "mipmap") {
        gl.bindTexture(this.bindPoint, back);
        gl.generateMipmap(this.bindPoint);
      }
    }

    release() {
      for (const fb of this.framebuffers) gl.deleteFramebuffer(fb);
      for (const tex of this.textures) gl.deleteTexture(tex);
      if (this.faceTexture) { gl.deleteFramebuffer(this.faceFramebuffer); gl.deleteTexture(this.faceTexture); }
      if (this.layerFramebuffer) gl.deleteFramebuffer(this.layerFramebuffer);
      if (this.depth) gl.deleteRenderbuffer(this.depth);
    }
  }

  function zeros(format, texels) {
    const comps = data.formats[format][0];
    return format.endsWith("f") ? new Float32Array(texels * comps) : new Uint8Array(texels * comps);
  }

  function framebufferFor(tex) {
    const fb = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, tex, 0);
    gl.clearColor(0, 0, 0, 0); // a buffer starts at zero, as Shadertoy's do
    gl.clear(gl.COLOR_BUFFER_BIT);
    return fb;
  }

  // ------------------------------------------------------------------ programs

  const SAMPLER_TYPES = new Set([gl.SAMPLER_2D, gl.SAMPLER_3D, gl.SAMPLER_CUBE]);

  function compileStage(type, text, files) {
    const shader = gl.createShader(type);
    gl.shaderSource(shader, text);
    gl.compileShader(shader);
    if (gl.getShaderParameter(shader, gl.COMPILE_STATUS)) return { shader };
    const log = gl.getShaderInfoLog(shader) || "compile failed";
    gl.deleteShader(shader);
    return { errors: mapLog(log, files || []) };
  }

  function mapLog(log, files) {
    // ANGLE: "ERROR: 0:100023: 'x' : undeclared identifier" -> "glsl/x.glsl:23: 'x' : undeclared identifier"
    const out = [];
    for (const raw of log.split("\n")) {
      const line = raw.trim();
      if (!line) continue;
      const m = /^(ERROR|WARNING):\s*(\d+):(\d+):\s*(.*)$/.exec(line);
      if (!m) { out.push(line); continue; }
      if (m[1] !== "ERROR") continue;
      let number = parseInt(m[3], 10), source = parseInt(m[2], 10);
      if (number >= LINE_STRIDE) { source = Math.floor(number / LINE_STRIDE); number %= LINE_STRIDE; }
      const file = source >= 1 && source <= files.length ? files[source - 1] : "<generated>";
      out.push(`${file}:${number}: ${m[4]}`);
    }
    return out;
  }

  function buildProgram(p) {
    const vs = compileStage(gl.VERTEX_SHADER, p.stages.vertex, p.files.vertex);
    const fs = compileStage(gl.FRAGMENT_SHADER, p.stages.fragment, p.files.fragment);
    const errors = [].concat(vs.errors || [], fs.errors || []);
    if (errors.length) {
      if (vs.shader) gl.deleteShader(vs.shader);
      if (fs.shader) gl.deleteShader(fs.shader);
      return { errors };
    }
    const program = gl.createProgram();
    gl.attachShader(program, vs.shader);
    gl.attachShader(program, fs.shader);
    gl.linkProgram(program);
    gl.deleteShader(vs.shader);
    gl.deleteShader(fs.shader);
    if (!gl.getProgramParameter(program, gl.LINK_STATUS)) {
      const files = [].concat(p.files.vertex || [], p.files.fragment || []);
      return { errors: [`${files[0] || p.label}: link error: ${gl.getProgramInfoLog(program)}`] };
    }
    const uniforms = {};
    const count = gl.getProgramParameter(program, gl.ACTIVE_UNIFORMS);
    for (let i = 0; i < count; i++) {
      const info = gl.getActiveUniform(program, i);
      const name = info.name.replace(/\[0\]$/, "");
      uniforms[name] = { location: gl.getUniformLocation(program, info.name), type: info.type, size: info.size, last: undefined };
    }
    const prog = { program, uniforms, vao: gl.createVertexArray(), count: 3 };
    if (p.mesh) {
      gl.bindVertexArray(prog.vao);
      const vbo = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, vbo);
      gl.bufferData(gl.ARRAY_BUFFER, decodeBase64(p.mesh.vertices), gl.STATIC_DRAW);
      [["in_position", 3, 0], ["in_normal", 3, 12], ["in_uv", 2, 24]].forEach(([name, n, offset]) => {
        const at = gl.getAttribLocation(program, name);
        if (at >= 0) { gl.enableVertexAttribArray(at); gl.vertexAttribPointer(at, n, gl.FLOAT, false, 32, offset); }
      });
      const ibo = gl.createBuffer();
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, ibo);
      gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, decodeBase64(p.mesh.indices), gl.STATIC_DRAW);
      gl.bindVertexArray(null);
      prog.count = p.mesh.count;
    }
    return { prog };
  }

  function flat(value) {
    if (typeof value === "number" || typeof value === "boolean") return [Number(value)];
    const out = [];
    for (const v of value) { if (typeof v === "number" || typeof v === "boolean") out.push(Number(v)); else out.push(...flat(v)); }
    return out;
  }

  function setUniform(u, value) {
    const key = typeof value === "number" ? value : JSON.stringify(flat(value));
    if (u.last === key) return;
    u.last = key;
    const loc = u.location, v = flat(value);
    switch (u.type) {
      case gl.FLOAT: return gl.uniform1fv(loc, v);
      case gl.FLOAT_VEC2: return gl.uniform2fv(loc, v);
      case gl.FLOAT_VEC3: return gl.uniform3fv(loc, v);
      case gl.FLOAT_VEC4: return gl.uniform4fv(loc, v);
      case gl.INT: case gl.BOOL: return gl.uniform1iv(loc, v.map(Math.round));
      case gl.INT_VEC2: case gl.BOOL_VEC2: return gl.uniform2iv(loc, v.map(Math.round));
      case gl.INT_VEC3: case gl.BOOL_VEC3: return gl.uniform3iv(loc, v.map(Math.round));
      case gl.INT_VEC4: case gl.BOOL_VEC4: return gl.uniform4iv(loc, v.map(Math.round));
      case gl.UNSIGNED_INT: return gl.uniform1uiv(loc, v.map(Math.round));
      case gl.FLOAT_MAT4: return gl.uniformMatrix4fv(loc, false, v);
      case gl.FLOAT_MAT3: return gl.uniformMatrix3fv(loc, false, v);
      case gl.FLOAT_MAT2: return gl.uniformMatrix2fv(loc, false, v);
      default:
        if (SAMPLER_TYPES.has(u.type)) return gl.uniform1i(loc, v[0]);
    }
  }

  // ------------------------------------------------------------------ the executor

  const state = {
    size: data.size.slice(),
    targets: {},
    programs: [],
    errors: [],
    params: Object.assign({}, data.values),
    overridden: new Set(), // parameters a control set: their keys no longer drive them
    keyboard: { down: new Uint8Array(256), toggled: new Uint8Array(256) },
    frame: 0,
    once: [], // per pass: {done, time, camera}
  };
  const paramsByName = {};
  for (const p of data.params) paramsByName[p.name] = p;
  const black = (() => {
    const tex = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, tex);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA8, 1, 1, 0, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
    return tex;
  })();
  const present = buildProgram({
    label: "present",
    files: {},
    stages: {
      vertex: "#version 300 es\nvoid main() { vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2)); gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0); }",
      fragment: "#version 300 es\nprecision highp float;\nuniform sampler2D screen;\nuniform int opaque;\nout vec4 color;\nvoid main() { color = texelFetch(screen, ivec2(gl_FragCoord.xy), 0); if (opaque == 1) color.a = 1.0; }",
    },
  }).prog;

  let decodedImages = {};

  async function decodeAll() {
    decodedImages = {};
    for (const [name, t] of Object.entries(data.targets)) {
      if (t.faces) decodedImages[name] = await Promise.all(t.faces.map(decodeImage));
      else if (t.image) decodedImages[name] = await decodeImage(t.image);
    }
  }

  function makeTargets() {
    for (const t of Object.values(state.targets)) t.release();
    state.targets = {
      screen: new Target("screen", { kind: "2d", format: "rgba8", filter: "linear", wrap: "repeat", ping_pong: false }, state.size, null),
    };
    for (const [name, t] of Object.entries(data.targets)) {
      state.targets[name] = new Target(name, t, resolvedSize(t, state.size), decodedImages[name] || null);
    }
    state.once = data.passes.map(() => ({ done: false, time: null, camera: null }));
    state.keyboard = { down: new Uint8Array(256), toggled: new Uint8Array(256) };
  }

  function compileAll() {
    state.errors = [];
    state.programs = data.passes.map((p) => {
      const built = buildProgram(p);
      if (built.errors) state.errors.push(...built.errors.map((e) => (e.includes(":") ? e : `${p.label}: ${e}`)));
      return built.prog || null;
    });
    showErrors(state.errors);
  }

  function keyboardTexels(down) {
    const kb = state.keyboard;
    const now = new Uint8Array(256);
    for (const code of down) if (code >= 0 && code < 256) now[code] = 1;
    const texels = new Uint8Array(3 * 256);
    for (let c = 0; c < 256; c++) {
      const pressed = now[c] && !kb.down[c];
      if (pressed) kb.toggled[c] ^= 1;
      texels[c] = now[c] * 255;
      texels[256 + c] = pressed ? 255 : 0;
      texels[512 + c] = kb.toggled[c] * 255;
    }
    kb.down = now;
    return texels;
  }

  function setParams(values) {
    const changed = Object.keys(values).filter((k) => JSON.stringify(state.params[k]) !== JSON.stringify(values[k]));
    Object.assign(state.params, values);
    if (!changed.length) return;
    // a once pass reading a changed parameter, or a target a stale bake writes, runs again
    const staleTargets = new Set();
    data.passes.forEach((p, i) => {
      const prog = state.programs[i];
      if (!p.once || !prog) return;
      if (changed.some((name) => name in prog.uniforms) || p.reads.some((t) => staleTargets.has(t))) {
        state.once[i].done = false;
        p.writes.forEach((w) => staleTargets.add(w));
      }
    });
  }

  function applyKeys(time) {
    const changes = {};
    for (const p of data.params) {
      if (p.keys.length && !state.overridden.has(p.name)) changes[p.name] = paramAt(p, time);
    }
    setParams(changes);
  }

  function enabled(p) {
    return p.only_if.every(([name, allowed]) => allowed.some((a) => a === state.params[name]));
  }

  function due(p, once, time, position, rebaked) {
    if (p.reads.some((t) => rebaked.has(t))) return true;
    if (p.every !== null && Math.abs(time - (once.time === null ? time : once.time)) >= p.every) return true;
    if (p.camera_moved === null || position === null || once.camera === null) return false;
    return Math.hypot(position[0] - once.camera[0], position[1] - once.camera[1], position[2] - once.camera[2]) >= p.camera_moved;
  }

  function frame(inputs) {
    let cam = inputs.camera;
    if (!cam && data.camera) cam = cameraAt(data.camera, inputs.time);
    const matrices = cam ? cameraMatrices(cam, state.size[0] / state.size[1]) : {};
    const keyboard = Object.values(state.targets).filter((t) => t.t.kind === "keyboard");
    if (keyboard.length) {
      const texels = keyboardTexels(inputs.keys);
      for (const t of keyboard) {
        gl.bindTexture(gl.TEXTURE_2D, t.frontTexture);
        gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
        gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, 256, 3, gl.RED, gl.UNSIGNED_BYTE, texels);
      }
    }
    const common = {};
    for (const [name, value] of Object.entries(FRAME_VALUES)) {
      const v = value(inputs, matrices);
      if (v !== undefined) common[name] = v;
    }
    Object.assign(common, state.params);
    const cleared = new Set(), depthCleared = new Set(), rebaked = new Set();
    const position = cam ? cam.position.slice() : null;
    data.passes.forEach((p, i) => {
      if (p.only_if.length && !enabled(p)) return;
      const prog = state.programs[i];
      const once = state.once[i];
      if (p.once) {
        if (once.done && !due(p, once, inputs.time, position, rebaked)) return;
        p.writes.forEach((w) => rebaked.add(w));
        once.time = inputs.time;
        if (position) once.camera = position;
      }
      if (!prog) drawMagenta(p);
      else runPass(p, prog, common, cleared, depthCleared);
      if (p.once) once.done = true;
      if (prog) for (const w of p.writes) state.targets[w].swap();
    });
    state.frame += 1;
  }

  function drawMagenta(p) {
    for (const w of p.writes) {
      const t = state.targets[w];
      if (t.t.kind !== "2d") continue;
      gl.bindFramebuffer(gl.FRAMEBUFFER, t.framebuffers[t.backIndex]);
      gl.viewport(0, 0, t.size[0], t.size[1]);
      gl.clearColor(...MAGENTA);
      gl.clear(gl.COLOR_BUFFER_BIT);
      t.swap();
    }
  }

  function staticValues(p, prog) {
    if (prog.values) return prog.values;
    const size = state.targets[p.writes[0]].size;
    const values = {
      iResolution: [size[0], size[1], size.length > 2 ? size[2] : 1],
      u_resolution: [size[0], size[1]],
      uUVTransform: [1, 1, 0, 0],
      uFragCoordOffset: [0, 0],
      uModel: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1],
    };
    for (const [uniform, target, unit] of p.bindings) {
      values[uniform] = unit;
      values[`${uniform}Resolution`] = state.targets[target].size.slice(0, 2);
    }
    p.channels.forEach((target, channel) => { if (target !== null) values[`iChannel${channel}`] = p.units[target]; });
    for (const [channel, unit] of p.black) values[`iChannel${channel}`] = unit;
    const resolutions = [];
    p.channels.forEach((target) => {
      const s = target !== null ? state.targets[target].size : [0, 0, 0];
      resolutions.push(s[0], s[1], target === null ? 0 : s.length > 2 ? s[2] : 1);
    });
    values.iChannelResolution = resolutions;
    if (p.kind === "compute") values.uImageSize = [size[0], size[1], size.length > 2 ? size[2] : 1];
    prog.values = values;
    return values;
  }

  function runPass(p, prog, common, cleared, depthCleared) {
    const first = state.targets[p.writes[0]];
    const size = first.size;
    const values = staticValues(p, prog);
    gl.useProgram(prog.program);
    for (const [, target, unit] of p.bindings) {
      const t = state.targets[target];
      gl.activeTexture(gl.TEXTURE0 + unit);
      gl.bindTexture(t.bindPoint, t.frontTexture);
    }
    for (const [channel, unit] of p.black) {
      if (!(`iChannel${channel}` in prog.uniforms)) continue;
      gl.activeTexture(gl.TEXTURE0 + unit);
      gl.bindTexture(gl.TEXTURE_2D, black);
    }
    gl.activeTexture(gl.TEXTURE0);
    for (const [name, u] of Object.entries(prog.uniforms)) {
      let value = values[name];
      if (value === undefined) value = common[name];
      if (value === undefined) continue;
      setUniform(u, value);
    }
    gl.bindVertexArray(prog.vao);
    if (p.fallback) return runKernel(prog, first);
    const mesh = p.kind === "mesh";
    const back = first.backIndex;
    const fb = first.t.kind === "cube" ? first.faceFramebuffer : mesh ? first.withDepth()[back] : first.framebuffers[back];
    gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
    if (first.t.kind === "cube") gl.viewport(0, 0, size[0], 6 * size[0]);
    else gl.viewport(0, 0, size[0], size[1]);
    const key = `${p.writes[0]}/${back}`;
    let clear = p.clear;
    if (clear === null) clear = cleared.has(key) ? false : DEFAULT_CLEAR;
    if (clear !== false) {
      gl.clearColor(...clear);
      gl.clearDepth(1);
      gl.clear(gl.COLOR_BUFFER_BIT | (mesh ? gl.DEPTH_BUFFER_BIT : 0));
      if (mesh) depthCleared.add(key);
    }
    if (mesh && !depthCleared.has(key)) {
      gl.clearDepth(1);
      gl.clear(gl.DEPTH_BUFFER_BIT);
      depthCleared.add(key);
    }
    cleared.add(key);
    if (mesh) {
      if (p.depth) gl.enable(gl.DEPTH_TEST);
      if (p.cull) gl.enable(gl.CULL_FACE);
      gl.drawElements(gl.TRIANGLES, prog.count, gl.UNSIGNED_INT, 0);
      gl.disable(gl.DEPTH_TEST);
      gl.disable(gl.CULL_FACE);
    } else {
      gl.drawArrays(gl.TRIANGLES, 0, 3);
    }
    first.afterWrite();
  }

  function runKernel(prog, target) {
    // a compute kernel planned as a fragment shader: drawn over the target, a 3D one layer by layer;
    // a texel the kernel does not store is discarded and keeps its value, as with compute
    const back = target.textures[target.backIndex];
    const base = prog.uniforms.shaderlab_slice_base;
    const [nx, ny] = target.size;
    gl.viewport(0, 0, nx, ny);
    if (target.t.kind !== "3d") {
      if (base) setUniform(base, 0);
      gl.bindFramebuffer(gl.FRAMEBUFFER, target.framebuffers[target.backIndex]);
      gl.drawArrays(gl.TRIANGLES, 0, 3);
      target.afterWrite();
      return;
    }
    gl.bindFramebuffer(gl.FRAMEBUFFER, target.layerFramebuffer);
    for (let z = 0; z < target.size[2]; z++) {
      gl.framebufferTextureLayer(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, back, 0, z);
      if (base) setUniform(base, z);
      gl.drawArrays(gl.TRIANGLES, 0, 3);
    }
    target.afterWrite();
  }

  function show() {
    const screen = state.targets.screen;
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.viewport(0, 0, canvas.width, canvas.height);
    gl.useProgram(present.program);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, screen.frontTexture);
    setUniform(present.uniforms.screen, 0);
    if (present.uniforms.opaque) setUniform(present.uniforms.opaque, data.alpha ? 0 : 1);
    gl.bindVertexArray(present.vao);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
  }

  function readPixels() {
    const screen = state.targets.screen;
    const [w, h] = screen.size;
    const raw = new Uint8Array(w * h * 4);
    gl.bindFramebuffer(gl.FRAMEBUFFER, screen.framebuffers[screen.front]);
    gl.pixelStorei(gl.PACK_ALIGNMENT, 1);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, raw);
    const out = new Uint8Array(w * h * 4);
    for (let y = 0; y < h; y++) out.set(raw.subarray((h - 1 - y) * w * 4, (h - y) * w * 4), y * w * 4);
    if (!data.alpha) for (let i = 3; i < out.length; i += 4) out[i] = 255;
    return out;
  }

  function resize(width, height) {
    if (width === state.size[0] && height === state.size[1]) return;
    state.size = [width, height];
    canvas.width = width;
    canvas.height = height;
    makeTargets();
    for (const prog of state.programs) if (prog) prog.values = null;
  }

  function offlineInputs(start, index) {
    // lab/inputs.py offline_inputs: the fixed-step clock, the scene's iMouse and keys, the fixed iDate
    const t = start + index / data.fps;
    let mouse = [0, 0, 0, 0];
    if (data.mouse) {
      const [x, y, cx, cy] = data.mouse;
      mouse = [x, y, Math.abs(cx), index === 0 ? Math.abs(cy) : -Math.abs(cy)];
    }
    return { time: t, timeDelta: 1 / data.fps, frame: index, mouse, date: data.date.concat([t % 86400]), camera: null, keys: data.keys };
  }

  // ------------------------------------------------------------------ the interactive clock and controls

  const pointer = { mouse: [0, 0, 0, 0], pressed: false, clicked: false, offset: [0, 0, 1], from: null };
  const held = new Set();
  const clock = { playing: true, time: 0, last: null, frameMs: [], start: 0 };

  function liveInputs(dt) {
    const mouse = pointer.mouse.slice();
    if (pointer.pressed && !pointer.clicked) mouse[3] = -Math.abs(mouse[3]);
    pointer.clicked = false;
    let camera = null;
    if (data.camera) {
      camera = cameraAt(data.camera, clock.time);
      const [yaw, pitch, zoom] = pointer.offset;
      if (yaw !== 0 || pitch !== 0 || zoom !== 1) camera = orbit(camera, yaw, pitch, zoom);
    }
    const t = clock.time;
    return { time: t, timeDelta: dt, frame: state.frame, mouse, date: data.date.concat([t % 86400]), camera, keys: Array.from(held) };
  }

  function liveFrame(dt) {
    const started = performance.now();
    applyKeys(clock.time);
    frame(liveInputs(dt));
    show();
    clock.frameMs.push(performance.now() - started);
    if (clock.frameMs.length > 30) clock.frameMs.shift();
    const mean = clock.frameMs.reduce((a, b) => a + b, 0) / clock.frameMs.length;
    document.getElementById("readout").textContent =
      `t = ${clock.time.toFixed(2)} s, frame ${state.frame}, ${mean.toFixed(1)} ms/frame`;
    timeSlider.value = String(clock.time);
  }

  let busy = false; // a fixed-step render owns the context; the live loop waits
  function tick(now) {
    if (!busy && clock.playing) {
      const dt = clock.last === null ? 1 / data.fps : Math.min((now - clock.last) / 1000, 0.25);
      clock.time += clock.last === null ? 0 : dt;
      liveFrame(dt);
    }
    clock.last = clock.playing ? now : null;
    requestAnimationFrame(tick);
  }

  function redrawIfPaused() {
    if (!clock.playing && !busy) liveFrame(1 / data.fps);
  }

  function renderPixels(event) {
    const rect = canvas.getBoundingClientRect();
    return [((event.clientX - rect.left) * canvas.width) / rect.width, ((rect.bottom - event.clientY) * canvas.height) / rect.height];
  }

  canvas.addEventListener("pointerdown", (e) => {
    const [x, y] = renderPixels(e);
    pointer.pressed = pointer.clicked = true;
    pointer.mouse = [x, y, x, y];
    pointer.from = [x, y];
    canvas.setPointerCapture(e.pointerId);
    canvas.focus();
    redrawIfPaused();
  });
  canvas.addEventListener("pointermove", (e) => {
    if (!pointer.pressed) return;
    const [x, y] = renderPixels(e);
    pointer.mouse[0] = x;
    pointer.mouse[1] = y;
    if (pointer.from) {
      const [yaw, pitch, zoom] = pointer.offset;
      pointer.offset = [yaw - (x - pointer.from[0]) * 0.01, pitch - (y - pointer.from[1]) * 0.01, zoom];
      pointer.from = [x, y];
    }
    redrawIfPaused();
  });
  canvas.addEventListener("pointerup", () => {
    pointer.pressed = false;
    pointer.mouse[2] = -Math.abs(pointer.mouse[2]);
    pointer.mouse[3] = -Math.abs(pointer.mouse[3]);
    pointer.from = null;
    redrawIfPaused();
  });
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    const notches = -Math.sign(e.deltaY);
    pointer.offset = [pointer.offset[0], pointer.offset[1], pointer.offset[2] * Math.pow(0.9, notches)];
    redrawIfPaused();
  }, { passive: false });
  canvas.addEventListener("keydown", (e) => { held.add(e.keyCode); e.preventDefault(); });
  canvas.addEventListener("keyup", (e) => { held.delete(e.keyCode); e.preventDefault(); });

  const playButton = document.getElementById("play");
  const timeSlider = document.getElementById("time");
  timeSlider.max = String(Math.max(20, (2 * data.frames) / data.fps));
  playButton.addEventListener("click", () => {
    clock.playing = !clock.playing;
    playButton.textContent = clock.playing ? "Pause" : "Play";
  });
  document.getElementById("step").addEventListener("click", () => {
    clock.playing = false;
    playButton.textContent = "Play";
    clock.time += 1 / data.fps;
    liveFrame(1 / data.fps);
  });
  document.getElementById("restart").addEventListener("click", () => {
    makeTargets();
    state.frame = 0;
    clock.time = 0;
    redrawIfPaused();
  });
  timeSlider.addEventListener("input", () => {
    clock.time = parseFloat(timeSlider.value);
    redrawIfPaused();
  });

  // one control per parameter, of the kind lab/controls.py control_kind gives it
  const controls = {};

  function clampValue(param, value) {
    // lab/controls.py control_value: clamped to the range, ints rounded
    const clamp = (v) => (param.range ? Math.min(Math.max(Number(v), param.range[0]), param.range[1]) : Number(v));
    if (param.type === "bool") return !!value;
    if (Array.isArray(value)) return value.map(clamp);
    const v = clamp(value);
    return param.type === "int" ? Math.round(v) : v;
  }

  const toHex = (c) => "#" + c.slice(0, 3).map((v) => Math.round(Math.min(Math.max(v, 0), 1) * 255).toString(16).padStart(2, "0")).join("");
  const fromHex = (hex) => [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16) / 255);

  function buildControls() {
    const box = document.getElementById("controls");
    for (const param of data.params) {
      const label = document.createElement("label");
      label.textContent = param.name;
      label.title = param.doc;
      const cell = document.createElement("div");
      cell.className = "value";
      const inputs = [];
      const make = (type, component) => {
        const input = document.createElement("input");
        input.type = type;
        input.dataset.param = param.name;
        if (component !== undefined) input.dataset.component = String(component);
        if (param.range && (type === "range" || type === "number")) {
          input.min = String(param.range[0]);
          input.max = String(param.range[1]);
        }
        input.step = param.type === "int" ? "1" : type === "range" ? String((param.range[1] - param.range[0]) / 1000) : "any";
        input.addEventListener("input", () => userSet(param.name, readControl(param)));
        cell.appendChild(input);
        inputs.push(input);
        return input;
      };
      const kind = param.control;
      if (kind === "checkbox") make("checkbox");
      else if (kind === "color") make("color");
      else if (kind === "slider" || kind === "int_slider") make("range");
      else if (kind === "field" || kind === "int_field") make("number");
      else for (let c = 0; c < param.components; c++) make(kind === "vector_slider" ? "range" : "number", c);
      const readout = document.createElement("span");
      cell.appendChild(readout);
      controls[param.name] = { inputs, readout };
      box.appendChild(label);
      box.appendChild(cell);
      writeControl(param, state.params[param.name]);
    }
  }

  function readControl(param) {
    const { inputs } = controls[param.name];
    if (param.control === "checkbox") return inputs[0].checked;
    if (param.control === "color") {
      const rgb = fromHex(inputs[0].value);
      return param.components === 4 ? rgb.concat([state.params[param.name][3]]) : rgb;
    }
    const values = inputs.map((i) => parseFloat(i.value));
    return param.components === 1 ? values[0] : values;
  }

  function writeControl(param, value) {
    const { inputs, readout } = controls[param.name];
    if (param.control === "checkbox") inputs[0].checked = !!value;
    else if (param.control === "color") inputs[0].value = toHex(value);
    else if (param.components === 1) inputs[0].value = String(value);
    else value.forEach((v, i) => { inputs[i].value = String(v); });
    const shown = (v) => (typeof v === "number" ? (Number.isInteger(v) ? String(v) : v.toFixed(3)) : String(v));
    readout.textContent = Array.isArray(value) ? value.map(shown).join(", ") : shown(value);
  }

  function userSet(name, value) {
    const param = paramsByName[name];
    if (!param) {
      throw new Error(`no parameter '${name}'; parameters: ${Object.keys(paramsByName).join(", ") || "(none)"}`);
    }
    const v = clampValue(param, value);
    state.overridden.add(name);
    setParams({ [name]: v });
    writeControl(param, v);
    redrawIfPaused();
  }

  function applyPreset(name) {
    const values = {};
    for (const p of data.params) values[p.name] = p.default;
    if (name) {
      if (!(name in data.presets)) throw new Error(`no preset '${name}'; presets: ${Object.keys(data.presets).join(", ") || "(none)"}`);
      Object.assign(values, data.presets[name]);
    }
    state.overridden = new Set();
    setParams(values);
    for (const p of data.params) writeControl(p, state.params[p.name]);
    redrawIfPaused();
  }

  function buildPresets() {
    const select = document.getElementById("preset");
    const names = Object.keys(data.presets);
    if (!names.length) { document.getElementById("preset-box").hidden = true; return; }
    for (const name of [""].concat(names)) {
      const option = document.createElement("option");
      option.value = name;
      option.textContent = name || "(defaults)";
      select.appendChild(option);
    }
    select.value = data.preset || "";
    select.addEventListener("change", () => applyPreset(select.value || null));
  }

  // ------------------------------------------------------------------ the page's API

  async function render(options = {}) {
    const time = options.time === undefined ? 0 : Number(options.time);
    const frames = options.frames === undefined ? data.frames : Math.floor(Number(options.frames));
    busy = true;
    try {
      resize(options.width || state.size[0], options.height || state.size[1]);
      makeTargets();
      state.frame = 0;
      const started = performance.now();
      for (let i = 0; i < frames; i++) {
        applyKeys(time + i / data.fps);
        frame(offlineInputs(time, i));
      }
      show();
      const pixels = new Uint8Array(4);
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixels); // waits for the frames
      const ms = performance.now() - started;
      clock.playing = false;
      playButton.textContent = "Play";
      clock.time = time + (frames - 1) / data.fps;
      return { frames, ms, msPerFrame: ms / Math.max(frames, 1), errors: state.errors.slice() };
    } finally {
      busy = false;
    }
  }

  const ready = (async () => {
    document.getElementById("description").textContent = data.description;
    canvas.width = state.size[0];
    canvas.height = state.size[1];
    canvas.style.setProperty("--display-width", `${Math.max(state.size[0], Math.min(2 * state.size[0], 720))}px`);
    await decodeAll();
    makeTargets();
    compileAll();
    buildControls();
    buildPresets();
    requestAnimationFrame(tick);
  })();

  window.shaderlab = {
    ready,
    data,
    render: async (options) => { await ready; return render(options); },
    readPixels,
    set: (values) => { for (const [k, v] of Object.entries(values)) userSet(k, v); },
    preset: applyPreset,
    play: () => { clock.playing = true; playButton.textContent = "Pause"; },
    pause: () => { clock.playing = false; playButton.textContent = "Play"; },
    errors: () => state.errors.slice(),
    params: () => Object.assign({}, state.params),
  };
})();

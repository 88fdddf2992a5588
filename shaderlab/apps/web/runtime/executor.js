  // ------------------------------------------------------------------ the executor

  const state = {
    size: [1, 1],
    targets: {},
    programs: [],
    errors: [],
    params: {},
    overridden: new Set(), // parameters a control set: their keys no longer drive them
    keyboard: { down: new Uint8Array(256), toggled: new Uint8Array(256) },
    frame: 0,
    once: [], // per pass: {done, time, camera}
  };
  const paramsByName = {};

  function initState() {
    state.size = data.size.slice();
    state.params = Object.assign({}, data.values);
    for (const p of data.params) paramsByName[p.name] = p;
  }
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


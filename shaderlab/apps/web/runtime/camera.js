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


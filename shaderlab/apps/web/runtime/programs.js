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
      const mesh = p.mesh.plane ? plane(p.mesh.plane.size, p.mesh.plane.segments) : null;
      gl.bufferData(gl.ARRAY_BUFFER, mesh ? mesh.vertices : decodeBase64(p.mesh.vertices), gl.STATIC_DRAW);
      [["in_position", 3, 0], ["in_normal", 3, 12], ["in_uv", 2, 24]].forEach(([name, n, offset]) => {
        const at = gl.getAttribLocation(program, name);
        if (at >= 0) { gl.enableVertexAttribArray(at); gl.vertexAttribPointer(at, n, gl.FLOAT, false, 32, offset); }
      });
      const ibo = gl.createBuffer();
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, ibo);
      gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, mesh ? mesh.indices : decodeBase64(p.mesh.indices), gl.STATIC_DRAW);
      gl.bindVertexArray(null);
      prog.count = mesh ? mesh.indices.length : p.mesh.count;
    }
    return { prog };
  }

  function linspace(start, stop, num) {
    // numpy's linspace in float64, then float32 (the last value exactly `stop`)
    const step = (stop - start) / (num - 1);
    return Array.from({ length: num }, (_, i) => Math.fround(i === num - 1 ? stop : i * step + start));
  }

  function plane(size, segments) {
    // scene/mesh.py plane(): x-z, centred, normal +y, uv (0, 0) at (-x, -z), counter-clockwise from +y
    const [nx, nz] = segments;
    const xs = linspace(-size[0] / 2, size[0] / 2, nx + 1), zs = linspace(-size[1] / 2, size[1] / 2, nz + 1);
    const us = linspace(0, 1, nx + 1), vs = linspace(0, 1, nz + 1);
    const vertices = new Float32Array((nx + 1) * (nz + 1) * 8);
    for (let j = 0; j <= nz; j++) for (let i = 0; i <= nx; i++) {
      vertices.set([xs[i], 0, zs[j], 0, 1, 0, us[i], vs[j]], (j * (nx + 1) + i) * 8);
    }
    const indices = new Uint32Array(nx * nz * 6);
    let k = 0;
    for (let j = 0; j < nz; j++) for (let i = 0; i < nx; i++) {
      const a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = a + nx + 2;
      indices.set([a, c, b, b, c, d], k);
      k += 6;
    }
    return { vertices, indices };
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


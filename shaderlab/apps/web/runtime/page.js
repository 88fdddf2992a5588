  // ------------------------------------------------------------------ the interactive clock and controls

  const pointer = { mouse: [0, 0, 0, 0], pressed: false, clicked: false, offset: [0, 0, 1], from: null };
  const held = new Set();
  const clock = { playing: true, time: 0, last: null, frameMs: [], start: 0 };

  function pointerState() {
    // what the next live frame gets (lab/pointer.py Pointer.frame_mouse and Pointer.camera)
    const mouse = pointer.mouse.slice();
    if (pointer.pressed && !pointer.clicked) mouse[3] = -Math.abs(mouse[3]);
    let camera = null;
    if (data.camera) {
      camera = cameraAt(data.camera, clock.time);
      const [yaw, pitch, zoom] = pointer.offset;
      if (yaw !== 0 || pitch !== 0 || zoom !== 1) camera = orbit(camera, yaw, pitch, zoom);
    }
    return { mouse, camera, keys: Array.from(held), time: clock.time };
  }

  function liveInputs(dt) {
    const { mouse, camera } = pointerState();
    pointer.clicked = false;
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
    const shown = (v) => (typeof v === "number" && param.type !== "int" ? v.toFixed(3) : String(v));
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
      timeSlider.value = String(clock.time);
      document.getElementById("readout").textContent =
        `t = ${clock.time.toFixed(2)} s, frame ${frames - 1} (fixed step), ${(ms / Math.max(frames, 1)).toFixed(1)} ms/frame`;
      return { frames, ms, msPerFrame: ms / Math.max(frames, 1), errors: state.errors.slice() };
    } finally {
      busy = false;
    }
  }

  const ready = (async () => {
    data = await loadData();
    initState();
    timeSlider.max = String(Math.max(20, (2 * data.frames) / data.fps));
    if (new URLSearchParams(location.search).has("paused")) {
      clock.playing = false;
      playButton.textContent = "Play";
    }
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
    data: () => data,
    render: async (options) => { await ready; return render(options); },
    readPixels,
    set: (values) => { for (const [k, v] of Object.entries(values)) userSet(k, v); },
    preset: applyPreset,
    play: () => { clock.playing = true; playButton.textContent = "Pause"; },
    pause: () => { clock.playing = false; playButton.textContent = "Play"; },
    errors: () => state.errors.slice(),
    live: () => { const s = pointerState(); return Object.assign(s, { camera: s.camera && s.camera.position }); },
    params: () => Object.assign({}, state.params),
  };
})();

// shaderlab's WebGL2 executor: runs the plan embedded in the page (#shaderlab-data, gzipped JSON
// in base64) the way the lab's executor runs it, and wires the controls. Everything it needs is in
// the page. The files of this folder are one script, joined in order: core, camera, targets,
// programs, executor, page.
(function () {
  "use strict";

  let data = null; // the page's plan and controls, once loadData has read them

  async function loadData() {
    const packed = document.getElementById("shaderlab-data").textContent.trim();
    const stream = new Blob([decodeBase64(packed)]).stream().pipeThrough(new DecompressionStream("gzip"));
    return JSON.parse(await new Response(stream).text());
  }

  function decodeBase64(text) {
    const raw = atob(text);
    const bytes = new Uint8Array(raw.length);
    for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
    return bytes;
  }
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


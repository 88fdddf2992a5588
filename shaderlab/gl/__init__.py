"""The GL layer: the only place that calls OpenGL.

`context` makes contexts (a headless backend: EGL, OSMesa, CGL, WGL, or a hidden window; or a
visible glfw window); `executor` builds and reuses GL objects by the plan's keys, runs the pass
loop, swaps ping-pong pairs and reads targets back. It knows nothing of where its context came
from, and imports only the layers below it (planning, scene, source, base).
"""

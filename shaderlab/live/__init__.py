"""The live front end: `shaderlab live`, the scene in a glfw window with hot reload.

`window` is the app (input, views, the pixel inspector, recording), `panel` the Dear ImGui
parameter panel, `imgui_renderer` its GL side, `probe` the inspector's words. It is a client of
the lab layer; nothing below imports it.
"""

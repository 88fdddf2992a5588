"""The base layer: the vocabulary every other layer shares, importing nothing of shaderlab.

Errors with their exit codes (`errors`), where the shipped `glsl/` and `scenes/` folders are and how
paths are shown (`paths`), atomic file writes (`files`), the one TOML writer (`tomlwrite`), colour
spaces (`color`), the polling file watcher (`watch`) and the one registry of built-in uniforms
(`uniforms`: name, GLSL type, which pass kinds see it, how its value is made), which the scene
layer consults for reserved names and the planner for declarations. No GL, no numpy at import.
"""

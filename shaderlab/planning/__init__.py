"""The planning layer: a `Scene`, an output size and defines in, a `Plan` out; pure data, no GL.

`plan` decides the target specs, assembles every stage's source (with the uniform declarations
from the one registry) and its cache key, the bindings, clears, once keys and whether frames
depend on each other; `camera` builds the camera matrices (pyrr) and the orbit and keyframe
paths. It imports `shaderlab.scene`, `shaderlab.source` and `shaderlab.base`; the GL layer
executes what it plans.
"""

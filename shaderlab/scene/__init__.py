"""The scene layer: the model (`Scene`, pure data) and its file formats, registered by name.

It owns scene files and everything a scene reads before any GL: TOML scenes (`toml`), single GLSL
files with Shadertoy's and glslViewer's conventions (`single_file`, `channels`, `annotations`),
Shadertoy exports (`shadertoy`), keyframes, the keyboard texture's layout, textures, cube maps and
meshes as numpy arrays. It imports only `shaderlab.base` and `shaderlab.source`; nothing here
touches GL. `formats` names each format's reader and imports its module when a scene first needs it.
"""

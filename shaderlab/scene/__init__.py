"""The scene layer: the model (`Scene`, pure data) and its file formats, registered by name.

It owns scene files and everything a scene reads before any GL: TOML scenes (`toml`), single GLSL
files with Shadertoy's and glslViewer's conventions (`single_file`, `channels`, `annotations`),
Shadertoy exports (`shadertoy`), keyframes, the keyboard texture's layout, textures, cube maps and
meshes as numpy arrays. It imports only `shaderlab.base` and `shaderlab.source`; nothing here
touches GL. Importing the package registers every format with `formats`.
"""

from . import channels, shadertoy, single_file, toml  # noqa: F401  (each registers its readers)

"""The scene layer: the model (`Scene`, pure data) and its file formats, registered by name.

It owns scene files and everything a scene reads before any GL: TOML scenes (`toml`), single GLSL
files with Shadertoy's and glslViewer's conventions (`single_file`, `channels`, `annotations`),
Shadertoy exports (`shadertoy`), keyframes, the keyboard texture's layout, textures, cube maps and
meshes as numpy arrays. It imports only `shaderlab.base` and `shaderlab.source`; nothing here
touches GL. Importing the package registers every format's readers with `formats`, by module
name: a format's module is imported when a scene first needs one of its readers.
"""

from . import formats

formats.register_lazy("toml-text", f"{__name__}.toml", "scene_from_toml_text")
formats.register_lazy("toml-file", f"{__name__}.toml", "load_toml_file", (".toml",))
formats.register_lazy("glsl-text", f"{__name__}.single_file", "scene_from_glsl_text")
formats.register_lazy("glsl-file", f"{__name__}.single_file", "load_glsl_file")
formats.register_lazy("file-channels", f"{__name__}.channels", "add_file_channels")
formats.register_lazy("shadertoy-json", f"{__name__}.shadertoy", "load_shadertoy_file", (".json",))

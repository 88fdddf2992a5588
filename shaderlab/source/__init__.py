"""The GLSL source layer: text in, text out, no GL.

The preprocessor as far as shaderlab needs it (`preprocess`: comments, conditionals) and program
assembly (`assemble`: `#include` resolution relative to the including file then the search path,
each file once, cycles shown as a chain; `#version`, defines and `#line` directives in that order;
mapping a driver log back to `file:line`). It imports only `shaderlab.base`.
"""

"""Programs: compile and link a pass's stages, map the driver's log back to the files and lines
the user wrote, and set uniforms (only those that changed since the program's last draw)."""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Any

from ..base.errors import CompileError, ShaderlabError
from ..base.paths import display_path
from ..planning.plan import PassPlan
from ..scene.model import FullscreenPass, MeshPass
from ..source.assemble import Expanded, diagnostics, format_diagnostics
from .resources import Meshes

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["Program", "compile_program", "compile_error", "set_uniforms"]

STAGE_HEADER = re.compile(r"^(vertex_shader|fragment_shader|compute_shader|geometry_shader)\s*\n=+\s*$", re.M)


class Program:
    """A compiled and linked program, with what a frame needs to run it."""

    def __init__(self, plan: PassPlan, program: Any, vao: Any = None):
        import moderngl

        self.key = plan.key
        self.identity = plan.identity
        self.program = program
        self.expanded = {s.name: s.expanded for s in plan.stages if s.expanded is not None}
        self.vao = vao
        self.local_size = plan.local_size
        self.mesh = plan.mesh
        self.uniforms = {name: program[name] for name in program if isinstance(program[name], moderngl.Uniform)}
        self.last_values: dict[str, Any] = {}

    def release(self) -> None:
        if self.vao is not None:
            self.vao.release()
        self.program.release()


def compile_program(ctx: Any, p: PassPlan, meshes: Meshes) -> Program:
    """The pass's program, compiled and linked, with its vertex array; a CompileError otherwise."""
    import moderngl

    texts = {s.name: s.text for s in p.stages}
    expanded = {s.name: s.expanded for s in p.stages if s.expanded is not None}
    try:
        if "compute" in texts:
            program = ctx.compute_shader(texts["compute"])
        else:
            program = ctx.program(vertex_shader=texts["vertex"], fragment_shader=texts["fragment"])
    except moderngl.Error as err:
        raise compile_error(str(err), expanded) from None
    try:
        vao = None
        if isinstance(p.spec, FullscreenPass) or p.fallback:
            vao = ctx.vertex_array(program, [])
        elif isinstance(p.spec, MeshPass):
            vao = meshes.vertex_array(p, program)
    except ShaderlabError:
        program.release()
        raise
    return Program(p, program, vao)


def compile_error(log: str, expanded: dict[str, Expanded]) -> CompileError:
    """The driver's log as a CompileError: each line mapped back to its file and line, or a link error."""
    if log.lstrip().startswith("GLSL Linker failed"):
        lines = [line.strip() for line in log.splitlines()[1:]]
        messages = [
            re.sub(r"^(error|warning):\s*", "", line)
            for line in lines
            if line and line != "Program" and set(line) != {"="}
        ]
        where = ", ".join(display_path(e.root) for e in expanded.values())
        return CompileError(f"{where}: link error: " + "; ".join(messages))
    sections = STAGE_HEADER.split(log)
    diags = []
    if len(sections) > 1:
        for stage_name, body in zip(sections[1::2], sections[2::2], strict=False):
            stage = stage_name.split("_")[0]
            if stage in expanded:
                diags += diagnostics(body, expanded[stage])
    else:
        first = next(iter(expanded.values()))
        diags = diagnostics(log, first)
    if not diags:
        where = display_path(next(iter(expanded.values())).root)
        return CompileError(f"{where}: {log.strip()}")
    text = format_diagnostics(diags)
    if all(d.path is None for d in diags):
        where = ", ".join(display_path(e.root) for e in expanded.values())
        text = f"{where}: link error: " + text
    return CompileError(text, diags)


def set_uniforms(prog: Program, common: dict[str, Any], local: dict[str, Any]) -> None:
    """Set every uniform the program kept (pass values first, then frame values).

    Names the compiler dropped or the program never declared are skipped; a
    value equal to the one set last frame is not sent again.
    """
    last = prog.last_values
    for name, uniform in prog.uniforms.items():
        value = local.get(name)
        if value is None:
            value = common.get(name)
            if value is None:
                continue
        if getattr(value, "ndim", 0) > 0:  # a numpy array (numpy is loaded wherever one was made)
            data = np.ascontiguousarray(value, "f4").tobytes()[: uniform.array_length * uniform.dimension * 4]
            if last.get(name) != data:
                uniform.write(data)
                last[name] = data
        else:
            if hasattr(value, "item"):  # a numpy scalar
                value = value.item()
            if last.get(name, _UNSET) != value:
                uniform.value = value
                last[name] = value


_UNSET = object()

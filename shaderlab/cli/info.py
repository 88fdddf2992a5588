"""`shaderlab list`, `info` and `check`: what the scenes are, what one holds, whether its programs compile."""

from __future__ import annotations

import argparse
import sys

from ..base.errors import ShaderlabError, error_prefixed
from . import debug_options
from .options import include_option, keyframe_option, keyframes, lab_options, open_lab, scene_options

__all__ = ["add_parsers"]


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("list", help="list the scenes")
    p.set_defaults(run=cmd_list)
    p = sub.add_parser("info", help="passes, targets and parameters of a scene")
    p.add_argument(
        "scene", metavar="SCENE", help="scene name (see `shaderlab list`), .toml, .glsl or Shadertoy .json path"
    )
    include_option(p)
    keyframe_option(p)
    p.set_defaults(run=cmd_info)
    p = sub.add_parser("check", help="compile every program of a scene and report all errors")
    scene_options(p)
    debug_options.add_options(p, render=False)
    p.set_defaults(run=cmd_check)


def cmd_list(args: argparse.Namespace) -> int:
    from ..scene.loaders import list_scenes, load_scene

    rows = []
    for path in list_scenes():
        try:
            scene = load_scene(path)
            desc = scene.description.strip().splitlines()[0] if scene.description.strip() else scene.title
        except ShaderlabError as err:
            desc = f"(invalid: {str(err).splitlines()[0]})"
        rows.append((path.stem, desc))
    width = max((len(n) for n, _ in rows), default=0)
    for name, desc in rows:
        print(f"{name:<{width}}  {desc}")
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    from ..base.paths import display_path
    from ..scene.loaders import load_scene

    scene = load_scene(args.scene, tuple(args.include_dirs))
    if args.keyframes:
        from ..lab.lab import with_keyframes

        scene = with_keyframes(scene, keyframes(scene, args.keyframes))
    info = scene.info()
    print(f"{info['title']}  ({display_path(info['path'])})")
    if info["description"]:
        print(f"  {info['description']}")
    if info["extends"]:
        print(f"extends {', '.join(display_path(b) for b in info['extends'])}")
    print(f"size {info['size'][0]}x{info['size'][1]}, frames {info['frames']}, fps {info['fps']:g}")
    if info["camera"]:
        c = info["camera"]
        print(
            f"camera position {c['position']} target {c['target']} fov {c['fov']:g}"
            + (f", {len(c['keyframes'])} keyframes" if c["keyframes"] else "")
        )
        for k in c["keyframes"]:
            fov = f" fov {k['fov']:g}" if k["fov"] is not None else ""
            print(
                f"  t = {k['time']:g}: position {', '.join(f'{v:g}' for v in k['position'])}"
                f"  target {', '.join(f'{v:g}' for v in k['target'])}{fov}  ({k['interpolation']})"
            )
    print("targets:")
    for t in info["targets"]:
        extra = ", ping-pong" if t["ping_pong"] else ""
        extra += f", from {display_path(t['file'])}" if t["file"] else ""
        shown = "x".join(map(str, t["size"])) if t["size"] else "(file)"
        wrap = f" {t['filter']}/{t['wrap']}" if t["name"] != "screen" else ""
        print(f"  {t['name']}  {t['kind']} {shown} {t['format']}{wrap}{extra}  {t['bytes'] / 2**20:.2f} MiB")
    print("passes:")
    for p in info["passes"]:
        src = ", ".join(display_path(s) for s in p["sources"])
        reads = ", ".join(u if u == t else f"{u}={t}" for u, t in p["reads"]) or "-"
        only = "".join(f", only if {k} = {' or '.join(map(str, v))}" for k, v in p.get("only_if", {}).items())
        again = (f", every {p['every']:g} s" if "every" in p else "") + (
            f", when the camera moves {p['camera_moved']:g}" if "camera_moved" in p else ""
        )
        print(
            f"  {p['index'] + 1}. {p['kind']} {src}  reads {reads}  writes {', '.join(p['writes'])}  ({p['when']}{again}{only})"
        )
    print("parameters:" if info["params"] else "parameters: (none)")
    for q in info["params"]:
        param = scene.params[q["name"]]
        rng = f" in [{q['range'][0]:g}, {q['range'][1]:g}]" if q["range"] else ""
        art = ", art" if q["art"] else ""
        print(f"  {q['name']} ({q['type']}{art}) = {param.format(q['default'])}{rng}")
        if q["doc"]:
            print(f"      {q['doc']}")
        if param.keys:
            from ..scene.keys import format_keys, sparkline

            print(f"      keys: {format_keys(param.keys)}")
            if len(param.keys) > 1:
                print(f"      {sparkline(param.keys)}  t = {param.keys[0].time:g} .. {param.keys[-1].time:g} s")
    if info["art_terms"]:
        using = ", ".join(f"{p} ({', '.join(terms)})" for p, terms in info["art_presets"].items()) or "(none)"
        print(f"art terms: {', '.join(info['art_terms'])}; presets using art terms: {using}")
    if info["presets"]:
        print("presets:")
        for name, values in info["presets"].items():
            sets = " ".join(f"{k}={scene.params[k].format(v)}" for k, v in values.items())
            print(f"  {name}: {sets}")
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    options = lab_options(args)
    from ..apps.export import unsupported_features

    with open_lab(options, strict=False) as lab:
        for line in unsupported_features(lab.scene):  # with the textures and cube maps given
            print(f"unsupported: {line}", file=sys.stderr)
        if lab.errors:
            for text in lab.errors:
                print(error_prefixed(text), file=sys.stderr)
            return 1
        fallback = sum(p.fallback for p in lab.plan.passes)
        version = lab.ctx.version_code
        note = f" ({fallback} compute pass(es) as fragment shaders on OpenGL {version // 100}.{version // 10 % 10})"
        print(f"ok: {len(lab.scene.passes)} program(s) compiled and linked{note if fallback else ''}")
        if args.printf is not None or args.printf_id is not None:
            debug_options.before(args, lab)
            lab.step()
            debug_options.after(args, lab)
    return 0

"""`shaderlab new`, `import` and `export`: scene folders written from a template or a Shadertoy export, and back."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..base.errors import UsageError
from .options import include_option, media_option, output_option, quiet_option, size_option, wrote
from .output import check_new_folder, check_output, staged_folder

__all__ = ["add_parsers"]


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("new", help="write a starting scene folder that renders out of the box")
    p.add_argument("name", metavar="NAME", help="the folder to create; its name names the scene")
    p.add_argument(
        "--template",
        choices=("fullscreen", "feedback", "raymarch", "volume"),
        default="fullscreen",
        help="fullscreen (default): one shader with // @param parameters; feedback: a ping-pong trail; "
        "raymarch: sphere-traced SDFs with a camera; volume: a compute bake and a ray-marched medium",
    )
    p.set_defaults(run=cmd_new)

    p = sub.add_parser("import", help="turn a Shadertoy export (.json, or an id with --api-key) into a scene folder")
    p.add_argument("source", metavar="FILE.json|ID", help="a Shadertoy JSON export, or a shader id to fetch")
    output_option(p, "the folder to write (default: named after the shader)", metavar="DIR")
    media_option(p)
    p.add_argument("--api-key", metavar="KEY", help="your Shadertoy API key, to fetch a shader by id")
    p.add_argument("--force", action="store_true", help="overwrite the files of an output folder that exists")
    quiet_option(p)
    p.set_defaults(run=cmd_import)

    p = sub.add_parser(
        "export", help="write a scene as a Shadertoy JSON export (.json) or a self-contained WebGL2 page (.html)"
    )
    p.add_argument(
        "scene", metavar="SCENE", help="scene name (see `shaderlab list`), .toml, .glsl or Shadertoy .json path"
    )
    output_option(
        p, "a Shadertoy JSON export (.json) or a web page (.html)", metavar="FILE.json|FILE.html", required=True
    )
    size_option(p, "a page's canvas size WIDTHxHEIGHT (default: the scene's)")
    p.add_argument("--preset", help="a page's starting preset")
    include_option(p)
    quiet_option(p)
    p.set_defaults(run=cmd_export)


def cmd_import(args: argparse.Namespace) -> int:
    from ..scene.shadertoy import fetch_shader, import_json, read_export, safe_name

    source = Path(args.source)
    if args.output is not None:
        check_new_folder(args.output, "-o", force=args.force)
    if source.suffix.lower() == ".json" or source.is_file():
        if not source.is_file():
            raise UsageError(f"import {args.source}: file not found")
        shader = read_export(source)
    elif args.api_key:
        shader = fetch_shader(args.source, args.api_key)
    else:
        raise UsageError(f"import {args.source}: not a file; to fetch a shader by id give --api-key YOUR_API_KEY")
    info = shader.get("info", {}) if isinstance(shader.get("info"), dict) else {}
    out = Path(args.output) if args.output else Path(safe_name(info.get("name", ""), source.stem or "shadertoy"))
    check_new_folder(str(out), "-o" if args.output else "import", force=args.force)
    with staged_folder(out) as staging:
        result = import_json(shader, staging, args.media)
    result.folder, result.scene_file = out, out / result.scene_file.relative_to(staging)
    if not args.quiet:
        print(result.report())
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from ..apps.export import export_scene
    from ..scene.loaders import find_scene, load_scene

    out = check_output(args.output, example="scene.json")
    if out.suffix.lower() in (".html", ".htm"):
        from ..apps.web import export_command

        options = dict(size=args.size, preset=args.preset, include_dirs=tuple(args.include_dirs))
        wrote(args, export_command(args.scene, out, **options))
        return 0
    if out.suffix.lower() != ".json":
        raise UsageError(f"-o {args.output}: write a Shadertoy export (.json) or a web page (.html)")
    scene = load_scene(find_scene(args.scene), tuple(args.include_dirs))
    problems = export_scene(scene, out, tuple(args.include_dirs))
    for line in problems:
        print(f"does not fit Shadertoy: {line}", file=sys.stderr)
    wrote(args, f"wrote {out}" + (f" ({len(problems)} thing(s) do not fit; see above)" if problems else ""))
    return 0


def cmd_new(args: argparse.Namespace) -> int:
    from ..apps.templates import new_scene
    from ..base.paths import display_path

    folder = Path(args.name)
    if not (folder.exists() and (not folder.is_dir() or any(folder.iterdir()))):  # new_scene refuses those
        check_output(args.name, "new", folder=True)
    scene_file = new_scene(args.name, args.template)
    shown = display_path(scene_file)
    files = ", ".join(sorted(p.name for p in scene_file.parent.iterdir()))
    print(f"wrote {display_path(scene_file.parent)}/ ({files}) from the '{args.template}' template")
    print(f"next: shaderlab live {shown}   (or: shaderlab render {shown} -o out.png; shaderlab info {shown})")
    return 0

"""The `shaderlab` command line: render, live, watch, list, info, check, sweep, gallery, compare, new.

Exit codes: 0 success, 1 render or compile error, 2 usage or scene error. A
user error prints one clear message and no traceback (`--debug` shows it).
Heavy imports (moderngl, numpy, Pillow) happen inside the commands that need them.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

from ..base.errors import CompileError, SceneError, ShaderlabError, UsageError
from ..scene.model import Scene

__all__ = ["main"]


def _size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(-?\d+)\s*[xX]\s*(-?\d+)\s*", text)
    if not m:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 640x360, found '{text}'")
    w, h = int(m.group(1)), int(m.group(2))
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError(f"width and height must be at least 1, found '{text}'")
    return w, h


def _define(text: str) -> tuple[str, str]:
    name, _, value = text.partition("=")
    if not re.fullmatch(r"[A-Za-z_]\w*", name):
        raise argparse.ArgumentTypeError(f"expected NAME or NAME=VALUE, found '{text}'")
    return name, value


def _positive(kind):
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected a {'whole ' if kind is int else ''}number, found '{text}'"
            ) from None
        if not value > 0 or value != value:
            raise argparse.ArgumentTypeError(f"must be greater than 0, found '{text}'")
        return value

    return parse


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, found '{text}'") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number, found '{text}'")
    return value


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise UsageError(f"{self.prog}: {message}")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="shaderlab", description="A hot-reloading GLSL shader lab.")
    parser.add_argument("--debug", action="store_true", help="show Python tracebacks")
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"shaderlab {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    def scene_options(p, headless: bool = True, positional: bool = True):
        if positional:
            p.add_argument(
                "scene", metavar="SCENE", help="scene name (see `shaderlab list`), .toml, .glsl or Shadertoy .json path"
            )
            p.add_argument(
                "images",
                nargs="*",
                metavar="IMAGE",
                help="single .glsl files: images for u_tex0, u_tex1, ... (and iChannel0..3)",
            )
        p.add_argument("--size", type=_size, help="output size WIDTHxHEIGHT (default: the scene's)")
        p.add_argument(
            "--set",
            dest="sets",
            action="append",
            default=[],
            metavar="NAME=VALUE",
            help="set a parameter (vectors: comma-separated)",
        )
        p.add_argument("--preset", help="apply a named preset of parameter values")
        p.add_argument(
            "-D",
            dest="defines",
            action="append",
            default=[],
            type=_define,
            metavar="NAME[=VALUE]",
            help="add a #define to every program",
        )
        p.add_argument(
            "-I",
            dest="include_dirs",
            action="append",
            default=[],
            metavar="DIR",
            help="add a folder to the #include search path",
        )
        p.add_argument(
            "--texture",
            dest="textures",
            action="append",
            default=[],
            metavar="NAME=FILE",
            help="load an image or .npy into a named target",
        )
        p.add_argument(
            "--cubemap",
            dest="cubemaps",
            action="append",
            default=[],
            metavar="NAME=FILE[,...]",
            help="a cube map from a 4x3/3x4 cross or six faces +x,-x,+y,-y,+z,-z (iChannelN on a single file)",
        )
        p.add_argument(
            "--camera",
            action="append",
            default=[],
            metavar="KEY=VALUE",
            help="override the camera: position, target, up (x,y,z), fov, near, far",
        )
        p.add_argument(
            "--alpha",
            action="store_true",
            help="keep the alpha a single-file or imported Shadertoy screen writes (default: opaque)",
        )
        p.add_argument(
            "--mouse",
            metavar="X,Y[,CX,CY]",
            help="offline iMouse: button held at X,Y (pixels, y up) since a click at CX,CY",
        )
        p.add_argument(
            "--keys",
            metavar="KEY[,KEY...]",
            help="offline keyboard texture: keys held from the first frame (A, SPACE, LEFT, 32, ...)",
        )
        p.add_argument("--media", metavar="DIR", help="Shadertoy .json: the folder with the textures it needs")
        p.add_argument(
            "--audio",
            metavar="FILE",
            help="a track (.wav, .mp3, .flac) as Shadertoy's 512x2 music texture; MP4 output gets the sound, "
            "live plays it; 'mic': the default input device (live)",
        )
        p.add_argument(
            "--audio-channel",
            default="0",
            metavar="N|TARGET",
            help="where the music texture goes: iChannelN (default 0) or the scene's target of that name",
        )
        p.add_argument(
            "--key",
            dest="keyframes",
            action="append",
            default=[],
            metavar="NAME=T:V,T:V",
            help="keyframe a parameter: values at times, linear (T:V:smooth|step|catmull-rom per key; "
            "vectors: T:X,Y,Z;T:X,Y,Z)",
        )
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
        p.add_argument("-q", "--quiet", action="store_true", help="do not print what was written")
        if headless:
            p.add_argument(
                "--timeout",
                type=_positive(float),
                metavar="SECONDS",
                help="give up (exit 1) when the command runs longer than this",
            )

    def production_options(p):
        p.add_argument(
            "--ssaa", type=_positive(int), default=1, metavar="N", help="N x N samples per pixel (rotated grid)"
        )
        p.add_argument(
            "--shutter",
            type=_finite,
            default=0.0,
            metavar="S",
            help="motion blur: the shutter stays open S frames from each frame's time (0.5 = 180 degrees)",
        )
        p.add_argument(
            "--motion-samples", type=_positive(int), metavar="N", help="time samples over the shutter (default 8)"
        )
        p.add_argument("--tile", type=_size, metavar="WxH", help="render in tiles of this size (posters)")

    p = sub.add_parser("render", help="render headless to PNG, a frame sequence, an animation, EXR or .npy")
    scene_options(p)
    production_options(p)
    p.add_argument("--bit-depth", type=int, choices=(8, 16), default=8, help="bits per channel of a PNG")
    p.add_argument(
        "--tonemap",
        choices=("clip", "reinhard", "aces"),
        help="a float target to PNG/GIF/MP4: tone curve and sRGB encoding (default: values clipped as they are)",
    )
    p.add_argument("--exposure", type=_finite, default=1.0, help="with --tonemap: scale linear light first")
    p.add_argument("--exr", choices=("half", "float"), default="half", help="EXR pixel type (default half)")
    p.add_argument(
        "-o",
        "--output",
        default="out.png",
        help="out.png, frames/%%04d.png, .gif/.webp/.apng, .mp4 (the `video` extra), .exr (the `exr` extra), .npy",
    )
    p.add_argument("--time", type=_finite, default=0.0, help="time of the first frame in seconds")
    p.add_argument(
        "--frames",
        type=_frames,
        metavar="N|A:B",
        help="number of frames (default: the scene's, usually 1), or frames A to B-1 of the whole render",
    )
    p.add_argument(
        "--duration",
        type=_positive(float),
        metavar="SECONDS",
        help="render this many seconds at --fps (instead of --frames)",
    )
    p.add_argument(
        "--jobs",
        type=_positive(int),
        default=1,
        metavar="N",
        help="render frames in N processes (stateless scenes; ping-pong scenes render in order)",
    )
    p.add_argument("--fps", type=_positive(float), help="frames per second of the fixed time step")
    p.add_argument("--target", default="screen", help="the target to write (default: screen)")
    p.add_argument("--progress", action="store_true", default=None, help="always show the progress bar")
    _farm_options(p, "stateful scenes: frames re-run before a chunk or slice (default: the scene's 'warmup' key)")
    p.add_argument(
        "--farm-output", metavar="DIR", help="with --farm and a %%d sequence: workers write the frames into DIR"
    )
    p.add_argument(
        "--replay",
        metavar="SESSION.toml",
        help="render a session recorded by `live --record` (at --fps, default the session's)",
    )

    p = sub.add_parser("live", help="run a scene in a window with hot reload")
    scene_options(p, headless=False)
    p.add_argument("--frames", type=_positive(int), help="quit after this many frames")
    p.add_argument("--screenshot", help="save the last frame the window shows here (after --frames, or on quit)")
    p.add_argument("--fixed-fps", type=_positive(float), help="advance time by 1/FPS per frame (deterministic)")
    p.add_argument("--max-fps", type=_positive(float), metavar="FPS", help="draw at most FPS frames a second")
    p.add_argument("--no-vsync", dest="vsync", action="store_false", help="do not wait for the display's refresh")
    p.add_argument(
        "--record",
        metavar="SESSION.toml",
        help="save what you do (time, mouse, keys, parameters, camera) for `render --replay`",
    )

    p = sub.add_parser("watch", help="re-render an image each time a source changes (headless)")
    scene_options(p)
    p.add_argument("-o", "--output", default="out.png", help="out.png, frames/%%04d.png, .gif/.webp/.apng, .mp4, .npy")
    p.add_argument("--time", type=_finite, default=0.0)
    p.add_argument("--frames", type=_positive(int), help="frames per render (default: the scene's)")
    p.add_argument("--fps", type=_positive(float), help="frames per second of the fixed time step")
    p.add_argument("--interval", type=_positive(float), default=0.01, help="polling interval in seconds")

    p = sub.add_parser("bench", help="milliseconds per frame of a scene (median, min, max)")
    scene_options(p)
    production_options(p)
    p.add_argument("--frames", type=_positive(int), default=30, help="timed frames (default 30)")
    p.add_argument("--warmup", type=int, default=3, help="untimed frames first (default 3)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--passes", action="store_true", help="GPU time of each pass (timer queries) and its share")

    sub.add_parser("list", help="list the scenes")
    p = sub.add_parser("info", help="passes, targets and parameters of a scene")
    p.add_argument("scene", metavar="SCENE")
    p.add_argument("-I", dest="include_dirs", action="append", default=[], metavar="DIR")
    p.add_argument("--key", dest="keyframes", action="append", default=[], metavar="NAME=T:V,T:V")
    p = sub.add_parser("check", help="compile every program of a scene and report all errors")
    scene_options(p)

    p = sub.add_parser("sweep", help="render a grid of parameter values into a labelled contact sheet")
    scene_options(p)
    production_options(p)
    p.add_argument(
        "--vary",
        action="append",
        default=[],
        type=_vary,
        metavar="NAME=A:B:N|V1,V2,...",
        help="values of one parameter: N steps from A to B, or a list (vectors: ';' between values); "
        "NAME 'time' varies the frame time (a filmstrip); the first --vary runs along the columns, "
        "the others down the rows",
    )
    p.add_argument("-o", "--output", default="sweep.png", help="the contact sheet (.png or .jpg)")
    p.add_argument("--time", type=_finite, default=0.0, help="time of the first frame in seconds")
    p.add_argument("--frames", type=_positive(int), help="frames per cell (default: the scene's)")
    p.add_argument("--jobs", type=_positive(int), default=1, metavar="N", help="render cells in N processes")
    p.add_argument("--progress", action="store_true", default=None, help="always show the progress bar")
    _farm_options(p, "frames each cell runs before its --frames (default 0)")

    p = sub.add_parser("compare", help="render two scenes or shaders with the same options; PSNR or SSIM")
    p.add_argument("a", metavar="A", help="the reference: scene name, .toml, .glsl, .json, or an image (.png, .npy)")
    p.add_argument("b", metavar="B", help="the scene, shader or image measured against A")
    scene_options(p, positional=False)
    p.add_argument("--metric", choices=("psnr", "ssim"), default="psnr", help="psnr (dB, default) or ssim")
    p.add_argument("--min", type=_finite, help="exit 1 below this value (default: 35 for psnr, 0.95 for ssim)")
    p.add_argument("--diff", metavar="FILE.png", help="write the difference image |A - B| x 4 here")
    p.add_argument("--time", type=_finite, default=0.0, help="time of the first frame in seconds")
    p.add_argument("--frames", type=_positive(int), help="frames to render (default: A's)")
    p.add_argument("--fps", type=_positive(float), help="frames per second of the fixed time step")
    p.add_argument("--target", default="screen", help="the target to compare (default: screen)")
    p.add_argument("--json", action="store_true", help="print one JSON object")

    p = sub.add_parser("new", help="write a starting scene folder that renders out of the box")
    p.add_argument("name", metavar="NAME", help="the folder to create; its name names the scene")
    p.add_argument(
        "--template",
        choices=("fullscreen", "feedback", "raymarch", "volume"),
        default="fullscreen",
        help="fullscreen (default): one shader with // @param parameters; feedback: a ping-pong trail; "
        "raymarch: sphere-traced SDFs with a camera; volume: a compute bake and a ray-marched medium",
    )

    p = sub.add_parser("import", help="turn a Shadertoy export (.json, or an id with --key) into a scene folder")
    p.add_argument("source", metavar="FILE.json|ID")
    p.add_argument("-o", "--output", metavar="DIR", help="the folder to write (default: named after the shader)")
    p.add_argument("--media", metavar="DIR", help="folder with the textures and cube maps the shader needs")
    p.add_argument("--key", help="your Shadertoy API key, to fetch a shader by id")
    p.add_argument("-q", "--quiet", action="store_true", help="do not print what was written")

    p = sub.add_parser(
        "export", help="write a scene as a Shadertoy JSON export (.json) or a self-contained WebGL2 page (.html)"
    )
    p.add_argument("scene", metavar="SCENE")
    p.add_argument("-o", "--output", required=True, metavar="FILE.json|FILE.html")
    p.add_argument("--size", type=_size, help="a page's canvas size WIDTHxHEIGHT (default: the scene's)")
    p.add_argument("--preset", help="a page's starting preset")
    p.add_argument("-I", dest="include_dirs", action="append", default=[], metavar="DIR")
    p.add_argument("-q", "--quiet", action="store_true", help="do not print what was written")

    p = sub.add_parser("gallery", help="render every scene and preset to PNG with a Markdown and HTML index")
    p.add_argument("scenes", metavar="SCENE", nargs="*", help="only these scenes (default: all of `shaderlab list`)")
    p.add_argument("-o", "--output", default="gallery", metavar="DIR", help="the folder to write (default: gallery)")
    p.add_argument("--size", type=_size, help="image size WIDTHxHEIGHT (default: the scene's, at most 256 wide)")
    p.add_argument("--time", type=_finite, default=0.0, help="time of the first frame in seconds")
    p.add_argument("--no-presets", dest="presets", action="store_false", help="only each scene's defaults")
    p.add_argument("--web", action="store_true", help="also a live WebGL2 page per entry (NAME.html), linked")
    p.add_argument("-q", "--quiet", action="store_true", help="do not print what was written")
    p.add_argument("-I", dest="include_dirs", action="append", default=[], metavar="DIR")
    p.add_argument("--progress", action="store_true", default=None, help="always show the progress bar")
    p.add_argument(
        "--timeout",
        type=_positive(float),
        metavar="SECONDS",
        help="give up (exit 1) when the command runs longer than this",
    )
    _farm_options(p, "frames each entry runs before the scene's frames (default 0)")
    return parser


def _frames(text: str):
    from ..jobs.farm import parse_frames

    try:
        return parse_frames(text)
    except UsageError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _count(text: str) -> int:
    if not text.strip().isdigit():
        raise argparse.ArgumentTypeError(f"expected a whole number of 0 or more, found '{text}'")
    return int(text)


def _farm_options(p, warmup_help: str) -> None:
    """The render farm's flags (render, sweep, gallery); see `shaderlab._farm`."""
    p.add_argument(
        "--farm",
        metavar="ray|HOST:PORT|ray://HOST:PORT",
        help="render on Ray: 'ray' joins RAY_ADDRESS or a local cluster (or starts one); HOST:PORT joins the "
        "cluster whose head is there; ray://HOST:PORT joins one through Ray Client",
    )
    p.add_argument("--farm-workers", type=_positive(int), metavar="N", help="farm workers (default: as the CPUs allow)")
    p.add_argument("--farm-cpus-per-worker", type=_positive(int), default=1, metavar="N", help="CPUs per farm worker")
    p.add_argument(
        "--farm-gpus-per-worker", type=_positive(float), metavar="G", help="GPUs per farm worker (default: none)"
    )
    p.add_argument("--warmup", type=_count, metavar="N", help=warmup_help)


def _farm(args, pattern: str | None = None):
    """The `Farm` the flags ask for, or None (the farm flags without --farm are a usage error)."""
    address = getattr(args, "farm", None)
    if address is None:
        for flag in ("farm_workers", "farm_gpus_per_worker", "farm_output"):
            if getattr(args, flag, None) is not None:
                raise UsageError(f"--{flag.replace('_', '-')} needs --farm (ray, HOST:PORT or ray://HOST:PORT)")
        return None
    from ..jobs.farm import Farm

    out = getattr(args, "farm_output", None)
    if out is not None:
        if pattern is None:
            raise UsageError(f"--farm-output {out}: workers write PNG frame sequences; give -o like frames/%04d.png")
        if not Path(out).is_dir():
            raise UsageError(f"--farm-output {out}: folder does not exist (it should be storage every worker sees)")
    try:
        return Farm(
            address,
            workers=args.farm_workers,
            cpus_per_worker=args.farm_cpus_per_worker,
            gpus_per_worker=args.farm_gpus_per_worker or 0,
            output=out,
            pattern=pattern,
            progress=args.progress,
        )
    except UsageError as err:
        raise UsageError(f"--farm {address}: {str(err).removeprefix('farm: ')}") from None


def _vary(text: str):
    from ..apps.sweep import parse_vary

    try:
        return parse_vary(text)
    except UsageError as err:
        raise argparse.ArgumentTypeError(str(err).removeprefix(f"--vary {text}: ")) from None


def _split(item: str, flag: str, form: str) -> tuple[str, str]:
    if "=" not in item:
        raise UsageError(f"{flag} {item}: expected {form}")
    name, _, value = item.partition("=")
    return name.strip(), value.strip()


def _keyframes(scene, items: list[str]) -> dict[str, str]:
    """`--key NAME=T:V,...` options, each checked against the scene's parameter."""
    from ..scene.keys import parse_keys_text

    keyframes: dict[str, str] = {}
    for item in items:
        name, value = _split(item, "--key", "NAME=TIME:VALUE,TIME:VALUE")
        param = scene.params.get(name)
        if param is None:
            try:
                scene.check_param(name, 0)
            except SceneError as err:
                raise UsageError(f"--key {item}: {err}") from None
        parse_keys_text(
            value, param.parse, param.components, f"--key {item}", "step" if param.type == "bool" else "linear"
        )
        keyframes[name] = value
    return keyframes


def _lab_options(args, *, size=None) -> dict:
    """The keyword arguments of `shaderlab.open` that the command line gives, each checked once here
    so that a bad value is reported with the flag that gave it (the core's messages name no flags)."""
    from ..lab.lab import _camera_value
    from ..scene.loaders import load_scene

    scene = load_scene(args.scene, tuple(args.include_dirs), media=getattr(args, "media", None))
    images = getattr(args, "images", [])
    if images and not scene.shadertoy:
        raise UsageError(
            f"{images[0]}: image arguments are for single .glsl files; give a scene's textures with --texture NAME=FILE"
        )
    from ..scene.channels import image_textures

    textures: dict[str, str] = {name: str(path) for name, path in image_textures(images).items()}
    for item in args.textures:
        name, value = _split(item, "--texture", "NAME=FILE")
        try:
            scene.with_textures({name: value})
        except SceneError as err:
            raise UsageError(f"--texture {item}: {err}") from None
        textures[name] = value
    camera: dict[str, str] = {}
    for item in args.camera:
        key, value = _split(item, "--camera", "KEY=VALUE, for example position=0,0,4")
        try:
            _camera_value(key, value)
        except SceneError as err:
            raise UsageError(f"--camera {item}: {err}") from None
        camera[key] = value
    preset = getattr(args, "preset", None)
    if preset is not None:
        try:
            scene.param_values(preset)
        except SceneError as err:
            raise UsageError(f"--preset: {err}") from None
    params: dict = {}
    for item in args.sets:
        name, value = _split(item, "--set", "NAME=VALUE")
        if name not in scene.params:
            try:
                scene.check_param(name, value)
            except SceneError as err:
                raise UsageError(f"--set {item}: {err}") from None
        params[name] = scene.params[name].parse(value, f"--set {item}")
    cubemaps: dict[str, list[str]] = {}
    with_cubes = scene.with_textures(textures)
    for item in getattr(args, "cubemaps", []):
        from ..scene.channels import add_cube_channel

        name, value = _split(item, "--cubemap", "NAME=CROSS.png or NAME=PX,NX,PY,NY,PZ,NZ")
        cubemaps[name] = [v.strip() for v in value.split(",")]
        try:
            with_cubes = add_cube_channel(with_cubes, name, [Path(v) for v in cubemaps[name]])
        except SceneError as err:
            raise UsageError(f"--cubemap {item}: {err}") from None
    mouse = None
    if getattr(args, "mouse", None) is not None:
        try:
            mouse = tuple(float(v) for v in args.mouse.split(","))
        except ValueError:
            mouse = ()
        if len(mouse) not in (2, 4) or not all(v == v and abs(v) != float("inf") for v in mouse):
            raise UsageError(f"--mouse {args.mouse}: expected X,Y or X,Y,CLICKX,CLICKY in pixels")
    keys = None
    if getattr(args, "keys", None) is not None:
        from ..scene.keyboard import key_codes

        try:
            keys = key_codes([k for k in args.keys.split(",") if k.strip()], f"--keys {args.keys}")
        except SceneError as err:
            raise UsageError(str(err)) from None
    keyframes = _keyframes(scene, getattr(args, "keyframes", []))
    production: dict = {}
    if getattr(args, "ssaa", 1) != 1:
        if args.ssaa > 16:
            raise UsageError(f"--ssaa {args.ssaa}: expected 1 to 16 (N x N samples per pixel)")
        production["ssaa"] = args.ssaa
    if getattr(args, "shutter", 0.0) or getattr(args, "motion_samples", None):
        if args.shutter < 0:
            raise UsageError(f"--shutter {args.shutter:g}: expected a fraction of a frame of 0 or more")
        if not args.shutter:
            raise UsageError("--motion-samples: give the shutter too (--shutter 0.5 is a 180 degree shutter)")
        production.update(shutter=args.shutter, motion_samples=args.motion_samples)
    if getattr(args, "tile", None) is not None:
        production["tile"] = args.tile
    audio: dict = {}
    if getattr(args, "audio", None) is not None:
        from ..lab.audio import with_audio

        channel = args.audio_channel.strip()
        channel_value: int | str = int(channel) if channel.isdigit() else channel
        if args.audio == "mic" and args.command != "live":
            raise UsageError("--audio mic: the input device is for the live window; offline renders take a file")
        try:
            if args.audio != "mic" and not Path(args.audio).is_file():
                raise SceneError("file not found")
            with_audio(scene, channel_value)  # decoded once, by the lab
        except SceneError as err:
            raise UsageError(f"--audio {args.audio}: {err}") from None
        audio = dict(audio=args.audio, audio_channel=channel_value)
    return dict(
        **production,
        **audio,
        keyframes=keyframes,
        scene=scene,
        size=size if size is not None else args.size,
        params=params,
        preset=preset,
        defines=list(args.defines),
        textures=textures,
        camera=camera,
        include_dirs=list(args.include_dirs),
        cubemaps=cubemaps,
        mouse=mouse,
        keys=keys,
        alpha=True if getattr(args, "alpha", False) else None,
    )


def _open(options: dict, **extra):
    from ..lab.lab import Lab

    return Lab(**{**options, **extra})


def _for_workers(options: dict) -> dict:
    """The options with the scene as its file's path: worker processes load it themselves."""
    scene = options["scene"]
    if isinstance(scene, Scene) and not scene.sources:
        return {**options, "scene": str(scene.path)}
    return options


def _check_target(lab, target: str) -> None:
    try:
        lab.read_check(target)
    except SceneError as err:
        raise UsageError(f"--target {target}: {err}") from None


def _start_timeout(seconds: float | None) -> None:
    """End the process with exit code 1 after `seconds`, even while a runaway shader blocks the driver.

    A shader that loops forever blocks inside a GL call that holds the GIL, so no
    Python thread or signal handler can run. faulthandler's watchdog is a C thread:
    at the deadline it writes to a pipe and calls _exit(1). A small reader process
    on the other end turns that into one clear message (its traceback dump is discarded).
    """
    if not seconds:
        return
    import faulthandler
    import subprocess

    read_end, write_end = os.pipe()
    message = f"error: timed out after {seconds:g} s (--timeout); a shader may loop forever\n"
    code = "import sys\nif sys.stdin.buffer.read(1):\n    sys.stderr.write(%r)\n    sys.stderr.flush()\n" % message
    subprocess.Popen([sys.executable, "-c", code], stdin=read_end, close_fds=True)
    os.close(read_end)
    global _timeout_pipe
    _timeout_pipe = os.fdopen(write_end, "w")
    faulthandler.dump_traceback_later(seconds, exit=True, file=_timeout_pipe)


_timeout_pipe = None


def cmd_render(args) -> int:
    from ..jobs.render import render_to
    from ..outputs.files import describe, parse_output
    from ..outputs.video import frame_count

    spec = parse_output(args.output)
    if spec.is_stdout and sys.stdout.isatty():
        raise UsageError("-o -: raw frames go to standard output, which is a terminal; pipe them into a program")
    count, first, end = args.frames, 0, None
    if isinstance(args.frames, tuple):
        count, (first, end) = None, args.frames
    if args.duration is not None and count is not None:
        raise UsageError("render: give --frames or --duration, not both")
    farm = _farm(args, spec.path.name if spec.is_sequence else None)
    options = _lab_options(args)
    if args.replay:
        if farm is not None or first:
            raise UsageError("--replay: a session renders in order in one process; leave out --farm and A:B")
        return _replay(args, options, spec)
    from ..outputs.video import Encoding

    if args.bit_depth == 16 and spec.suffix != ".png":
        raise UsageError(f"--bit-depth 16: {args.output} is not a PNG (EXR holds half or float: --exr)")
    encoding = Encoding(
        bit_depth=args.bit_depth, tonemap=args.tonemap, exposure=args.exposure, exr_half=args.exr == "half"
    )
    if args.exposure != 1.0 and args.tonemap is None:
        raise UsageError("--exposure: scales linear light before a tone curve; give --tonemap too")
    with _open(options, time=args.time, fps=args.fps) as lab:
        _check_target(lab, args.target)
        from ..base.color import is_8bit

        if args.tonemap is not None and is_8bit(lab.plan.targets[args.target].target.format):
            print(
                f"note: --tonemap is for float targets; '{args.target}' holds display (sRGB) values already",
                file=sys.stderr,
            )
        fps = lab.fps
        frames = frame_count(args.duration, fps) if args.duration is not None else count or lab.scene.frames
        if end is not None:
            frames = end
        if first >= frames:
            raise UsageError(f"--frames {first}:{end or ''}: the render has {frames} frame(s) (0 to {frames - 1})")
        worker_options = {**_for_workers(options), "time": args.time, "fps": fps}
        if farm is not None:
            worker_options = {**options, "time": args.time, "fps": fps}
        render_to(
            lab,
            spec,
            frames=frames,
            target=args.target,
            jobs=args.jobs,
            options=worker_options,
            progress=args.progress,
            encoding=encoding,
            first=first,
            warmup=args.warmup,
            farm=farm,
        )
        size = lab.size if args.target == "screen" else lab.target_size(args.target)
    if farm is not None and farm.output is not None:  # the workers wrote the frames there
        spec = parse_output(str(Path(farm.output) / spec.path.name))
    _wrote(args, describe(spec, size, frames - first, first))
    return 0


def _replay(args, options: dict, spec) -> int:
    """render --replay: the recorded session's frames at --fps through the lab (one process: order matters)."""
    from ..jobs.render import render_to
    from ..lab.session import load_session, replay_frames
    from ..outputs.files import describe

    if args.frames is not None or args.duration is not None:
        raise UsageError("--replay: the session sets the frames; leave out --frames and --duration")
    try:
        session = load_session(args.replay)
    except SceneError as err:
        raise UsageError(f"--replay {args.replay}: {err}") from None
    fps = args.fps or session.fps
    if session.scene and Path(session.scene).stem != options["scene"].name:
        print(f"note: {args.replay} was recorded with scene '{session.scene}'", file=sys.stderr)
    with _open(options, fps=fps) as lab:
        _check_target(lab, args.target)
        frames = session.frame_count(fps)
        driver = replay_frames(session, lab, fps)
        render_to(lab, spec, frames=frames, target=args.target, progress=args.progress, draw=lambda i: next(driver))
        size = lab.size if args.target == "screen" else lab.target_size(args.target)
    _wrote(args, describe(spec, size, frames))
    return 0


def _wrote(args, text: str) -> None:
    """Say what a command wrote (unless -q), on stderr: stdout stays free for data."""
    if not getattr(args, "quiet", False):
        print(text, file=sys.stderr)


def cmd_watch(args) -> int:
    import time

    from ..jobs.render import render_to
    from ..outputs.files import describe, parse_output
    from ..outputs.video import require_ffmpeg

    spec = parse_output(args.output)
    if spec.is_video:
        require_ffmpeg()
    lab = _open(_lab_options(args), time=args.time, fps=args.fps, strict=False)
    frames = args.frames or lab.scene.frames
    print(
        f"watching {len(lab.dependencies)} files; writing {args.output} on each change (Ctrl-C stops)", file=sys.stderr
    )
    for text in lab.errors:
        print(text, file=sys.stderr)

    def draw():
        # every render starts over: frame 0, feedback buffers as on the first frame
        render_to(lab.reset(), spec, frames=frames, progress=False)
        _wrote(args, describe(spec, lab.size, frames))

    draw()
    try:
        while True:
            time.sleep(args.interval)
            if lab.poll():
                try:
                    draw()
                except ShaderlabError as err:  # e.g. the output folder went away: report, keep watching
                    print(f"error: {err}", file=sys.stderr)
    except KeyboardInterrupt:
        return 0
    finally:
        lab.close()


def cmd_live(args) -> int:
    from ..live.window import run_live

    if args.record:
        _writable(args.record, "--record")
    if args.screenshot:
        _writable(args.screenshot, "--screenshot")
    options = _lab_options(args)
    if options.get("audio") is not None:
        options["play_audio"] = True  # the window plays the track in step with its frames
    return run_live(
        options,
        frames=args.frames,
        screenshot=args.screenshot,
        fixed_fps=args.fixed_fps,
        vsync=args.vsync,
        max_fps=args.max_fps,
        record=args.record,
        quiet=args.quiet,
    )


def _writable(path: str, flag: str) -> None:
    parent = Path(path).parent
    if not parent.is_dir():
        raise UsageError(f"{flag} {path}: folder '{parent}' does not exist")


def cmd_bench(args) -> int:
    import json

    from ..apps.bench import bench_lab, summary

    if args.warmup < 0:
        raise UsageError(f"--warmup: expected 0 or more frames, found {args.warmup}")
    with _open(_lab_options(args)) as lab:
        result = summary(bench_lab(lab, args.frames, args.warmup))
        result.update(scene=lab.scene.name, size="x".join(map(str, lab.size)), renderer=lab.ctx.info["GL_RENDERER"])
        if args.passes:
            from ..apps.bench import bench_passes, pass_table

            result["passes"] = pass_table(lab, bench_passes(lab, args.frames, 0))
    if args.json:
        print(json.dumps(result))
        return 0
    print(
        f"{result['scene']} {result['size']}: median {result['median_ms']:.2f} ms, min {result['min_ms']:.2f}, "
        f"max {result['max_ms']:.2f} over {result['frames']} frames ({result['renderer']})"
    )
    if args.passes:
        rows = result["passes"]
        width = max([len(f"{r['index']}. {r['kind']} {r['program']}") for r in rows] + [4])
        print(f"{'pass':<{width}}  {'writes':<12} {'GPU ms':>8} {'share':>7}")
        for r in rows:
            name = f"{r['index']}. {r['kind']} {r['program']}"
            print(f"{name:<{width}}  {r['writes']:<12} {r['median_ms']:8.3f} {100 * r['share']:6.1f}%")
        total = sum(r["median_ms"] for r in rows)
        print(f"{'all timed passes':<{width}}  {'':<12} {total:8.3f} {100.0 if rows else 0:6.1f}%")
        print("(medians of GL_TIME_ELAPSED timer queries; `once` passes ran before timing and are not listed)")
    return 0


def cmd_list(args) -> int:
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


def cmd_info(args) -> int:
    from ..base.paths import display_path
    from ..scene.loaders import load_scene

    scene = load_scene(args.scene, tuple(args.include_dirs))
    if args.keyframes:
        from ..lab.lab import with_keyframes

        scene = with_keyframes(scene, _keyframes(scene, args.keyframes))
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
            + (f", {c['keyframes']} keyframes" if c["keyframes"] else "")
        )
        for k in c["keys"]:
            fov = f" fov {k['fov']:g}" if "fov" in k else ""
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
        print(f"  {q['name']} ({q['type']}) = {param.format(q['default'])}{rng}")
        if q["doc"]:
            print(f"      {q['doc']}")
        if param.keys:
            from ..scene.keys import format_keys, sparkline

            print(f"      keys: {format_keys(param.keys)}")
            if len(param.keys) > 1:
                print(f"      {sparkline(param.keys)}  t = {param.keys[0].time:g} .. {param.keys[-1].time:g} s")
    if info["presets"]:
        print("presets:")
        for name, values in info["presets"].items():
            sets = " ".join(f"{k}={scene.params[k].format(v)}" for k, v in values.items())
            print(f"  {name}: {sets}")
    return 0


def cmd_check(args) -> int:
    options = _lab_options(args)
    from ..apps.export import unsupported_features

    for line in unsupported_features(options["scene"]):
        print(f"unsupported: {line}", file=sys.stderr)
    with _open(options, strict=False) as lab:
        if lab.errors:
            for text in lab.errors:
                print(text, file=sys.stderr)
            return 1
        fallback = sum(p.fallback for p in lab.plan.passes)
        version = lab.ctx.version_code
        note = f" ({fallback} compute pass(es) as fragment shaders on OpenGL {version // 100}.{version // 10 % 10})"
        print(f"ok: {len(lab.scene.passes)} program(s) compiled and linked{note if fallback else ''}")
    return 0


def cmd_sweep(args) -> int:
    from ..apps.sweep import run_sweep
    from ..outputs.files import parse_output

    spec = parse_output(args.output)
    if spec.suffix not in (".png", ".jpg", ".jpeg") or spec.is_sequence:
        raise UsageError(f"-o {args.output}: a contact sheet is a .png or .jpg image")
    options = _lab_options(args)
    run_sweep(
        _for_workers(options),
        args.vary,
        spec.path,
        time=args.time,
        frames=args.frames,
        jobs=args.jobs,
        progress=args.progress,
        warmup=args.warmup or 0,
        farm=_farm(args),
        quiet=args.quiet,
    )
    return 0


def cmd_gallery(args) -> int:
    from ..apps.gallery import build_gallery

    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise UsageError(f"-o {args.output}: exists and is not a folder")
    farm = _farm(args)
    out.mkdir(parents=True, exist_ok=True)
    entries = build_gallery(
        out,
        args.scenes or None,
        size=args.size,
        time=args.time,
        presets=args.presets,
        include_dirs=args.include_dirs,
        progress=args.progress,
        warmup=args.warmup or 0,
        farm=farm,
        web=args.web,
    )
    failed = [e for e in entries if e.error]
    _wrote(
        args,
        f"wrote {len(entries) - len(failed)} image(s), {out / 'index.md'} and {out / 'index.html'}"
        + (f"; {len(failed)} failed" if failed else ""),
    )
    return 1 if failed else 0


def cmd_import(args) -> int:
    from ..scene.shadertoy import fetch_shader, import_json, read_export, safe_name

    source = Path(args.source)
    if source.suffix.lower() == ".json" or source.is_file():
        if not source.is_file():
            raise UsageError(f"import {args.source}: file not found")
        shader = read_export(source)
    elif args.key:
        shader = fetch_shader(args.source, args.key)
    else:
        raise UsageError(f"import {args.source}: not a file; to fetch a shader by id give --key YOUR_API_KEY")
    info = shader.get("info", {}) if isinstance(shader.get("info"), dict) else {}
    out = Path(args.output) if args.output else Path(safe_name(info.get("name", ""), source.stem or "shadertoy"))
    if out.exists() and not out.is_dir():
        raise UsageError(f"-o {out}: exists and is not a folder")
    result = import_json(shader, out, args.media)
    if not args.quiet:
        print(result.report())
    return 0


def cmd_export(args) -> int:
    from ..apps.export import export_scene
    from ..scene.loaders import find_scene, load_scene

    out = Path(args.output)
    if out.suffix.lower() in (".html", ".htm"):
        from ..apps.web import export_command

        options = dict(size=args.size, preset=args.preset, include_dirs=tuple(args.include_dirs))
        _wrote(args, export_command(args.scene, out, **options))
        return 0
    if out.suffix.lower() != ".json":
        raise UsageError(f"-o {args.output}: write a Shadertoy export (.json) or a web page (.html)")
    scene = load_scene(find_scene(args.scene), tuple(args.include_dirs))
    problems = export_scene(scene, out, tuple(args.include_dirs))
    for line in problems:
        print(f"does not fit Shadertoy: {line}", file=sys.stderr)
    _wrote(args, f"wrote {out}" + (f" ({len(problems)} thing(s) do not fit; see above)" if problems else ""))
    return 0


def cmd_compare(args) -> int:
    import json
    import math

    from ..apps.compare import DEFAULT_MIN, compare

    if args.diff is not None and Path(args.diff).suffix.lower() != ".png":
        raise UsageError(f"--diff {args.diff}: the difference image is a .png file")
    from ..apps.compare import is_image_file, read_image
    from ..scene.loaders import load_scene

    # Each flag is checked against both scenes and named in the message; a parameter or preset one of
    # them lacks goes to the other (a student's extra knob), one that neither has is an error.
    # An image file (.png, .jpg, .npy) is compared as it is: a reference rendered once.
    sides = [
        read_image(s) if is_image_file(s) else load_scene(s, tuple(args.include_dirs), media=args.media)
        for s in (args.a, args.b)
    ]
    scenes = [s for s in sides if isinstance(s, Scene)]
    sets, preset = list(args.sets), args.preset
    for item in sets:
        name = item.partition("=")[0].strip()
        if "=" in item and not any(name in s.params for s in scenes):
            known = sorted({n for s in scenes for n in s.params})
            raise UsageError(
                f"--set {item}: neither scene declares a parameter '{name}'; they declare: "
                f"{', '.join(known) or '(none)'}"
            )
    if preset is not None and not any(preset in s.presets for s in scenes):
        raise UsageError(f"--preset {preset}: neither scene has this preset")
    chosen: list = []
    params: dict = {}
    common: dict = {}
    for key, side in zip((args.a, args.b), sides, strict=True):
        if not isinstance(side, Scene):
            chosen.append(side)
            continue
        args.scene, args.images = key, []
        args.sets = [i for i in sets if "=" not in i or i.partition("=")[0].strip() in side.params]
        args.preset = preset if preset in side.presets else None
        options = _lab_options(args)
        params.update(options.pop("params"))
        options.pop("preset")
        chosen.append(options.pop("scene"))
        common = common or options
    common.update(params=params, preset=preset)
    try:
        result = compare(
            chosen[0],
            chosen[1],
            metric=args.metric,
            time=args.time,
            frames=args.frames,
            fps=args.fps,
            target=args.target,
            **common,
        )
    except SceneError as err:
        if "target" in str(err):
            raise UsageError(f"--target {args.target}: {err}") from None
        raise
    minimum = args.min if args.min is not None else DEFAULT_MIN[args.metric]
    passed = result.passes(minimum)
    if args.diff:
        result.save_diff(args.diff)
    if args.json:
        value = result.value if math.isfinite(result.value) else None
        print(json.dumps(dict(metric=args.metric, value=value, min=minimum, passed=passed, diff=args.diff)))
    else:
        verdict = "ok" if passed else "BELOW the minimum"
        print(f"{result} (min {minimum:g}): {verdict}" + (f"; difference image {args.diff}" if args.diff else ""))
    return 0 if passed else 1


def cmd_new(args) -> int:
    from ..apps.templates import new_scene
    from ..base.paths import display_path

    scene_file = new_scene(args.name, args.template)
    shown = display_path(scene_file)
    files = ", ".join(sorted(p.name for p in scene_file.parent.iterdir()))
    print(f"wrote {display_path(scene_file.parent)}/ ({files}) from the '{args.template}' template")
    print(f"next: shaderlab live {shown}   (or: shaderlab render {shown} -o out.png; shaderlab info {shown})")
    return 0


COMMANDS = {
    "render": cmd_render,
    "live": cmd_live,
    "watch": cmd_watch,
    "bench": cmd_bench,
    "list": cmd_list,
    "info": cmd_info,
    "check": cmd_check,
    "sweep": cmd_sweep,
    "gallery": cmd_gallery,
    "import": cmd_import,
    "export": cmd_export,
    "compare": cmd_compare,
    "new": cmd_new,
}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    debug = "--debug" in argv
    try:
        args = _parser().parse_args(argv)
        if not args.command:
            _parser().print_help()
            return 2
        _start_timeout(getattr(args, "timeout", None))
        code = COMMANDS[args.command](args)
        sys.stdout.flush()  # a closed pipe shows here, inside the handler, not at interpreter exit
        return code
    except BrokenPipeError:
        # `shaderlab list | head -2`: the reader has gone; stop quietly as cat and ls do
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, what a shell reports for a tool stopped by a closed pipe
    except ShaderlabError as err:
        if debug:
            raise
        text = str(err)
        print(text if isinstance(err, CompileError) else f"error: {text}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130

"""The command line's options, each group declared once, and the one place parsed options become Lab arguments.

Every value option has a `type=` validator whose message gives the expected form
(`--size 1920x1080`), so a bad value is refused with the flag that gave it. Commands
add the groups they take; `lab_options(args)` turns the parsed scene options into
the keyword arguments of `shaderlab.Lab`.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, TypeVar

from ..base.errors import SceneError, UsageError

if TYPE_CHECKING:
    from ..apps.sweep import Vary
    from ..lab.lab import Lab
    from ..scene.model import Scene

Number = TypeVar("Number", int, float)

__all__ = [
    "size_value",
    "define_value",
    "positive",
    "finite",
    "frames_value",
    "count_value",
    "vary_value",
    "scene_options",
    "production_options",
    "farm_options",
    "size_option",
    "media_option",
    "warmup_option",
    "output_option",
    "time_option",
    "frames_option",
    "fps_option",
    "jobs_option",
    "progress_option",
    "quiet_option",
    "include_option",
    "keyframe_option",
    "timeout_option",
    "target_option",
    "json_option",
    "lab_options",
    "split_item",
]


# ------------------------------------------------------------------ value validators


def size_value(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(-?\d+)\s*[xX]\s*(-?\d+)\s*", text)
    if not m:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 640x360, found '{text}'")
    w, h = int(m.group(1)), int(m.group(2))
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError(
            f"width and height must be at least 1, found '{text}' (expected WIDTHxHEIGHT such as 640x360)"
        )
    return w, h


def define_value(text: str) -> tuple[str, str]:
    name, _, value = text.partition("=")
    if not re.fullmatch(r"[A-Za-z_]\w*", name):
        raise argparse.ArgumentTypeError(f"expected NAME or NAME=VALUE such as -D STEPS=64, found '{text}'")
    return name, value


def positive(kind: type[Number]) -> Callable[[str], Number]:
    """A validator for a number greater than 0 (`kind` int or float)."""

    def parse(text: str) -> Number:
        whole = "whole " if kind is int else ""
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a {whole}number greater than 0, found '{text}'") from None
        if not value > 0 or value != value or value == float("inf"):
            raise argparse.ArgumentTypeError(
                f"must be greater than 0, found '{text}' (expected a {whole}number such as 2)"
            )
        return value

    parse.__name__ = f"positive {kind.__name__}"
    return parse


def finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number such as 1.5, found '{text}'") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number such as 1.5, found '{text}'")
    return value


def frames_value(text: str) -> tuple[int, int | None] | int:
    from ..jobs.farm import parse_frames

    try:
        return parse_frames(text)
    except UsageError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def count_value(text: str) -> int:
    if not text.strip().isdigit():
        raise argparse.ArgumentTypeError(f"expected a whole number of 0 or more such as 3, found '{text}'")
    return int(text)


def vary_value(text: str) -> Vary:
    from ..apps.sweep import parse_vary

    try:
        return parse_vary(text)
    except UsageError as err:
        raise argparse.ArgumentTypeError(str(err).removeprefix(f"--vary {text}: ")) from None


# ------------------------------------------------------------------ option groups


def scene_options(p: argparse.ArgumentParser, headless: bool = True, positional: bool = True) -> None:
    """The scene and everything that changes what it renders (render, live, watch, bench, check, sweep, compare)."""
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
    size_option(p, "output size WIDTHxHEIGHT such as 640x360 (default: the scene's)")
    p.add_argument(
        "--set",
        dest="sets",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set a parameter (vectors: comma-separated)",
    )
    p.add_argument("--preset", metavar="NAME", help="apply a named preset of parameter values")
    p.add_argument(
        "-D",
        dest="defines",
        action="append",
        default=[],
        type=define_value,
        metavar="NAME[=VALUE]",
        help="add a #define to every program",
    )
    include_option(p)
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
    media_option(p)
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
    keyframe_option(p)
    p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
    quiet_option(p)
    if headless:
        timeout_option(p)


def production_options(p: argparse.ArgumentParser) -> None:
    """Supersampling, motion blur and tiles (render, bench, sweep)."""
    p.add_argument(
        "--ssaa", type=positive(int), default=1, metavar="N", help="N x N samples per pixel (rotated grid), 1 to 16"
    )
    p.add_argument(
        "--shutter",
        type=finite,
        default=0.0,
        metavar="S",
        help="motion blur: the shutter stays open S frames from each frame's time (0.5 = 180 degrees)",
    )
    p.add_argument(
        "--motion-samples", type=positive(int), metavar="N", help="time samples over the shutter (default 8)"
    )
    p.add_argument(
        "--tile", type=size_value, metavar="WxH", help="render in tiles of this size such as 512x512 (posters)"
    )


def farm_options(p: argparse.ArgumentParser, warmup_help: str) -> None:
    """The render farm's flags (render, sweep, gallery); see `shaderlab.jobs.farm`."""
    p.add_argument(
        "--farm",
        metavar="ray|HOST:PORT|ray://HOST:PORT",
        help="render on Ray: 'ray' joins RAY_ADDRESS or a local cluster (or starts one); HOST:PORT joins the "
        "cluster whose head is there; ray://HOST:PORT joins one through Ray Client",
    )
    p.add_argument("--farm-workers", type=positive(int), metavar="N", help="farm workers (default: as the CPUs allow)")
    p.add_argument("--farm-cpus-per-worker", type=positive(int), default=1, metavar="N", help="CPUs per farm worker")
    p.add_argument(
        "--farm-gpus-per-worker", type=positive(float), metavar="G", help="GPUs per farm worker (default: none)"
    )
    warmup_option(p, warmup_help)


def media_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--media", metavar="DIR", help="Shadertoy .json: the folder with the textures and cube maps it needs"
    )


def warmup_option(p: argparse.ArgumentParser, help: str, default: int | None = None) -> None:
    p.add_argument("--warmup", type=count_value, default=default, metavar="N", help=help)


def size_option(p: argparse.ArgumentParser, help: str) -> None:
    p.add_argument("--size", type=size_value, metavar="WxH", help=help)


def output_option(
    p: argparse.ArgumentParser, help: str, default: str | None = None, metavar: str = "FILE", required: bool = False
) -> None:
    """-o/--output: what a writing command writes (checked by `cli.output.check_output`)."""
    shown = f" (default: {default})" if default is not None else ""
    p.add_argument("-o", "--output", default=default, metavar=metavar, required=required, help=help + shown)


def time_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--time", type=finite, default=0.0, metavar="SECONDS", help="time of the first frame in seconds")


def frames_option(
    p: argparse.ArgumentParser, help: str, type: Callable[[str], Any] | None = None, default: int | None = None
) -> None:
    p.add_argument(
        "--frames",
        type=type or positive(int),
        default=default,
        metavar="N|A:B" if type is frames_value else "N",
        help=help,
    )


def fps_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--fps", type=positive(float), help="frames per second of the fixed time step")


def jobs_option(p: argparse.ArgumentParser, help: str) -> None:
    p.add_argument("--jobs", type=positive(int), default=1, metavar="N", help=help)


def progress_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--progress", action="store_true", default=None, help="always show the progress bar")


def quiet_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("-q", "--quiet", action="store_true", help="do not print what was written")


def include_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "-I",
        dest="include_dirs",
        action="append",
        default=[],
        metavar="DIR",
        help="add a folder to the #include search path",
    )


def keyframe_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--key",
        dest="keyframes",
        action="append",
        default=[],
        metavar="NAME=T:V,T:V",
        help="keyframe a parameter: values at times, linear (T:V:smooth|step|catmull-rom per key; "
        "vectors: T:X,Y,Z;T:X,Y,Z)",
    )


def timeout_option(
    p: argparse.ArgumentParser,
    help: str = "give up (exit 1) when the command runs longer than this",
    *,
    dest: str = "timeout",
    default: float | None = None,
) -> None:
    """--timeout: the whole command's (main() ends it), or with another `dest` a limit the command applies."""
    p.add_argument("--timeout", type=positive(float), default=default, dest=dest, metavar="SECONDS", help=help)


def target_option(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--target", default="screen", metavar="NAME", help=f"the target to {what} (default: screen)")


def json_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object")


# ------------------------------------------------------------------ parsed options -> Lab arguments


def split_item(item: str, flag: str, form: str) -> tuple[str, str]:
    if "=" not in item:
        raise UsageError(f"{flag} {item}: expected {form}")
    name, _, value = item.partition("=")
    return name.strip(), value.strip()


def keyframes(scene: Scene, items: list[str]) -> dict[str, str]:
    """`--key NAME=T:V,...` options, each checked against the scene's parameter."""
    from ..scene.keys import parse_keys_text

    result: dict[str, str] = {}
    for item in items:
        name, value = split_item(item, "--key", "NAME=TIME:VALUE,TIME:VALUE")
        if name not in scene.params:
            try:
                scene.check_param(name, 0)  # raises, naming the parameters the scene has
            except SceneError as err:
                raise UsageError(f"--key {item}: {err}") from None
        param = scene.params[name]
        parse_keys_text(
            value, param.parse, param.components, f"--key {item}", "step" if param.type == "bool" else "linear"
        )
        result[name] = value
    return result


def _textures(scene: Scene, args: argparse.Namespace) -> dict[str, str]:
    from ..scene.channels import image_textures

    images = getattr(args, "images", [])
    if images and not scene.shadertoy:
        raise UsageError(
            f"{images[0]}: image arguments are for single .glsl files; give a scene's textures with --texture NAME=FILE"
        )
    textures: dict[str, str] = {name: str(path) for name, path in image_textures(images).items()}
    for item in args.textures:
        name, value = split_item(item, "--texture", "NAME=FILE")
        try:
            scene.with_textures({name: value})
        except SceneError as err:
            raise UsageError(f"--texture {item}: {err}") from None
        textures[name] = value
    return textures


def _camera(args: argparse.Namespace) -> dict[str, str]:
    from ..lab.lab import _camera_value

    camera: dict[str, str] = {}
    for item in args.camera:
        key, value = split_item(item, "--camera", "KEY=VALUE, for example position=0,0,4")
        try:
            _camera_value(key, value)
        except SceneError as err:
            raise UsageError(f"--camera {item}: {err}") from None
        camera[key] = value
    return camera


def _params(scene: Scene, args: argparse.Namespace) -> dict[str, Any]:
    preset = getattr(args, "preset", None)
    if preset is not None:
        try:
            scene.param_values(preset)
        except SceneError as err:
            raise UsageError(f"--preset: {err}") from None
    params: dict[str, Any] = {}
    for item in args.sets:
        name, value = split_item(item, "--set", "NAME=VALUE")
        if name not in scene.params:
            try:
                scene.check_param(name, value)
            except SceneError as err:
                raise UsageError(f"--set {item}: {err}") from None
        params[name] = scene.params[name].parse(value, f"--set {item}")
    return params


def _cubemaps(scene: Scene, args: argparse.Namespace, textures: dict[str, str]) -> dict[str, list[str]]:
    from ..scene.channels import add_cube_channel

    cubemaps: dict[str, list[str]] = {}
    with_cubes = scene.with_textures(textures)
    for item in getattr(args, "cubemaps", []):
        name, value = split_item(item, "--cubemap", "NAME=CROSS.png or NAME=PX,NX,PY,NY,PZ,NZ")
        cubemaps[name] = [v.strip() for v in value.split(",")]
        try:
            with_cubes = add_cube_channel(with_cubes, name, [Path(v) for v in cubemaps[name]])
        except SceneError as err:
            raise UsageError(f"--cubemap {item}: {err}") from None
    return cubemaps


def _mouse(args: argparse.Namespace) -> tuple[float, ...] | None:
    if getattr(args, "mouse", None) is None:
        return None
    try:
        mouse = tuple(float(v) for v in args.mouse.split(","))
    except ValueError:
        mouse = ()
    if len(mouse) not in (2, 4) or not all(v == v and abs(v) != float("inf") for v in mouse):
        raise UsageError(f"--mouse {args.mouse}: expected X,Y or X,Y,CLICKX,CLICKY in pixels such as 120,80")
    return mouse


def _keys(args: argparse.Namespace) -> tuple[int, ...] | None:
    if getattr(args, "keys", None) is None:
        return None
    from ..scene.keyboard import key_codes

    try:
        return key_codes([k for k in args.keys.split(",") if k.strip()], f"--keys {args.keys}")
    except SceneError as err:
        raise UsageError(str(err)) from None


def _production(args: argparse.Namespace) -> dict[str, Any]:
    production: dict[str, Any] = {}
    if getattr(args, "ssaa", 1) != 1:
        if args.ssaa > 16:
            raise UsageError(f"--ssaa {args.ssaa}: expected 1 to 16 (N x N samples per pixel)")
        production["ssaa"] = args.ssaa
    if getattr(args, "shutter", 0.0) or getattr(args, "motion_samples", None):
        if args.shutter < 0:
            raise UsageError(f"--shutter {args.shutter:g}: expected a fraction of a frame of 0 or more such as 0.5")
        if not args.shutter:
            raise UsageError("--motion-samples: give the shutter too (--shutter 0.5 is a 180 degree shutter)")
        production.update(shutter=args.shutter, motion_samples=args.motion_samples)
    if getattr(args, "tile", None) is not None:
        production["tile"] = args.tile
    return production


def _audio(scene: Scene, args: argparse.Namespace) -> dict[str, Any]:
    if getattr(args, "audio", None) is None:
        return {}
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
    return dict(audio=args.audio, audio_channel=channel_value)


def lab_options(args: argparse.Namespace, *, size: tuple[int, int] | None = None) -> dict[str, Any]:
    """The keyword arguments of `shaderlab.Lab` that the command line gives (the scene and what changes
    what it renders, size, production settings, time and fps where the command has them), each checked once here
    so that a bad value is reported with the flag that gave it (the core's messages name no flags)."""
    from ..scene.loaders import load_scene

    scene = load_scene(args.scene, tuple(args.include_dirs), media=getattr(args, "media", None))
    # checked in the order the flags are listed in `--help`, so the first bad one is reported
    textures = _textures(scene, args)
    camera = _camera(args)
    params = _params(scene, args)
    cubemaps = _cubemaps(scene, args, textures)
    mouse, keys = _mouse(args), _keys(args)
    keyed = keyframes(scene, getattr(args, "keyframes", []))
    production = _production(args)
    audio = _audio(scene, args)
    # the clock, for the commands that take it (live keeps its own: --fixed-fps)
    clock = {name: getattr(args, name) for name in ("time", "fps") if hasattr(args, name)}
    return dict(
        **production,
        **audio,
        **clock,
        keyframes=keyed,
        scene=scene,
        size=size if size is not None else args.size,
        params=params,
        preset=getattr(args, "preset", None),
        defines=list(args.defines),
        textures=textures,
        camera=camera,
        include_dirs=list(args.include_dirs),
        cubemaps=cubemaps,
        mouse=mouse,
        keys=keys,
        alpha=True if getattr(args, "alpha", False) else None,
    )


def open_lab(options: dict[str, Any], **extra: Any) -> Lab:
    from ..lab.lab import Lab

    return Lab(**{**options, **extra})


def for_workers(options: dict[str, Any]) -> dict[str, Any]:
    """The options with the scene as its file's path: worker processes load it themselves."""
    from ..scene.model import Scene

    scene = options["scene"]
    if isinstance(scene, Scene) and not scene.sources:
        return {**options, "scene": str(scene.path)}
    return options


def wrote(args: argparse.Namespace, text: str) -> None:
    """Say what a command wrote (unless -q), on stderr: stdout stays free for data."""
    import sys

    if not getattr(args, "quiet", False):
        print(text, file=sys.stderr)

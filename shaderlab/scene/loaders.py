"""Finding and loading scenes: a name from `shaderlab list`, a scene folder, or a file of any registered format."""

from __future__ import annotations

from pathlib import Path

from ..base.errors import SceneError, closest
from ..base.paths import file_name, looks_like_path, scenes_dir
from . import formats
from .model import Scene

__all__ = ["find_scene", "list_scenes", "load_scene"]


def find_scene(arg: str) -> Path:
    """A scene name from `shaderlab list`, a path to a .toml or .glsl file, or a scene folder."""
    path = Path(file_name(arg))
    if path.is_dir():
        candidate = scenes_dir() / f"{arg}.toml"
        if not (candidate.is_file() and not looks_like_path(arg)):
            found = _scene_in_folder(path, arg)
            if found is not None:
                return found
    if looks_like_path(arg):
        if not path.is_file():
            raise SceneError(f"{arg}: file not found")
        return path
    candidate = scenes_dir() / f"{arg}.toml"
    if candidate.is_file():
        return candidate
    if path.is_file():
        return path
    names = [p.stem for p in list_scenes()]
    raise SceneError(f"no scene named '{arg}'{closest(arg, names)}; `shaderlab list` shows the scenes")


def _scene_in_folder(folder: Path, arg: str) -> Path | None:
    """The scene file of a scene folder: FOLDER/FOLDER.toml, scene.toml (`shaderlab new`, `import`),
    else its one .toml (a copied folder renamed); several other .toml files are a SceneError listing them."""
    for candidate in (folder / f"{folder.resolve().name}.toml", folder / "scene.toml"):
        if candidate.is_file():
            return candidate
    tomls = sorted(p for p in folder.glob("*.toml") if p.is_file() and not p.name.endswith(".presets.toml"))
    if len(tomls) == 1:
        return tomls[0]
    if tomls:
        names = ", ".join(p.name for p in tomls)
        raise SceneError(f"{arg}: a folder with {len(tomls)} scene files ({names}); give the one to open")
    return None


# the first bytes of the image and array files a scene reads as textures
_IMAGE_MAGIC = (
    (b"\x89PNG", "a PNG image"),
    (b"\xff\xd8\xff", "a JPEG image"),
    (b"GIF8", "a GIF image"),
    (b"\x76\x2f\x31\x01", "an EXR image"),
    (b"\x93NUMPY", "a numpy array (.npy)"),
    (b"#?RADIANCE", "an HDR image"),
)


def image_kind(path: Path) -> str | None:
    """'a PNG image' (and so on) when the file is an image or array rather than a scene, else None."""
    try:
        with open(path, "rb") as f:
            head = f.read(12)
    except OSError:
        return None
    if head[:4] == b"RIFF" and head[8:12] == b"WEBP":
        return "a WebP image"
    return next((kind for magic, kind in _IMAGE_MAGIC if head.startswith(magic)), None)


def list_scenes() -> list[Path]:
    return sorted(scenes_dir().glob("*.toml"))


def load_scene(path: Path | str, include_dirs: tuple[str, ...] = (), media: str | None = None) -> Scene:
    """Read and validate a scene: a name from `shaderlab list`, a scene folder, or a file in any
    registered format (a .toml scene, a Shadertoy export .json, a single GLSL file)."""
    path = find_scene(str(path)) if not Path(path).is_file() else Path(path)
    kind = image_kind(path)
    if kind is not None:
        raise SceneError(
            f"{path} is {kind}, not a scene; give it to a scene as a texture (--texture NAME={path}) "
            f"or after a single .glsl file (shaderlab render shader.glsl {path})"
        )
    read = formats.suffix_reader(path.suffix) or formats.reader("glsl-file")
    scene: Scene = read(path, tuple(include_dirs), media)
    return scene

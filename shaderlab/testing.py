"""A pytest plugin for testing shaders: GL fixtures and golden-image comparison.

Installed with shaderlab (the `pytest11` entry point `shaderlab`), so any project's tests get:

- `shaderlab_ctx`: the session's headless OpenGL context (`shaderlab.headless()`);
- `shaderlab_lab`: a factory, `shaderlab_lab("scene.glsl", size=(64, 64), **options) -> Lab`, each
  lab closed when the test ends;
- `shaderlab_render`: `shaderlab.render` on that context;
- `assert_image(image, name, psnr=..., ssim=...)`: the image against `references/NAME.png` beside
  the test file; `pytest --shaderlab-update` writes or rewrites the references.

A relative scene path given to the fixtures is looked up beside the test file first. On a
failed comparison the render, the reference and the difference (times 8) are written to
`<rootdir>/.shaderlab-failures/<test>/` and the message names the folder.

pytest loads this module in every run of every project that has shaderlab installed, so it
imports nothing but pytest and the standard library until a fixture or `assert_image` is used.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterator

import pytest

if TYPE_CHECKING:
    import numpy as np

    from .lab.lab import Lab

__all__ = ["assert_image", "FAILURES_DIR", "DIFF_GAIN"]

FAILURES_DIR = ".shaderlab-failures"
DIFF_GAIN = 8.0  # one level of difference shows as eight in the diff image
UPDATE_OPTION = "--shaderlab-update"


class _Running:
    """The test being run, so that `assert_image` (a plain function) knows its folder and name."""

    item: pytest.Item | None = None
    written: list[Path] = []


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("shaderlab", "shader tests (shaderlab)")
    group.addoption(
        UPDATE_OPTION,
        action="store_true",
        default=False,
        help="write the reference images of assert_image (references/NAME.png beside each test) from the renders",
    )


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item: pytest.Item) -> None:
    _Running.item = item


@pytest.hookimpl(trylast=True)
def pytest_runtest_teardown(item: pytest.Item) -> None:
    _Running.item = None


def pytest_terminal_summary(terminalreporter: Any) -> None:
    if _Running.written:
        terminalreporter.write_sep("-", f"shaderlab: wrote {len(_Running.written)} reference image(s); look at them")
        for path in _Running.written:
            terminalreporter.write_line(str(path))


# ------------------------------------------------------------------ fixtures


def _beside_test(request: pytest.FixtureRequest, scene: Any) -> Any:
    """A relative path that exists beside the test file, as that path; anything else as it is."""
    if isinstance(scene, (str, Path)) and not Path(scene).is_absolute():
        candidate = Path(request.path).parent / scene
        if candidate.exists():
            return candidate
    return scene


@pytest.fixture(scope="session")
def shaderlab_ctx() -> Any:
    """The process's headless OpenGL context (`shaderlab.headless()`), shared by the whole session."""
    import shaderlab

    return shaderlab.headless()


@pytest.fixture
def shaderlab_lab(request: pytest.FixtureRequest, shaderlab_ctx: Any) -> Iterator[Callable[..., Lab]]:
    """`shaderlab_lab(scene, size=(w, h), **options)`: a Lab on the session context (the options are
    `shaderlab.open`'s); every lab made is closed at teardown."""
    import shaderlab

    labs: list[Lab] = []

    def make(scene: Any, **options: Any) -> Lab:
        options.setdefault("ctx", shaderlab_ctx)
        lab = shaderlab.open(_beside_test(request, scene), **options)
        labs.append(lab)
        return lab

    yield make
    for lab in labs:
        lab.close()


@pytest.fixture
def shaderlab_render(request: pytest.FixtureRequest, shaderlab_ctx: Any) -> Callable[..., np.ndarray]:
    """`shaderlab_render(scene, size=(w, h), **options)`: `shaderlab.render` on the session context."""
    import shaderlab

    def render(scene: Any, **options: Any) -> np.ndarray:
        options.setdefault("ctx", shaderlab_ctx)
        return shaderlab.render(_beside_test(request, scene), **options)

    return render


# ------------------------------------------------------------------ golden images


def _rgba8(image: Any, name: str) -> np.ndarray:
    import numpy as np

    array = np.asarray(image)
    if array.dtype != np.uint8 or array.ndim != 3 or array.shape[2] not in (3, 4):
        raise TypeError(
            f"assert_image({name!r}): expected an (h, w, 3) or (h, w, 4) uint8 image, found {array.dtype} "
            f"{array.shape}; read the target as 8 bits (lab.read('screen')) or convert it first"
        )
    if array.shape[2] == 3:
        array = np.concatenate([array, np.full(array.shape[:2] + (1,), 255, np.uint8)], axis=2)
    return np.ascontiguousarray(array)


def _failure_dir(item: pytest.Item | None) -> Path:
    root = Path(item.config.rootpath) if item is not None else Path.cwd()
    test = re.sub(r"[^A-Za-z0-9_.-]+", "_", item.nodeid if item is not None else "outside-a-test").strip("_")
    return root / FAILURES_DIR / test


def _save_failure(item: pytest.Item | None, name: str, image: np.ndarray, reference: np.ndarray | None) -> Path:
    from .apps.compare import difference_image
    from .outputs.files import write_png

    folder = _failure_dir(item)
    folder.mkdir(parents=True, exist_ok=True)
    write_png(folder / f"{name}-actual.png", image)
    if reference is not None:
        write_png(folder / f"{name}-reference.png", reference)
        write_png(folder / f"{name}-diff.png", difference_image(reference, image, 255.0, gain=DIFF_GAIN))
    return folder


def _measures(
    reference: np.ndarray,
    image: np.ndarray,
    psnr: float | None,
    ssim: float | None,
    mean_diff: float | None,
    max_diff: float | None,
) -> list[tuple[str, float, str, float, bool]]:
    """(what, value, "at least" or "at most", limit, within) for each criterion asked for."""
    import numpy as np

    from .apps import compare

    rows = []
    if psnr is not None:
        value = compare.psnr(reference, image)
        rows.append(("PSNR (dB)", value, "at least", float(psnr), value >= psnr))
    if ssim is not None:
        value = compare.ssim(reference, image)
        rows.append(("SSIM", value, "at least", float(ssim), value >= ssim))
    if mean_diff is not None or max_diff is not None:
        diff = np.abs(image[..., :3].astype(np.int16) - reference[..., :3].astype(np.int16))
        if mean_diff is not None:
            mean = float(diff.mean())
            rows.append(("mean difference", mean, "at most", float(mean_diff), mean <= mean_diff))
        if max_diff is not None:
            peak = float(diff.max())
            rows.append(("max difference", peak, "at most", float(max_diff), peak <= max_diff))
    return rows


def assert_image(
    image: Any,
    name: str,
    *,
    psnr: float | None = None,
    ssim: float | None = None,
    mean_diff: float | None = None,
    max_diff: float | None = None,
    references: str | Path | None = None,
) -> None:
    """Fail unless `image` matches the golden image `references/NAME.png` beside the test file.

    `psnr`: the least PSNR in dB over RGB; `ssim`: the least mean SSIM; `mean_diff`, `max_diff`:
    the most mean and largest absolute difference per channel in 0-255 levels. Each one given
    must hold; with none given, PSNR of at least 35 dB. `references`: another folder of references.
    With `pytest --shaderlab-update` the image is written as the reference instead. A missing
    reference is a failure that names its path.
    """
    from .apps.compare import DEFAULT_MIN, read_image
    from .outputs.files import write_png

    item = _Running.item
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise ValueError(f"assert_image: the name {name!r} must be letters, digits, '_', '-' or '.' (a file name)")
    if references is not None:
        folder = Path(references)
    elif item is not None:
        folder = Path(item.path).parent / "references"
    else:
        raise RuntimeError("assert_image: outside a pytest test; pass references=FOLDER")
    path = folder / f"{name}.png"
    actual = _rgba8(image, name)
    if item is not None and item.config.getoption(UPDATE_OPTION):
        folder.mkdir(parents=True, exist_ok=True)
        write_png(path, actual)
        if path not in _Running.written:
            _Running.written.append(path)
        return
    if not path.is_file():
        saved = _save_failure(item, name, actual, None)
        pytest.fail(
            f"{name}: no reference image {path}; run pytest {UPDATE_OPTION} to write it, then look at it "
            f"(this render is in {saved})",
            pytrace=False,
        )
    reference = read_image(path)
    if reference.shape != actual.shape:
        saved = _save_failure(item, name, actual, None)
        pytest.fail(
            f"{name}: the render is {actual.shape[1]}x{actual.shape[0]} and the reference {path} is "
            f"{reference.shape[1]}x{reference.shape[0]} (this render is in {saved})",
            pytrace=False,
        )
    if psnr is None and ssim is None and mean_diff is None and max_diff is None:
        psnr = DEFAULT_MIN["psnr"]
    rows = _measures(reference, actual, psnr, ssim, mean_diff, max_diff)
    failed = [row for row in rows if not row[4]]
    if failed:
        saved = _save_failure(item, name, actual, reference)
        shown = "; ".join(f"{what} {value:.4g}, expected {bound} {limit:g}" for what, value, bound, limit, _ in failed)
        passed = "; ".join(
            f"{what} {value:.4g} (ok, {bound} {limit:g})" for what, value, bound, limit, ok in rows if ok
        )
        pytest.fail(
            f"{name}: {shown}{f'; {passed}' if passed else ''}; against {path}; "
            f"render, reference and difference x{DIFF_GAIN:g} in {saved}",
            pytrace=False,
        )

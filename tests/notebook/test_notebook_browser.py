"""The live notebook view in a real browser: Voilà serves a notebook with `shaderlab.notebook.view`,
headless Chromium (Debian's package, driven by Playwright) opens it, and every check reads the page.

Voilà runs the notebook in a kernel of this environment and renders its widgets without the
JupyterLab UI; the server is bound to 127.0.0.1 on a free port with a token. A second, shorter test
opens the same notebook in JupyterLab itself and runs its cell there: JupyterLab 4 sends widget
messages to a kernel subshell (a thread of its own), which Voilà does not, so only it shows
whether every GL call stays on the view's thread. The shader shows its
inputs as colours, so the page's pixels say what the kernel rendered:
    red   = x / width / 2 + iMouse.x / width / 2
    green = y / height / 2 + iMouse.y / height / 4 + fract(iTime) / 4
    blue  = k (a slider)        (the fixed version: 1 - k)
Expected frames come from `shaderlab.render` of the same scene, time, mouse and parameter. The
picture is read back from the <img> jupyter_rfb shows, at its natural (render) size, through a
canvas; the view sends a lossless PNG once the picture holds still, so the stated tolerance is
1 level per channel (the browser decodes PNG exactly; the slack covers nothing else).

Skipped (with the reason) only where Chromium, Playwright or Voilà is missing. On a failure the page
is saved as tests/_failures/notebook-browser.png (notebook-jupyterlab.png), with the server log
beside it.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import shaderlab

FAILURES = Path(__file__).resolve().parent.parent / "_failures"
SIZE = (96, 54)
SCALE = 3
TIME = 0.5
TOLERANCE = 1  # levels per channel, PNG frames

SHADER = """uniform float k;
void mainImage(out vec4 c, in vec2 p) {
    vec2 m = iMouse.xy / iResolution.xy;
    c = vec4(p.x / iResolution.x * 0.5 + m.x * 0.5,
             p.y / iResolution.y * 0.5 + m.y * 0.25 + fract(iTime) * 0.25,
             BLUE, 1.0);
}
"""
BROKEN_LINE = 4
SCENE = """title = "browser view"
size = [96, 54]
[params.k]
default = 0.25
range = [0.0, 1.0]
doc = "blue channel"
[[passes]]
kind = "fullscreen"
program = "view.glsl"
"""


def _chromium() -> str | None:
    return os.environ.get("SHADERLAB_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")


def _requirements() -> str | None:
    """Why the test cannot run here, or None."""
    if _chromium() is None:
        return "needs Chromium (Debian: apt-get install chromium; bash tools/setup.sh test installs it as root)"
    for module, extra in (("playwright", "test"), ("voila", "test"), ("jupyter_rfb", "notebook")):
        try:
            __import__(module)
        except ImportError:
            return f"needs {module} (pip install 'shaderlab[{extra}]')"
    return None


pytestmark = pytest.mark.skipif(_requirements() is not None, reason=str(_requirements()))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _notebook(path: Path, scene: Path) -> None:
    code = (
        "import shaderlab.notebook\n"
        f"v = shaderlab.notebook.view({str(scene)!r}, time={TIME}, playing=False, scale={SCALE})\n"
        "v"
    )
    notebook = {
        "cells": [{"cell_type": "code", "execution_count": None, "metadata": {}, "outputs": [], "source": code}],
        "metadata": {"kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"}},
        "nbformat": 4,
        "nbformat_minor": 5,
    }
    path.write_text(json.dumps(notebook))


def _write_shader(path: Path, blue: str) -> None:
    text = SHADER.replace("BLUE", blue)
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(text)
    tmp.replace(path)  # as an editor that saves by rename


def _expected(scene: Path, k: float, mouse: tuple[float, float] | None = None) -> np.ndarray:
    image = shaderlab.render(scene, time=TIME, frames=1, params={"k": k}, mouse=mouse)
    return image[..., :3].astype(int)


READ_PIXELS = """() => {
    const img = document.querySelector('.shaderlab-view-canvas img');
    if (!img || !img.complete || img.naturalWidth === 0) return null;
    const c = document.createElement('canvas');
    c.width = img.naturalWidth; c.height = img.naturalHeight;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    return {w: c.width, h: c.height, src: img.src, data: Array.from(g.getImageData(0, 0, c.width, c.height).data)};
}"""


def _frame(page) -> tuple[np.ndarray, str] | None:
    got = page.evaluate(READ_PIXELS)
    if got is None:
        return None
    image = np.array(got["data"], dtype=int).reshape(got["h"], got["w"], 4)[..., :3]
    return image, got["src"]


def _wait_frame(page, expected: np.ndarray, what: str, timeout: float = 20.0) -> np.ndarray:
    """Wait until the page shows `expected` within TOLERANCE; fail with the last difference."""
    deadline = time.monotonic() + timeout
    last = None
    while time.monotonic() < deadline:
        got = _frame(page)
        if got is not None and got[0].shape == expected.shape:
            last = got[0]
            if np.abs(last - expected).max() <= TOLERANCE:
                return last
        page.wait_for_timeout(100)
    diff = "no frame"
    if last is not None:
        mean = (last - expected).reshape(-1, 3).mean(axis=0)
        diff = (
            f"max difference {np.abs(last - expected).max()} levels, mean shown - expected per channel {mean.round(2)}"
        )
    raise AssertionError(f"{what}: the page never showed the expected frame within {TOLERANCE} level(s) ({diff})")


@contextlib.contextmanager
def _server(kind: str, folder: Path, notebook: Path):
    """Voilà (serving `notebook`) or JupyterLab on 127.0.0.1, a free port and a token: yields the URL."""
    port, token = _free_port(), os.urandom(12).hex()
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")  # the kernel's python
    for name, sub in (("JUPYTER_CONFIG_DIR", "config"), ("JUPYTER_RUNTIME_DIR", "runtime")):
        env[name] = str(folder / sub)  # nothing read from or written to the user's Jupyter folders
    env["JUPYTERLAB_WORKSPACES_DIR"] = str(folder / "workspaces")
    env["JUPYTERLAB_SETTINGS_DIR"] = str(folder / "settings")
    common = ["--no-browser", f"--port={port}"]
    if kind == "voila":
        command = [sys.executable, "-m", "voila", str(notebook), *common, "--Voila.ip=127.0.0.1", f"--token={token}"]
        url = f"http://127.0.0.1:{port}/?token={token}"
    else:
        command = [sys.executable, "-m", "jupyterlab", *common, "--ServerApp.ip=127.0.0.1"]
        command += [f"--IdentityProvider.token={token}", "--allow-root", f"--ServerApp.root_dir={folder}"]
        url = f"http://127.0.0.1:{port}/lab/tree/{notebook.name}?reset&token={token}"
    log_path = folder / f"{kind}.log"
    with open(log_path, "w") as log:
        server = subprocess.Popen(command, cwd=folder, env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                socket.create_connection(("127.0.0.1", port), 0.2).close()
                break
            except OSError:
                assert server.poll() is None, f"{kind} ended with {server.returncode}: {log_path.read_text()[-2000:]}"
                assert time.monotonic() < deadline, f"{kind} did not start listening in 30 s"
                time.sleep(0.2)
        yield url
    except BaseException:
        FAILURES.mkdir(exist_ok=True)
        shutil.copy(log_path, FAILURES / f"notebook-browser-{kind}.log")
        raise
    finally:
        server.terminate()
        try:
            server.wait(10)
        except subprocess.TimeoutExpired:
            server.kill()


@contextlib.contextmanager
def _page(url: str, name: str):
    """A headless Chromium page at `url`; on a failure its screenshot goes to tests/_failures/NAME.png."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=_chromium(), args=["--no-sandbox", "--disable-gpu"])
        page = browser.new_page(viewport={"width": 1200, "height": 900})
        try:
            page.goto(url, timeout=60000)
            yield page
        except BaseException:
            FAILURES.mkdir(exist_ok=True)
            page.screenshot(path=str(FAILURES / f"{name}.png"))
            raise
        finally:
            browser.close()


def _setup(tmp_path: Path) -> tuple[Path, Path, Path]:
    glsl = tmp_path / "view.glsl"
    scene = tmp_path / "view.toml"
    _write_shader(glsl, "k")
    scene.write_text(SCENE)
    notebook = tmp_path / "view.ipynb"
    _notebook(notebook, scene)
    return glsl, scene, notebook


def _drag_slider(page, dx: float) -> float:
    """Drag the first parameter slider's handle by dx pixels; returns the value its readout shows."""
    handle = page.locator(".shaderlab-view-params .widget-slider .noUi-handle").first
    box = handle.bounding_box()
    assert box is not None
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.mouse.down()
    page.mouse.move(box["x"] + box["width"] / 2 + dx, box["y"] + box["height"] / 2, steps=8)
    page.mouse.up()
    return float(page.locator(".shaderlab-view-params .widget-readout").first.inner_text())


def test_view_in_browser(tmp_path):
    glsl, scene, notebook = _setup(tmp_path)
    with _server("voila", tmp_path, notebook) as url, _page(url, "notebook-browser") as page:
        page.wait_for_selector(".shaderlab-view-canvas img", timeout=60000)

        # 1. The first frame is shaderlab.render of the same scene at the same time.
        first = _wait_frame(page, _expected(scene, 0.25), "first frame")

        # 2. Dragging the slider of k changes the frame: blue follows the slider's value.
        k = _drag_slider(page, 30)
        assert k > 0.3, f"the slider did not move (k = {k})"
        sliding = _wait_frame(page, _expected(scene, k), f"after the slider (k = {k})")
        assert np.abs(sliding[..., 2] - first[..., 2]).mean() > 10, "the slider did not change the frame"

        # 3. A drag on the picture sets iMouse to where it ended, in render pixels with y up.
        rect = page.locator(".shaderlab-view-canvas img").bounding_box()
        assert rect is not None
        assert abs(rect["width"] - SIZE[0] * SCALE) < 1.5, rect
        start = (rect["x"] + 30, rect["y"] + 120)
        end = (rect["x"] + 210.5, rect["y"] + 45.5)
        page.mouse.move(*start)
        page.mouse.down()
        page.mouse.move(*end, steps=6)
        page.mouse.up()
        mouse = (
            (end[0] - rect["x"]) * SIZE[0] / rect["width"],
            (rect["height"] - (end[1] - rect["y"])) * SIZE[1] / rect["height"],
        )
        dragged = _wait_frame(page, _expected(scene, k, mouse), f"after a drag to iMouse {mouse}")

        # 4. A broken save shows the error (file and line) under the view and keeps the last frame.
        broken = SHADER.replace("BLUE", "k").splitlines()
        broken[BROKEN_LINE - 1] = broken[BROKEN_LINE - 1].replace("p.x", "p.q +* 2")
        tmp = glsl.with_name("view.glsl.part")
        tmp.write_text("\n".join(broken) + "\n")
        tmp.replace(glsl)
        error = page.locator(".shaderlab-view-error pre")
        error.wait_for(timeout=15000)
        text = error.inner_text()
        assert f"view.glsl:{BROKEN_LINE}:" in text, text
        page.wait_for_timeout(600)  # the view polls 4 times a second: time for a wrong frame to appear
        kept = _frame(page)
        assert kept is not None and np.abs(kept[0] - dragged).max() <= TOLERANCE, "the last good frame was lost"

        # 5. Saving the fix recovers: the error goes and the new shader's frame shows.
        _write_shader(glsl, "1.0 - k")
        page.wait_for_function("() => !document.querySelector('.shaderlab-view-error pre')", timeout=15000)
        expected = _expected(scene, k, mouse)  # the scene's shader is the fixed one now
        _wait_frame(page, expected, "after the fix")
        assert np.abs(expected[..., 2] - dragged[..., 2]).mean() > 10, "the fix should change blue"


def test_view_in_jupyterlab(tmp_path):
    """The same notebook run in JupyterLab's UI: the frame is right and a slider drag re-renders it."""
    _, scene, notebook = _setup(tmp_path)
    with _server("lab", tmp_path, notebook) as url, _page(url, "notebook-jupyterlab") as page:
        page.wait_for_selector(".jp-Notebook .jp-Cell .jp-InputArea-editor", timeout=60000)
        # Run the cell once the kernel is connected (the status bar says "| Idle"): earlier, Lab drops it.
        page.wait_for_function("() => document.body.innerText.includes('| Idle')", timeout=60000)
        page.locator(".jp-Notebook .jp-Cell .jp-InputArea-editor").first.click()
        page.keyboard.press("Shift+Enter")
        page.wait_for_selector(".shaderlab-view-canvas img", timeout=60000)
        _wait_frame(page, _expected(scene, 0.25), "first frame in JupyterLab")
        k = _drag_slider(page, 30)
        _wait_frame(page, _expected(scene, k), f"after the slider in JupyterLab (k = {k})")

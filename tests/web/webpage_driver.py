"""Drives exported WebGL2 pages in Debian's Chromium through Playwright (software WebGL2: ANGLE on
SwiftShader), with every network request refused and recorded."""

from __future__ import annotations

import base64
import contextlib
import os
import shutil
from pathlib import Path
from typing import Any, Iterator

import numpy as np
import pytest

BROWSER_ARGS = [
    "--no-sandbox",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--ignore-gpu-blocklist",
]

# The fixed-step render of the page's contract, read back as base64 RGBA rows (top first).
RENDER_JS = """async (options) => {
  const result = await window.shaderlab.render(options);
  const pixels = window.shaderlab.readPixels();
  let text = "";
  for (let i = 0; i < pixels.length; i += 8192) text += String.fromCharCode.apply(null, pixels.subarray(i, i + 8192));
  result.pixels = btoa(text);
  return result;
}"""


def chromium() -> str | None:
    return os.environ.get("SHADERLAB_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")


def skip_without_browser() -> None:
    if chromium() is None:
        pytest.skip("needs Chromium (Debian: apt-get install chromium)")
    pytest.importorskip("playwright.sync_api", reason="needs Playwright (pip install playwright)")


class Pages:
    """One browser; `open(path)` loads a page paused, refusing (and recording) any request but the page."""

    def __init__(self, browser: Any):
        self.browser = browser
        self.refused: list[str] = []
        self.page_errors: list[str] = []

    def open(self, path: Path) -> Any:
        page = self.browser.new_page()
        url = path.resolve().as_uri()

        def route(request_route: Any) -> None:
            if request_route.request.url.split("?")[0] == url:
                request_route.continue_()
            else:
                self.refused.append(request_route.request.url)
                request_route.abort()

        page.route("**/*", route)
        page.on("pageerror", lambda error: self.page_errors.append(str(error)))
        page.goto(url + "?paused")
        page.evaluate("() => window.shaderlab.ready")
        return page

    @staticmethod
    def render(page: Any, **options: Any) -> tuple[np.ndarray, dict[str, Any]]:
        """The page's fixed-step frame (uint8 (h, w, 4), row 0 at the top) and the render's report."""
        result = page.evaluate(RENDER_JS, options)
        width, height = page.evaluate(
            "() => { const c = document.getElementById('view'); return [c.width, c.height]; }"
        )
        pixels = np.frombuffer(base64.b64decode(result.pop("pixels")), "u1").reshape(height, width, 4)
        return pixels, result


@contextlib.contextmanager
def pages() -> Iterator[Pages]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium(), args=BROWSER_ARGS)
        try:
            yield Pages(browser)
        finally:
            browser.close()


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    """PSNR in dB of the RGB channels of two uint8 images."""
    mse = float(np.mean((a[..., :3].astype("f8") - b[..., :3].astype("f8")) ** 2))
    return float("inf") if mse == 0 else 10.0 * np.log10(255.0**2 / mse)

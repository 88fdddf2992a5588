"""`shaderlab gallery --web`: a live page beside each picture, linked from both indexes, whose frame
in Chromium matches the gallery's own picture. One browser."""

from __future__ import annotations

import numpy as np
from PIL import Image
from webpage_driver import pages, psnr, skip_without_browser

import shaderlab


def test_gallery_web_pages_match_the_gallery_pictures(tmp_path):
    out = tmp_path / "gallery"
    code = shaderlab.main(["gallery", "feedback", "smin_blend", "--web", "--no-presets", "-q", "-o", str(out)])
    assert code == 0
    index_html, index_md = (out / "index.html").read_text(), (out / "index.md").read_text()
    for name in ("feedback", "smin_blend"):
        assert (out / f"{name}.html").is_file()
        assert f'href="{name}.html"' in index_html and f"]({name}.html)" in index_md
    skip_without_browser()
    with pages() as browser:
        for name in ("feedback", "smin_blend"):
            picture = np.asarray(Image.open(out / f"{name}.png").convert("RGBA"))
            page = browser.open(out / f"{name}.html")
            web, report = browser.render(page, time=0.0)
            page.close()
            assert report["errors"] == [] and web.shape == picture.shape
            assert psnr(web, picture) >= 35.0, f"{name}: {psnr(web, picture):.1f} dB"
        assert browser.refused == []

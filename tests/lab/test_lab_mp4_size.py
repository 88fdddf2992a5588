"""An MP4 of an odd size: the file holds the even size, and the message says it and the rendered one."""

from __future__ import annotations

import pytest

import shaderlab

imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")


def test_an_odd_sized_mp4_says_the_size_it_holds(ctx, tmp_path, capsys):
    scene = tmp_path / "gradient.glsl"
    scene.write_text("void mainImage(out vec4 c, in vec2 p) { c = vec4(p / iResolution.xy, 0.0, 1.0); }\n")
    path = tmp_path / "odd.mp4"
    code = shaderlab.main(["render", str(scene), "--size", "33x17", "--frames", "2", "-o", str(path)])
    err = capsys.readouterr().err
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = reader.__next__()
    reader.close()
    assert code == 0 and tuple(meta["size"]) == (34, 18)
    assert "(34x18, padded from 33x17" in err

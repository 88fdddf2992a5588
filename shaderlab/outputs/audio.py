"""Audio in outputs: a track's stretch muxed into an MP4 beside its video stream (ffmpeg)."""

from __future__ import annotations

import subprocess
from pathlib import Path

__all__ = ["mux_audio"]


def mux_audio(video: Path, track: Path, start: float, duration: float, out: Path) -> None:
    """Copy `video`'s stream into `out` with `duration` seconds of the track from `start`, as AAC."""
    import imageio_ffmpeg

    command = [imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-y", "-i", str(video)]
    command += ["-ss", f"{start:.6f}", "-i", str(track), "-map", "0:v:0", "-map", "1:a:0"]
    command += ["-c:v", "copy", "-c:a", "aac", "-b:a", "192k", "-t", f"{duration:.6f}", "-f", "mp4", str(out)]
    proc = subprocess.run(command, capture_output=True)
    if proc.returncode != 0:
        why = proc.stderr.decode("utf-8", "replace").strip().splitlines()
        raise OSError(why[-1] if why else "ffmpeg failed to add the audio")

"""Audio input: a track decoded once, and Shadertoy's 512x2 music texture at any time. No GL.

Shadertoy feeds a sound channel through a Web Audio AnalyserNode with fftSize 2048 (the default:
its player sets a property that does not exist, `fft = 512`), smoothingTimeConstant 0.5 and the
default decibel range [-100, -30], and uploads 512 bytes of each of its two outputs into an
R8 texture 512 wide and 2 high:

- row 0 (`texture(iChannel0, vec2(x, 0.25)).x`, or `texelFetch(..., ivec2(k, 0), 0)`): the
  spectrum. The 2048 samples ending at the frame's time, times a Blackman window
  (a0 = 0.42, a1 = 0.5, a2 = 0.08), through an FFT scaled by 1/2048; the magnitude of bin k is
  smoothed over frames, X_k(t) = 0.5 X_k(t - 1/fps) + 0.5 |FFT_k(t)|, mapped to decibels,
  20 log10 X, and to a byte, floor(255 (dB + 100) / 70) clipped to [0, 255]. Bin k is
  k * rate / 2048 Hz: the 512 texels span 0 .. rate / 4 (about 11 kHz at 44.1 kHz).
- row 1: the waveform, the first 512 of those 2048 samples as bytes floor(128 (1 + x)).

Offline every frame computes this from its own time alone (the smoothing re-evaluates the
previous frames' spectra, HISTORY of them, which reach below a byte's precision), so a frame is
a pure function of the track and its time: a music video renders the same every time, in any
order and in any number of processes. Silence gives a spectrum row of zeros and a flat
waveform of 128.

Decoding: .wav through the standard library's `wave` (8/16/24/32-bit PCM); anything else
(.mp3, .flac, float WAV, ...) through the ffmpeg binary that imageio-ffmpeg ships. Channels
are mixed to mono.
"""

from __future__ import annotations

import subprocess
import wave
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from ..base.errors import SceneError, UsageError

if TYPE_CHECKING:
    import numpy as np

    from ..scene.model import Scene
else:
    from ..base.lazy import numpy as np


__all__ = ["Track", "load_track", "FFT_SIZE", "TEXTURE_SIZE", "SMOOTHING", "MIN_DB", "MAX_DB", "music_texture"]

FFT_SIZE = 2048
TEXTURE_SIZE = (512, 2)
SMOOTHING = 0.5
MIN_DB, MAX_DB = -100.0, -30.0
HISTORY = 24  # frames of smoothing re-evaluated: 0.5^24 is far below one byte of the dB scale
FFMPEG_RATE = 44100


def blackman(n: int) -> np.ndarray:
    """The Web Audio analyser's window: a0 - a1 cos(2 pi i / n) + a2 cos(4 pi i / n)."""
    i = np.arange(n)
    return 0.42 - 0.5 * np.cos(2 * np.pi * i / n) + 0.08 * np.cos(4 * np.pi * i / n)


_WINDOW = blackman(FFT_SIZE)


@dataclass
class Track:
    path: Path
    samples: np.ndarray  # float32 mono in [-1, 1]
    rate: int
    _magnitudes: dict[int, np.ndarray] = field(default_factory=dict, repr=False)

    @property
    def duration(self) -> float:
        return len(self.samples) / self.rate

    def window(self, end: int) -> np.ndarray:
        """The FFT_SIZE samples before sample index `end` (silence outside the track)."""
        out = np.zeros(FFT_SIZE, "f8")
        lo, hi = max(end - FFT_SIZE, 0), min(end, len(self.samples))
        if hi > lo:
            out[lo - (end - FFT_SIZE) : hi - (end - FFT_SIZE)] = self.samples[lo:hi]
        return out

    def magnitude(self, end: int) -> np.ndarray:
        """|FFT| / FFT_SIZE of the windowed samples ending at `end`, the first 512 bins."""
        cached = self._magnitudes.get(end)
        if cached is None:
            spectrum = np.fft.rfft(self.window(end) * _WINDOW)[: TEXTURE_SIZE[0]]
            cached = np.abs(spectrum) / FFT_SIZE
            if len(self._magnitudes) > 4 * HISTORY:
                self._magnitudes.clear()
            self._magnitudes[end] = cached
        return cached

    def end_index(self, time: float) -> int:
        return int(np.floor(time * self.rate + 0.5))


def music_texture(track: Track, time: float, fps: float) -> np.ndarray:
    """Shadertoy's music texture at `time`: uint8 (2, 512), row 0 the spectrum, row 1 the waveform."""
    smoothed = np.zeros(TEXTURE_SIZE[0], "f8")
    for j in range(HISTORY, -1, -1):  # oldest first: the analyser's recursion, started from silence
        smoothed = SMOOTHING * smoothed + (1.0 - SMOOTHING) * track.magnitude(track.end_index(time - j / fps))
    return _texture(smoothed, track.window(track.end_index(time)))


def _texture(smoothed: np.ndarray, window: np.ndarray) -> np.ndarray:
    """The analyser's bytes: the smoothed magnitudes in dB over [MIN_DB, MAX_DB], the waveform."""
    with np.errstate(divide="ignore"):
        decibels = 20.0 * np.log10(smoothed)
    spectrum = np.clip(np.floor(255.0 / (MAX_DB - MIN_DB) * (decibels - MIN_DB)), 0, 255)
    wave_bytes = np.clip(np.floor(128.0 * (1.0 + window[: TEXTURE_SIZE[0]])), 0, 255)
    return np.stack([spectrum, wave_bytes]).astype(np.uint8)


# ------------------------------------------------------------------ live: playback and the input device

PLAYBACK_EXTRA_MESSAGE = (
    "playing audio needs sounddevice (pip install 'shaderlab[audio]'; on Linux also the libportaudio2 package)"
)


def _device_stream(kind: str, rate: int, callback: Callable[..., None]) -> Any:
    """A sounddevice stream (`output` or `input`, mono float32); raises UsageError when unavailable."""
    try:
        import sounddevice
    except (ImportError, OSError):  # OSError: the PortAudio library is missing
        raise UsageError(PLAYBACK_EXTRA_MESSAGE) from None
    make = sounddevice.OutputStream if kind == "output" else sounddevice.InputStream
    try:
        return make(samplerate=rate, channels=1, dtype="float32", callback=callback)
    except Exception as err:  # PortAudioError: no device
        raise UsageError(f"audio {kind}: no usable sound device ({err})") from None


class Player:
    """Plays a track in step with the frame times it is given (`sync`), for the live window.

    The sound follows the picture: a jump of more than RESYNC seconds between where the sound is
    and where the frames are (a seek, a reset, a slow frame) moves the sound; when no frame comes
    for HOLD seconds (paused) the output is silent until the next one.
    """

    RESYNC = 0.05
    HOLD = 0.25

    def __init__(self, track: Track, stream_factory: Any = None, clock: Callable[[], float] | None = None) -> None:
        import threading
        import time as _time

        self.track = track
        self.position = 0  # the next sample to play
        self.last_sync: float | None = None
        self.clock = clock or _time.monotonic
        self.lock = threading.Lock()
        self.stream = (stream_factory or _device_stream)("output", track.rate, self._callback)
        self.stream.start()

    def sync(self, time: float) -> None:
        target = self.track.end_index(time)
        with self.lock:
            if self.last_sync is None or abs(target - self.position) > self.RESYNC * self.track.rate:
                self.position = max(target, 0)
            self.last_sync = self.clock()

    def _callback(self, outdata: np.ndarray, frames: int, _time_info: Any, _status: Any) -> None:
        with self.lock:
            alive = self.last_sync is not None and self.clock() - self.last_sync < self.HOLD
            if not alive:
                outdata[:] = 0
                return
            start = self.position
            self.position += frames
        chunk = self.track.samples[start : start + frames]
        outdata[: len(chunk), 0] = chunk
        outdata[len(chunk) :] = 0

    def close(self) -> None:
        self.stream.stop()
        self.stream.close()


class LiveInput:
    """The default input device: its newest FFT_SIZE samples are the analyser's window, and the
    smoothing runs frame by frame as in a browser (a live input has no time to re-evaluate)."""

    RATE = 44100

    def __init__(self, stream_factory: Any = None) -> None:
        import threading

        self.buffer = np.zeros(FFT_SIZE, "f4")
        self.smoothed = np.zeros(TEXTURE_SIZE[0], "f8")
        self.lock = threading.Lock()
        self.stream = (stream_factory or _device_stream)("input", self.RATE, self._callback)
        self.stream.start()

    def _callback(self, indata: np.ndarray, frames: int, _time_info: Any, _status: Any) -> None:
        samples = np.asarray(indata[:, 0], "f4")[-FFT_SIZE:]
        with self.lock:
            self.buffer = np.concatenate([self.buffer[len(samples) :], samples])

    def music_texture(self) -> np.ndarray:
        with self.lock:
            window = self.buffer.astype("f8")
        magnitude = np.abs(np.fft.rfft(window * _WINDOW)[: TEXTURE_SIZE[0]]) / FFT_SIZE
        self.smoothed = SMOOTHING * self.smoothed + (1.0 - SMOOTHING) * magnitude
        return _texture(self.smoothed, window)

    def close(self) -> None:
        self.stream.stop()
        self.stream.close()


def load_track(path: str | Path) -> Track:
    """Decode an audio file to mono float32 (wav with the standard library, others with ffmpeg)."""
    path = Path(path)
    if not path.is_file():
        raise SceneError(f"audio file {path}: not found")
    if path.suffix.lower() == ".wav":
        try:
            return _read_wav(path)
        except (wave.Error, EOFError):
            pass  # float or compressed WAV: ffmpeg reads it
    return _read_ffmpeg(path)


def _read_wav(path: Path) -> Track:
    with wave.open(str(path), "rb") as w:
        channels, width, rate, count = w.getnchannels(), w.getsampwidth(), w.getframerate(), w.getnframes()
        raw = w.readframes(count)
    if width == 1:
        data = (np.frombuffer(raw, np.uint8).astype("f4") - 128.0) / 128.0
    elif width == 2:
        data = np.frombuffer(raw, "<i2").astype("f4") / 32768.0
    elif width == 3:
        b = np.frombuffer(raw, np.uint8).reshape(-1, 3).astype(np.int32)
        value = b[:, 0] | (b[:, 1] << 8) | (b[:, 2] << 16)
        data = (np.where(value >= 1 << 23, value - (1 << 24), value) / float(1 << 23)).astype("f4")
    elif width == 4:
        data = (np.frombuffer(raw, "<i4") / 2147483648.0).astype("f4")
    else:
        raise wave.Error(f"unsupported sample width {width}")
    mono = data.reshape(-1, channels).mean(axis=1).astype("f4")
    return Track(path, mono, rate)


def _read_ffmpeg(path: Path) -> Track:
    try:
        import imageio_ffmpeg
    except ImportError:
        raise UsageError(
            f"audio file {path}: decoding {path.suffix or 'this file'} needs imageio-ffmpeg "
            "(pip install 'shaderlab[video]'); .wav files need nothing"
        ) from None
    command = [imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(path), "-vn"]
    command += ["-ac", "1", "-ar", str(FFMPEG_RATE), "-f", "f32le", "-"]
    proc = subprocess.run(command, capture_output=True)
    if proc.returncode != 0 or not proc.stdout:
        why = proc.stderr.decode("utf-8", "replace").strip().splitlines()
        raise SceneError(f"audio file {path}: cannot decode it ({why[-1] if why else 'no audio stream'})")
    return Track(path, np.frombuffer(proc.stdout, "<f4").copy(), FFMPEG_RATE)


AUDIO_TARGET = "audio"


def with_audio(scene: Scene, channel: int | str = 0) -> tuple[Scene, str]:
    """The scene with the music texture, and the target that holds it: on iChannel`channel` of every
    pass where that channel is free (a new target 'audio'), or in place of the target named `channel`."""
    from dataclasses import replace

    from ..base.errors import closest
    from ..scene.channels import channel_slots
    from ..scene.model import FullscreenPass, MeshPass, Target

    music = Target(AUDIO_TARGET, size=TEXTURE_SIZE, format="r8", filter="linear", wrap="clamp")
    if isinstance(channel, str) and not channel.isdigit():
        old = scene.targets.get(channel)
        if old is None:
            names = list(scene.targets)
            raise SceneError(
                f"audio channel '{channel}': the scene has no such target{closest(channel, names)}; "
                f"give 0-3 (iChannel0..3) or one of: {', '.join(names) or '(no targets)'}"
            )
        if old.kind != "2d":
            raise SceneError(f"audio channel '{channel}': target '{channel}' is a {old.kind} target, not 2d")
        targets = dict(scene.targets)
        targets[channel] = replace(music, name=channel, filter=old.filter)
        return replace(scene, targets=targets), channel
    index = int(channel)
    if not 0 <= index <= 3:
        raise SceneError(f"audio channel {channel}: expected 0 to 3 (iChannel0..3) or a target name")
    name = AUDIO_TARGET
    while name in scene.targets:
        name += "_track"
    passes, bound = [], 0
    for p in scene.passes:
        if isinstance(p, (FullscreenPass, MeshPass)) and channel_slots(p)[index] is None:
            p = replace(p, reads=p.reads + ((f"iChannel{index}", name),))
            bound += 1
        passes.append(p)
    if not bound:
        raise SceneError(f"audio channel {index}: iChannel{index} is bound to a target in every pass")
    targets = {**scene.targets, name: replace(music, name=name)}
    return replace(scene, targets=targets, passes=tuple(passes)), name

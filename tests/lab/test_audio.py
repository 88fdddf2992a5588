"""Audio-reactive renders: Shadertoy's 512x2 music texture from generated tones, checked against a
numpy FFT written here from the Web Audio analyser's definition (Blackman window, |FFT| / N,
smoothing 0.5 per frame, dB range [-100, -30], bytes), and the track muxed into MP4."""

from __future__ import annotations

import subprocess
import wave

import numpy as np
import pytest

import shaderlab

RATE = 44100
N = 2048
# shows the music texture texel for texel: image row 0 (top) is texture row 1 (waveform)
SHOW = (
    "void mainImage(out vec4 c, in vec2 p) {"
    " c = vec4(texelFetch(iChannel0, ivec2(int(p.x), int(p.y)), 0).x, iChannelTime[0] / 100.0, 0.0, 1.0); }"
)


def write_wav(path, samples, rate=RATE):
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(np.clip(np.rint(samples * 32767), -32768, 32767).astype("<i2").tobytes())


def tone(seconds, frequency, amplitude):
    t = np.arange(int(seconds * RATE)) / RATE
    return amplitude * np.sin(2 * np.pi * frequency * t)


def reference_spectrum(samples, time, fps, frames_back=40):
    """The analyser's byte spectrum at `time`, its smoothing run over the frames before it."""
    i = np.arange(N)
    window = 0.42 - 0.5 * np.cos(2 * np.pi * i / N) + 0.08 * np.cos(4 * np.pi * i / N)
    smoothed = np.zeros(512)
    for j in range(frames_back, -1, -1):
        end = int(np.floor((time - j / fps) * RATE + 0.5))
        chunk = np.zeros(N)
        lo = max(end - N, 0)
        if end > 0:
            chunk[N - (end - lo) :] = samples[lo:end]
        smoothed = 0.5 * smoothed + 0.5 * np.abs(np.fft.fft(chunk * window)[:512]) / N
    with np.errstate(divide="ignore"):
        db = 20 * np.log10(smoothed)
    return np.clip(np.floor(255 / 70 * (db + 100)), 0, 255)


@pytest.fixture
def sine(tmp_path):
    path = tmp_path / "sine.wav"
    write_wav(path, tone(2.0, 440.0, 0.01))
    return path


def _music(ctx, audio, time, fps=30.0):
    scene = shaderlab.Scene.from_glsl(SHOW, name="music")
    return shaderlab.render(scene, size=(512, 2), time=time, fps=fps, audio=audio, ctx=ctx)


def test_a_440_hz_sine_lights_its_bin(ctx, sine):
    image = _music(ctx, sine, 1.0)
    spectrum = image[1, :, 0].astype(int)
    samples = np.frombuffer(wave.open(str(sine)).readframes(10**7), "<i2") / 32768.0
    expected = reference_spectrum(samples, 1.0, 30.0)
    assert int(np.argmax(spectrum)) == round(440 * N / RATE) == 20  # bin k is k * 44100 / 2048 Hz
    assert np.abs(spectrum - expected).max() <= 1  # floor() of nearly equal floats may differ by one
    assert spectrum[100:].max() < spectrum[20] - 100  # far from the tone: the window's side lobes only
    assert image[0, 0, 1] == round(255 * 1.0 / 100)  # iChannelTime is the frame's time


def test_the_spectrum_rises_at_an_onset_as_the_analyser_smooths_it(ctx, tmp_path):
    """Silence, then a tone from 0.5 s: two frames after the onset the smoothing (0.5 per frame)
    has not caught up, and the bytes follow the reference frame by frame."""
    path = tmp_path / "onset.wav"
    samples = np.concatenate([np.zeros(RATE // 2), tone(0.5, 440.0, 0.01)])
    write_wav(path, samples)
    decoded = np.frombuffer(wave.open(str(path)).readframes(10**7), "<i2") / 32768.0
    fps = 20.0
    peaks = []
    for k in (1, 2, 6):
        time = 0.5 + k / fps
        spectrum = _music(ctx, path, time, fps)[1, :, 0].astype(int)
        assert np.abs(spectrum - reference_spectrum(decoded, time, fps)).max() <= 1, k
        peaks.append(spectrum[20])
    assert peaks[0] < peaks[1] < peaks[2]


def test_the_waveform_row_is_the_window_start(ctx, tmp_path):
    path = tmp_path / "loud.wav"
    samples = tone(1.0, 220.0, 0.8)
    write_wav(path, samples)
    decoded = np.frombuffer(wave.open(str(path)).readframes(10**7), "<i2") / 32768.0
    image = _music(ctx, path, 0.5)
    end = int(0.5 * RATE + 0.5)
    expected = np.clip(np.floor(128 * (1 + decoded[end - N : end - N + 512])), 0, 255)
    assert np.array_equal(image[0, :, 0], expected)


def test_silence_gives_zeros(ctx, tmp_path):
    path = tmp_path / "silence.wav"
    write_wav(path, np.zeros(RATE))
    image = _music(ctx, path, 0.5)
    assert not image[1, :, 0].any()  # spectrum: -inf dB, byte 0
    assert (image[0, :, 0] == 128).all()  # waveform: 128 (1 + 0)


def test_frames_are_exact_in_any_order(ctx, sine):
    scene = shaderlab.Scene.from_glsl(SHOW, name="music")
    with shaderlab.open(scene, size=(512, 2), fps=24.0, audio=sine, ctx=ctx) as lab:
        in_order = [lab.read().copy() for _ in lab.frames(6)]
        lab.goto(3).step()
        assert np.array_equal(lab.read(), in_order[3])


def test_flac_decodes_like_the_wav(tmp_path, sine):
    ffmpeg = pytest.importorskip("imageio_ffmpeg").get_ffmpeg_exe()
    flac = tmp_path / "sine.flac"
    subprocess.run([ffmpeg, "-v", "error", "-i", str(sine), str(flac)], check=True)
    from shaderlab.lab.audio import load_track

    a, b = load_track(sine), load_track(flac)
    assert a.rate == b.rate == RATE and len(a.samples) == len(b.samples)
    assert np.abs(a.samples - b.samples).max() < 1e-6  # FLAC is lossless


def test_mp4_carries_the_track(ctx, tmp_path):
    ffmpeg = pytest.importorskip("imageio_ffmpeg").get_ffmpeg_exe()
    track = tmp_path / "a.wav"
    write_wav(track, tone(3.0, 1000.0, 0.5))
    glsl = tmp_path / "music.glsl"
    glsl.write_text(SHOW + "\n")
    out = tmp_path / "clip.mp4"
    args = ["render", str(glsl), "--size", "64x16", "--frames", "12", "--fps", "12", "--time", "0.5"]
    assert shaderlab.main(args + ["--audio", str(track), "-o", str(out)]) == 0
    decoded = subprocess.run(
        [ffmpeg, "-v", "error", "-i", str(out), "-f", "f32le", "-ac", "1", "-"], capture_output=True
    )
    sound = np.frombuffer(decoded.stdout, "<f4")
    assert abs(len(sound) / RATE - 1.0) < 0.05  # 12 frames at 12 fps: one second of the track
    spectrum = np.abs(np.fft.rfft(sound[2000:-2000]))
    assert abs(np.argmax(spectrum) * RATE / (len(sound) - 4000) - 1000.0) < 5.0


def test_audio_errors_name_the_file_and_channel(tmp_path, sine):
    missing = tmp_path / "nope.wav"
    with pytest.raises(shaderlab.SceneError, match="nope.wav: not found"):
        shaderlab.open(shaderlab.Scene.from_glsl(SHOW, name="m"), audio=missing)
    with pytest.raises(shaderlab.SceneError, match="audio channel 'musc': the scene has no such target"):
        shaderlab.open("sdf_primitives", audio=sine, audio_channel="musc")


class FakeStream:
    """Stands in for a sounddevice stream: the test calls the callback as the device would."""

    def __init__(self, kind, rate, callback):
        self.kind, self.rate, self.callback = kind, rate, callback
        self.started = self.closed = False

    def start(self):
        self.started = True

    def stop(self):
        pass

    def close(self):
        self.closed = True


def test_playback_follows_the_frame_times(sine):
    from shaderlab.lab.audio import Player, load_track

    track = load_track(sine)
    now = [100.0]
    player = Player(track, stream_factory=FakeStream, clock=lambda: now[0])
    out = np.ones((256, 1), "f4")
    player.stream.callback(out, 256, None, None)
    assert not out.any()  # no frame yet: silence
    player.sync(0.5)
    player.stream.callback(out, 256, None, None)
    start = int(0.5 * RATE + 0.5)
    assert np.array_equal(out[:, 0], track.samples[start : start + 256])  # the sound of the frame's time
    player.sync(0.5 + 256 / RATE)  # in step: the sound goes on where it was
    player.stream.callback(out, 256, None, None)
    assert np.array_equal(out[:, 0], track.samples[start + 256 : start + 512])
    player.sync(1.5)  # a seek: the sound jumps with the picture
    player.stream.callback(out, 256, None, None)
    assert np.array_equal(out[:, 0], track.samples[int(1.5 * RATE + 0.5) :][:256])
    now[0] += 1.0  # no frame for a second (paused): silence
    player.stream.callback(out, 256, None, None)
    assert not out.any()
    player.close()
    assert player.stream.closed


def test_the_input_device_feeds_the_texture(ctx):
    from shaderlab.lab.audio import LiveInput

    source = LiveInput(stream_factory=FakeStream)
    block = tone(0.1, 440.0, 0.01).astype("f4")[:, None]
    source.stream.callback(block, len(block), None, None)
    scene = shaderlab.Scene.from_glsl(SHOW, name="mic")
    with shaderlab.open(scene, size=(512, 2), audio=source, ctx=ctx) as lab:
        first = lab.step().read()[1, :, 0].astype(int)
        second = lab.step().read()[1, :, 0].astype(int)
    assert int(np.argmax(second)) == 20 and second[20] > first[20]  # smoothing 0.5 per frame, as live
    assert source.stream.closed

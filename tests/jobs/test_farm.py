"""The render farm against a real Ray runtime (one local cluster for the module, started with
`ray start --head` on free ports and stopped after), and `--frames A:B` / `-o -` without it.

Every farm output is compared with the local render of the same command, pixel for pixel: the
local render is the independent reference (the farm runs the same Lab on other processes).
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image


def _png_sequence():
    """What a `-o frames/%04d.png` render hands the farm: the output and its (default) encoding."""
    from shaderlab.outputs.files import parse_output
    from shaderlab.outputs.video import Encoding

    return parse_output("frames/%04d.png"), Encoding()


_PNG_SEQUENCE = _png_sequence()

HERE = Path(__file__).resolve().parent.parent
FARM = HERE / "scenes" / "farm"
GRADIENT = HERE / "scenes" / "core" / "gradient.glsl"
UNIFORMS = HERE / "scenes" / "teaching" / "uniforms.toml"
# a throw-away cluster, this machine only: on loopback (Ray's switch for it; see farm.use_loopback)
RAY_ENV = {"RAY_AUTH_MODE": "disabled", "RAY_USAGE_STATS_ENABLED": "0", "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}


def shaderlab(*args, env=None, timeout=180, **kw):
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", *map(str, args)],
        capture_output=True,
        text=True,
        env={**os.environ, **RAY_ENV, **(env or {})},
        timeout=timeout,
        **kw,
    )


def pixels(path) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im.convert("RGBA"))


def same_files(a: Path, b: Path, names):
    for name in names:
        np.testing.assert_array_equal(pixels(a / name), pixels(b / name), err_msg=name)


def local_frames(scene, n, size=None, **options):
    """The reference: frames 0..n-1 rendered in this process, one after another."""
    import shaderlab

    with shaderlab.open(str(scene), size=size, watch=False, **options) as lab:
        return [image.copy() for image in lab.frames(n)]


# ------------------------------------------------------------------ without the farm


def test_frames_slice_has_the_numbers_and_times_of_the_whole_render(tmp_path):
    whole, part = tmp_path / "whole", tmp_path / "part"
    whole.mkdir(), part.mkdir()
    assert shaderlab("render", GRADIENT, "--size", "8x4", "--frames", "12", "-o", whole / "f%03d.png").returncode == 0
    proc = shaderlab("render", GRADIENT, "--size", "8x4", "--frames", "5:9", "-o", part / "f%03d.png")
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in part.iterdir()) == [f"f{i:03d}.png" for i in range(5, 9)]
    same_files(whole, part, [f"f{i:03d}.png" for i in range(5, 9)])
    # blue = fract(iTime / 4) at 60 fps: frame 5 is at t = 5/60, an independent check of the time
    assert abs(int(pixels(part / "f005.png")[0, 0, 2]) - round(255 * (5 / 60 * 0.25))) <= 1


def test_stateful_slice_re_runs_the_declared_warm_up(tmp_path):
    """delay.toml keeps three frames of history and declares warmup = 2: a slice starting at frame 6
    renders frames 4 and 5 unseen, and equals the whole render's frames 6..9."""
    reference = local_frames(FARM / "delay.toml", 10)
    proc = shaderlab("render", FARM / "delay.toml", "--frames", "6:10", "-o", tmp_path / "d%02d.png")
    assert proc.returncode == 0, proc.stderr
    for i in range(6, 10):
        np.testing.assert_array_equal(pixels(tmp_path / f"d{i:02d}.png"), reference[i])
    # too short a warm-up (--warmup 0) starts with an empty history: blue (two frames back) is 0
    proc = shaderlab("render", FARM / "delay.toml", "--frames", "6:7", "--warmup", "0", "-o", tmp_path / "w%02d.png")
    assert proc.returncode == 0 and np.all(pixels(tmp_path / "w06.png")[..., 2] == 0)
    assert reference[6][..., 2].max() > 0


def test_raw_frames_on_stdout(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "shaderlab", "render", str(GRADIENT), "--size", "8x4", "--frames", "2:5", "-o", "-"],
        capture_output=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    reference = local_frames(GRADIENT, 5, size=(8, 4))
    assert proc.stdout == b"".join(f.tobytes() for f in reference[2:5])  # RGBA8, row 0 at the top, in order


def test_the_readme_ffmpeg_command_reads_the_raw_frames(tmp_path):
    """The pipe in docs/farm.md: `shaderlab render ... -o - | ffmpeg -f rawvideo -pixel_format rgba ...`."""
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    ffmpeg = imageio_ffmpeg.get_ffmpeg_exe()
    out = tmp_path / "clip.mp4"
    render = subprocess.Popen(
        [sys.executable, "-m", "shaderlab", "render", str(GRADIENT), "--size", "16x8", "--frames", "6", "-o", "-"],
        stdout=subprocess.PIPE,
    )
    encode = subprocess.run(
        [ffmpeg, "-loglevel", "error", "-f", "rawvideo", "-pixel_format", "rgba", "-video_size", "16x8"]
        + ["-framerate", "60", "-i", "-", "-c:v", "libx264", "-pix_fmt", "yuv420p", str(out)],
        stdin=render.stdout,
        capture_output=True,
        timeout=120,
    )
    render.stdout.close()
    assert render.wait(timeout=60) == 0 and encode.returncode == 0, encode.stderr
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    frames = list(reader)
    assert meta["size"] == (16, 8) and len(frames) == 6


EGL_CHECK = """
import numpy as np, shaderlab
from shaderlab.gl.context import headless_context
from shaderlab.jobs.egl_devices import egl_device_for_cuda, egl_devices
devices = egl_devices()
assert devices, devices
if "llvmpipe" in shaderlab.headless().info["GL_RENDERER"]:  # Mesa reports no CUDA ordinals
    assert all(d is None for d in devices) and egl_device_for_cuda([0]) is None, devices
ctx = headless_context(0)
by_index = shaderlab.render({scene!r}, size=(8, 4), ctx=ctx)
default = shaderlab.render({scene!r}, size=(8, 4))
assert np.array_equal(by_index, default)
print("ok", len(devices))
"""


def test_egl_devices_on_this_machine_and_a_context_on_one():
    """Mesa lists its EGL devices without CUDA ordinals (so a worker keeps the default); a context
    opened on device 0 by index renders what the default context renders. In a child process: after
    this process opened an EGL device context by index, a Ray head it started later failed to start
    Ray Client servers (seen here, not explained), and the cluster fixture of this module starts one."""
    proc = subprocess.run(
        [sys.executable, "-c", EGL_CHECK.format(scene=str(GRADIENT))], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0 and proc.stdout.startswith("ok"), proc.stderr


# ------------------------------------------------------------------ a real Ray cluster


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def head():
    """A two-CPU Ray head on free ports (its own temp folder, a small object store), joined by this
    process as a Ray driver; its addresses: `cluster` (HOST:PORT) and `client` (ray://HOST:PORT)."""
    saved = {k: os.environ.get(k) for k in RAY_ENV}
    os.environ.update(RAY_ENV)  # before Ray is imported: it reads the authentication mode then
    pytest.importorskip("ray")
    ray_bin = Path(sys.executable).with_name("ray")
    temp = tempfile.mkdtemp(prefix="slray")  # short: Ray's socket paths must fit in 107 bytes
    gcs, client = free_port(), free_port()
    head = subprocess.Popen(
        [
            str(ray_bin),
            "start",
            "--head",
            "--block",
            "--node-ip-address=127.0.0.1",  # a Ray head runs any code sent to it: not on the network
            f"--port={gcs}",
            f"--ray-client-server-port={client}",
            f"--dashboard-agent-listen-port={free_port()}",
            f"--metrics-export-port={free_port()}",
            f"--runtime-env-agent-port={free_port()}",
            f"--dashboard-port={free_port()}",
            "--num-cpus=2",
            "--object-store-memory=80000000",
            "--include-dashboard=false",
            "--disable-usage-stats",
            f"--temp-dir={temp}",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
        # a busy machine: give each Ray Client session's server more than the 30 s default to start
        env={**os.environ, "RAY_CLIENT_SERVER_CHECK_CHANNEL_TIMEOUT_S": "120"},
    )
    address = f"127.0.0.1:{gcs}"
    import ray

    from shaderlab.jobs.farm import use_loopback

    use_loopback(ray)  # an earlier test of this run may have imported Ray before RAY_ENV was set
    if ray.is_initialized():  # and left a runtime of its own joined
        ray.shutdown()
    deadline = time.time() + 90
    while True:  # Ray retries a closed port for minutes: wait for it here
        try:
            socket.create_connection(("127.0.0.1", gcs), timeout=1).close()
            break
        except OSError as err:
            if time.time() > deadline or head.poll() is not None:
                head.kill()
                raise RuntimeError(f"the test cluster did not start: {err}") from err
            time.sleep(0.5)
    state = {"cluster": address, "client": f"ray://127.0.0.1:{client}", "temp": temp}
    # The Ray Client probe first, before any driver joins: with a driver joined, this Ray's first
    # client session waited 30-130 s for its server, and later ones 2-5 s (measured here). A probe
    # that connects also says the cluster is up; otherwise this process waits for it as a driver.
    state["probe"] = _client_probe(state["client"])
    if state["probe"].returncode != 0:
        _join(ray, address, head, deadline)
    yield state
    ray.shutdown()
    # `ray start --block` stops the processes it started on SIGTERM or SIGINT (a shell's background
    # job ignores SIGINT); whatever is left of the cluster's session goes with killpg
    head.terminate()
    try:
        head.wait(timeout=10)
    except subprocess.TimeoutExpired:
        head.kill()
    try:
        os.killpg(head.pid, signal.SIGKILL)  # anything of this cluster still in its session
    except ProcessLookupError:
        pass
    shutil.rmtree(temp, ignore_errors=True)
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def _join(ray, address, head=None, deadline=None):
    """Join the test cluster as a Ray driver (this process), retrying while the head starts."""
    deadline = deadline or time.time() + 90
    while not ray.is_initialized():
        try:
            ray.init(address, logging_level="ERROR", log_to_driver=False)
        except Exception as err:
            if time.time() > deadline or (head is not None and head.poll() is not None):
                if head is not None:
                    head.kill()
                raise RuntimeError(f"the test cluster did not start: {err}") from err
            time.sleep(1)


def _client_probe(address):
    return subprocess.run(
        [sys.executable, "-c", CLIENT_PROBE.format(address=address)],
        capture_output=True,
        text=True,
        env={**os.environ, **RAY_ENV},
        timeout=180,
    )


@pytest.fixture(scope="module")
def cluster(head):
    """The test head's address as `--farm HOST:PORT` takes it (the farm joins as a Ray driver)."""
    return head["cluster"]


CLIENT_PROBE = "import ray; ray.init({address!r}, logging_level='ERROR', log_to_driver=False); ray.shutdown()"


def client_address(head) -> str:
    """The head's ray:// address, or a skip where Ray Client cannot start a client server here.

    The head starts one Ray Client server per client. One CI sandbox refused that ('Starting Ray
    client server failed', an empty server log) for every try; this probe is Ray alone, before any
    shaderlab code runs, so a skip says the machine cannot, never that shaderlab did not."""
    probe = head["probe"]
    if probe.returncode != 0:
        last = (probe.stderr.strip().splitlines() or ["no message"])[-1]
        # the per-client servers' own logs, for whoever looks into it (seen: empty, or a zombie shim)
        logs = sorted(Path(head["temp"]).glob("session_*/logs/ray_client_server_2*.*"))
        said = "; ".join(f"{p.name}: {(p.read_text(errors='replace').strip().splitlines() or [''])[-1]}" for p in logs)
        pytest.skip(f"Ray Client cannot start a client server on this machine: {last} [{said or 'no server log'}]")
    return head["client"]


@pytest.fixture(params=["ray://", "HOST:PORT"])
def joined(request, head):
    """The farm address both ways a cluster is joined: as a Ray driver and through Ray Client.

    Ray Client is the flaky one here: its proxy forks each client's server while gRPC threads run
    ("Other threads are currently calling into gRPC, skipping fork() handlers" in its log), and that
    server sometimes never starts (a client waits 30 s; the farm tries three times) or dies at once.
    Hence one test through it, first in this module (see `head`), a Ray-only probe before it, and a
    skip naming Ray's error when the farm's three tries all find no server."""
    return head["cluster"] if request.param == "HOST:PORT" else client_address(head)


def test_48_frame_sequence_matches_local(joined, tmp_path):
    local, farm = tmp_path / "local", tmp_path / "farm"
    local.mkdir(), farm.mkdir()
    common = ("render", GRADIENT, "--size", "16x8", "--frames", "48", "--fps", "24")
    assert shaderlab(*common, "-o", local / "f%03d.png").returncode == 0
    proc = shaderlab(*common, "-o", farm / "f%03d.png", "--farm", joined, "--progress", timeout=300)
    if joined.startswith("ray://") and "farm: cannot connect to ray://" in proc.stderr:
        pytest.skip(f"Ray Client's server for this client did not start: {proc.stderr.strip().splitlines()[-1]}")
    assert proc.returncode == 0, proc.stderr
    names = [f"f{i:03d}.png" for i in range(48)]
    assert sorted(p.name for p in farm.iterdir()) == names  # every frame once, nothing else
    same_files(local, farm, names)
    assert "48/48 frames" in proc.stderr and "frames/s" in proc.stderr and "left" in proc.stderr  # the bar
    summary = re.search(r"farm: 48 frames in [\d.]+ s .* on (\d) worker\(s\) \((.*)\); 0 retries", proc.stderr)
    assert summary, proc.stderr  # frames per worker add up (a worker that started late may have none)
    counts = [int(c.rsplit(": ", 1)[1]) for c in summary.group(2).split(", ")]
    assert len(counts) == int(summary.group(1)) <= 2 and sum(counts) == 48


def test_sweep_matches_local(cluster, tmp_path):
    args = ("sweep", UNIFORMS, "--size", "12x8", "--vary", "level=0:1:3", "--vary", "count=2,8")
    assert shaderlab(*args, "-o", tmp_path / "local.png").returncode == 0
    proc = shaderlab(*args, "-o", tmp_path / "farm.png", "--farm", cluster)
    assert proc.returncode == 0, proc.stderr
    np.testing.assert_array_equal(pixels(tmp_path / "farm.png"), pixels(tmp_path / "local.png"))
    assert "6 cells in" in proc.stderr


def test_gallery_matches_local(cluster, tmp_path):
    args = ("gallery", UNIFORMS, "feedback", FARM / "delay.toml", "--size", "16x12")
    assert shaderlab(*args, "-o", tmp_path / "local").returncode == 0
    proc = shaderlab(*args, "-o", tmp_path / "farm", "--farm", cluster)
    assert proc.returncode == 0, proc.stderr
    names = ["uniforms.png", "uniforms--bright.png", "feedback.png", "delay.png"]
    same_files(tmp_path / "local", tmp_path / "farm", names)
    assert (tmp_path / "farm" / "index.md").read_text() == (tmp_path / "local" / "index.md").read_text()


def test_compile_error_fails_before_any_farm_work(cluster, tmp_path):
    bad = tmp_path / "bad.glsl"
    bad.write_text("void mainImage(out vec4 c, in vec2 p) {\n    c = vec4(undefined_thing);\n}\n")
    proc = shaderlab("render", bad, "--frames", "4", "-o", tmp_path / "x%02d.png", "--farm", cluster)
    assert proc.returncode == 1 and "bad.glsl:2" in proc.stderr and "Traceback" not in proc.stderr
    assert "farm:" not in proc.stderr and not list(tmp_path.glob("x*.png"))


def farm(cluster, **kw):
    from shaderlab.jobs.farm import Farm

    return Farm(cluster, **kw)


def test_scene_folder_deleted_after_submission_still_renders(cluster, tmp_path, capsys):
    """Everything the scene reads (TOML, GLSL, an #include in a sub-folder, a texture) travels with the job."""
    import shaderlab
    from shaderlab.jobs.render import render_to
    from shaderlab.outputs.files import parse_output

    folder = tmp_path / "laptop"
    shutil.copytree(FARM / "bundle", folder)
    scene = folder / "scene.toml"
    reference = local_frames(scene, 6, params={"gain": 0.5})
    out = tmp_path / "out"
    out.mkdir()

    def delete(event, job):
        if event == "submitted":
            shutil.rmtree(folder)

    options = dict(scene=shaderlab.load_scene(scene), params={"gain": 0.5}, time=0.0, fps=60.0)
    with shaderlab.open(scene, params={"gain": 0.5}, watch=False) as lab:
        render_to(lab, parse_output(str(out / "f%d.png")), frames=6, options=options, farm=farm(cluster, hook=delete))
    assert not folder.exists()
    for i in range(6):
        np.testing.assert_array_equal(pixels(out / f"f{i}.png"), reference[i])
    assert "6 frames in" in capsys.readouterr().err


@pytest.mark.parametrize("scene", ["slow.glsl", "delay.toml"])
def test_killed_worker_costs_only_its_task(cluster, scene, monkeypatch):
    """A worker is killed (SIGKILL) right after its first result, with its next task in flight: that
    task is rendered again elsewhere and every frame arrives exactly once, identical to local. For
    the stateful delay line (warm-up 2, tasks of 4 frames) the orphaned chain restarts with its warm-up."""
    import shaderlab
    import shaderlab.jobs.farm as _farm

    monkeypatch.setattr(_farm, "MAX_TASK_FRAMES", 4)
    path = FARM / scene
    extra = {"size": (48, 32)} if scene.endswith(".glsl") else {"defines": {"SLOW": "1"}}
    reference = local_frames(path, 48, **extra)
    killed = []

    def kill(event, job):
        if event == "result" and not killed:
            victim = next(s for s in job.slots if s.inflight > 0 and s.info is not None)
            os.kill(victim.info["pid"], signal.SIGKILL)
            killed.append(victim.info["pid"])

    job = farm(cluster, workers=2, hook=kill)
    options = shaderlab.RenderOptions(time=0.0, fps=60.0, **extra)
    with shaderlab.open(str(path), watch=False, **extra) as lab:
        got = list(job.frames(str(path), options, lab, "screen", *_PNG_SEQUENCE, 0, 48, lab.scene.warmup))
    assert killed and job.retries >= 1
    assert [i for i, _ in got] == list(range(48))  # every frame exactly once, in order
    for i, image in got:
        np.testing.assert_array_equal(image, reference[i], err_msg=f"frame {i}")
    assert killed[0] not in {s.info["pid"] for s in job.slots if s.alive and s.info}


def test_stateful_scene_chunked_with_warm_up_or_on_one_worker(cluster, capsys):
    import shaderlab

    scene = shaderlab.load_scene(FARM / "delay.toml")
    assert scene.warmup == 2
    reference = local_frames(FARM / "delay.toml", 12)
    without = shaderlab.Scene.from_toml(
        (FARM / "delay.toml").read_text().replace("warmup = 2", "warmup = false"), base_dir=FARM, name="delay"
    )
    from shaderlab.jobs.farm_tasks import FrameTask

    chunks = [FrameTask(0, 0, 6, 0), FrameTask(4, 6, 12, 1)]  # the second chunk re-runs frames 4 and 5
    for chosen, tasks in ((scene, chunks), (without, [FrameTask(0, 0, 12, 0)])):
        job = farm(cluster, workers=2)
        options = shaderlab.RenderOptions(time=0.0, fps=60.0)
        with shaderlab.open(chosen, watch=False) as lab:
            got = list(job.frames(chosen, options, lab, "screen", *_PNG_SEQUENCE, 0, 12, chosen.warmup))
        assert [i for i, _ in got] == list(range(12))
        for i, image in got:
            np.testing.assert_array_equal(image, reference[i], err_msg=f"frame {i}")
        assert job.tasks == tasks and job.used <= len(tasks)
    err = capsys.readouterr().err
    assert "each chunk re-runs a warm-up of 2 frame(s)" in err
    assert "declares no warm-up" in err and "one worker renders them in order" in err


def test_farm_output_folder_written_by_the_workers(cluster, tmp_path):
    shared = tmp_path / "shared"
    shared.mkdir()
    local = tmp_path / "local"
    local.mkdir()
    common = ("render", GRADIENT, "--size", "8x8", "--frames", "3:9")
    assert shaderlab(*common, "-o", local / "f%02d.png").returncode == 0
    proc = shaderlab(*common, "-o", tmp_path / "f%02d.png", "--farm", cluster, "--farm-output", shared)
    assert proc.returncode == 0, proc.stderr
    names = [f"f{i:02d}.png" for i in range(3, 9)]
    assert sorted(p.name for p in shared.iterdir()) == names and not list(tmp_path.glob("f*.png"))
    same_files(local, shared, names)


def test_ctrl_c_cancels_outstanding_tasks_and_keeps_written_frames(cluster, tmp_path):
    _interrupt_a_farm_render(cluster, tmp_path, signal.SIGINT)


def test_sigterm_stops_a_farm_render_as_ctrl_c_does(cluster, tmp_path):
    """`timeout` and CI runners send SIGTERM: the same clean stop, not Ray's exit handler."""
    _interrupt_a_farm_render(cluster, tmp_path, signal.SIGTERM)


def _interrupt_a_farm_render(cluster, tmp_path, sig):
    import ray

    _join(ray, cluster)  # to read the cluster's free CPUs below

    out = tmp_path / "frames"
    out.mkdir()
    proc = subprocess.Popen(
        [sys.executable, "-m", "shaderlab", "render", str(FARM / "slow.glsl"), "--size", "64x48"]
        + ["--frames", "100000", "-o", str(out / "f%05d.png"), "--farm", cluster],
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, **RAY_ENV},
        # as from a terminal: a shell's background job (a CI script's, say) passes SIGINT on ignored
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.time() + 120
    while len(list(out.glob("f*.png"))) < 5 and time.time() < deadline:
        time.sleep(0.1)
    proc.send_signal(sig)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "interrupted" in stderr and "Traceback" not in stderr
    names = sorted(p.name for p in out.iterdir())
    assert len(names) >= 5 and names == [f"f{i:05d}.png" for i in range(len(names))]  # no gaps, no temporaries
    for name in names:
        assert pixels(out / name).shape == (48, 64, 4)  # a truncated PNG would not decode
    deadline = time.time() + 30  # the workers were stopped: the cluster's CPUs are free again
    while ray.available_resources().get("CPU", 0) < 2 and time.time() < deadline:
        time.sleep(0.5)
    assert ray.available_resources().get("CPU", 0) == 2


def test_farm_ray_joins_the_cluster_that_RAY_ADDRESS_names(cluster, tmp_path):
    local, farm = tmp_path / "local", tmp_path / "farm"
    local.mkdir(), farm.mkdir()
    common = ("render", GRADIENT, "--size", "8x8", "--frames", "6")
    assert shaderlab(*common, "-o", local / "f%d.png").returncode == 0
    proc = shaderlab(*common, "-o", farm / "f%d.png", "--farm", "ray", env={"RAY_ADDRESS": cluster})
    assert proc.returncode == 0, proc.stderr
    same_files(local, farm, [f"f{i}.png" for i in range(6)])
    assert re.search(r"farm: 6 frames in .* on [12] worker\(s\)", proc.stderr), proc.stderr


def test_unreachable_head_is_one_clear_error_without_waiting(tmp_path):
    pytest.importorskip("ray")
    port = free_port()  # closed again: nothing listens there
    proc = shaderlab("render", GRADIENT, "--frames", "2", "-o", tmp_path / "f%d.png", "--farm", f"127.0.0.1:{port}")
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr.strip() == (
        f"error: farm: cannot connect to 127.0.0.1:{port}: Connection refused (is a Ray head running there? `ray start --head`)"
    )
    assert not list(tmp_path.glob("f*.png"))
    proc = shaderlab("render", GRADIENT, "--frames", "2", "-o", tmp_path / "f%d.png", "--farm", "head")
    assert proc.returncode == 2 and "expected 'ray', 'HOST:PORT' or 'ray://HOST:PORT', found 'head'" in proc.stderr


def test_time_independent_bakes_travel_with_the_job(cluster, tmp_path):
    """baked.toml: the caller bakes the table and the volume once and ships them; the bake that reads
    iTime is each worker's own. Frames 4..11 (so no worker's first frame is frame 0) match local."""
    local, farm = tmp_path / "local", tmp_path / "farm"
    local.mkdir(), farm.mkdir()
    common = ("render", FARM / "baked.toml", "--frames", "4:12", "--set", "seed=0.7")
    assert shaderlab(*common, "-o", local / "f%02d.png").returncode == 0
    proc = shaderlab(*common, "-o", farm / "f%02d.png", "--farm", cluster, "--farm-workers", "2")
    assert proc.returncode == 0, proc.stderr
    assert "farm: the bakes of table, volume travel with the job (0.0 MiB)" in proc.stderr
    same_files(local, farm, [f"f{i:02d}.png" for i in range(4, 12)])

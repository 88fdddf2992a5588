"""The render farm's pure parts, without Ray or GL: the --frames parser, task splitting, the scene
bundle's hashing and materialising, path remapping, and the chunking decision."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from shaderlab.base.errors import RenderError, UsageError
from shaderlab.jobs.bundles import make_bundle, materialise, mirror, remap_paths
from shaderlab.jobs.farm_tasks import FrameTask, chunking, parse_frames, split_even, split_frames

# ------------------------------------------------------------------ --frames


def test_frames_count_and_slices():
    assert parse_frames("48") == 48
    assert parse_frames("10:20") == (10, 20)
    assert parse_frames(" 7: ") == (7, None)
    assert parse_frames(":5") == (0, 5)
    assert parse_frames("0:1") == (0, 1)


@pytest.mark.parametrize("text", ["0", "-3", "x", "5:5", "6:2", "1:2:3", "a:4", "1.5:3", ":", "-1:4"])
def test_frames_rejects_bad_text(text):
    if text == ":":  # the whole clip: allowed
        assert parse_frames(text) == (0, None)
        return
    with pytest.raises(UsageError):
        parse_frames(text)


# ------------------------------------------------------------------ splitting


def kept(tasks):
    return [i for t in tasks for i in range(t.first, t.end)]


@given(
    first=st.integers(0, 50),
    n=st.integers(1, 200),
    workers=st.integers(1, 9),
    warmup=st.one_of(st.none(), st.integers(0, 30)),
    max_frames=st.integers(1, 40),
)
def test_every_frame_is_kept_exactly_once_in_order(first, n, workers, warmup, max_frames):
    tasks = split_frames(first, first + n, workers, warmup, max_frames=max_frames)
    assert kept(tasks) == list(range(first, first + n))
    chains = [t.chain for t in tasks]
    for t in tasks:
        assert 0 < t.kept <= max_frames
        if warmup == 0:  # stateless: no warm-up, no chains
            assert t.start == t.first and t.chain is None
        elif warmup is None:  # one chain that builds the state up from frame 0
            assert t.start == 0 and t.chain == 0
        else:
            assert t.start == max(0, t.first - warmup)
    if warmup:
        assert chains == sorted(chains) and len(set(chains)) == min(workers, n)  # one chain per worker


def test_stateless_work_gives_about_four_tasks_per_worker():
    tasks = split_frames(0, 48, 2, 0)
    assert len(tasks) == 8 and {t.kept for t in tasks} == {6}
    assert split_frames(0, 3, 4, 0) == [FrameTask(0, 0, 1), FrameTask(1, 1, 2), FrameTask(2, 2, 3)]
    long = split_frames(0, 100000, 2, 0)  # a long render: tasks stay small (results, Ctrl-C, crashes)
    assert max(t.kept for t in long) == 32 and kept(long) == list(range(100000))


def test_warm_up_chunks_are_one_chain_per_worker_and_start_early():
    assert split_frames(10, 40, 3, 4) == [FrameTask(6, 10, 20, 0), FrameTask(16, 20, 30, 1), FrameTask(26, 30, 40, 2)]
    assert split_frames(0, 10, 2, 8) == [FrameTask(0, 0, 5, 0), FrameTask(0, 5, 10, 1)]  # never before frame 0
    # a chain longer than a task: its later tasks can also start with the warm-up (on another worker)
    assert split_frames(0, 8, 1, 2, max_frames=4) == [FrameTask(0, 0, 4, 0), FrameTask(2, 4, 8, 0)]
    assert split_frames(3, 9, 2, None, max_frames=4) == [FrameTask(0, 3, 6, 0), FrameTask(0, 6, 9, 0)]


def test_split_even_lengths_differ_by_at_most_one():
    runs = split_even(10, 4)
    assert runs == [(0, 2), (2, 5), (5, 7), (7, 10)]
    assert split_even(2, 5) == [(0, 1), (1, 2)]


def test_chunking_says_why():
    assert chunking(False, None, 4)[0] == 0
    warm, why = chunking(True, None, 4)
    assert warm is None and "declares no warm-up" in why and "one worker" in why
    warm, why = chunking(True, 3, 4)
    assert warm == 3 and "warm-up of 3" in why
    assert chunking(True, 3, 1)[0] is None


# ------------------------------------------------------------------ the bundle


def write(path: Path, data: bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    return path


def test_bundle_hashes_contents_and_paths(tmp_path):
    import hashlib

    a = write(tmp_path / "s" / "scene.toml", b"title = 'x'\n")
    b = write(tmp_path / "s" / "lib" / "x.glsl", b"float f() { return 1.0; }\n")
    one = make_bundle([a, b, a])
    assert set(one.files) == {str(a.resolve()), str(b.resolve())}
    assert one.files[str(b.resolve())] == hashlib.sha256(b.read_bytes()).hexdigest()  # an independent sha256
    assert make_bundle([b, a]).id == one.id  # order and duplicates do not matter
    write(b, b"float f() { return 2.0; }\n")
    two = make_bundle([a, b])
    assert two.id != one.id and two.files[str(a.resolve())] == one.files[str(a.resolve())]
    c = write(tmp_path / "t" / "scene.toml", a.read_bytes())
    three = make_bundle([c, b])
    assert three.id != two.id and len(three.blobs) == 2  # same contents are stored once
    assert make_bundle([a, b], {"glsl": "/x"}).id != two.id


def test_same_contents_are_stored_once(tmp_path):
    a = write(tmp_path / "a.glsl", b"same")
    b = write(tmp_path / "b.glsl", b"same")
    bundle = make_bundle([a, b])
    assert len(bundle.files) == 2 and len(bundle.blobs) == 1 and bundle.size == 4


def test_missing_file_is_named(tmp_path):
    with pytest.raises(RenderError, match="gone.png"):
        make_bundle([tmp_path / "gone.png"])


def test_materialise_mirrors_absolute_paths_and_checks_hashes(tmp_path):
    src = tmp_path / "laptop" / "scenes"
    a = write(src / "scene.toml", b"a")
    b = write(src / "textures" / "t.png", b"\x89PNG")
    bundle = make_bundle([a, b])
    root = tmp_path / "worker"
    materialise(bundle, root)
    assert mirror(root, a).read_bytes() == b"a" and mirror(root, b).read_bytes() == b"\x89PNG"
    assert mirror(root, b).relative_to(root) == b.resolve().relative_to("/")
    # relative layout kept: the scene's "textures/t.png" is beside the scene's copy
    assert (mirror(root, a).parent / "textures" / "t.png").is_file()
    mirror(root, b).write_bytes(b"half")  # a file a killed worker left wrong is written again
    materialise(bundle, root)
    assert mirror(root, b).read_bytes() == b"\x89PNG"
    digest = bundle.files[str(b.resolve())]
    bundle.blobs[digest] = b"tampered"
    with pytest.raises(RenderError, match="does not match its hash"):
        materialise(bundle, root)


def test_remap_paths_reaches_into_dataclasses_and_containers():
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class Inner:
        file: Path
        name: str

    @dataclass(frozen=True)
    class Outer:
        inner: tuple[Inner, ...]
        table: dict

    value = Outer((Inner(Path("/a/b.png"), "/not/a/path"),), {Path("/k"): [Path("/v")]})
    out = remap_paths(value, lambda p: Path("/root") / p.relative_to("/"))
    assert out.inner[0].file == Path("/root/a/b.png") and out.inner[0].name == "/not/a/path"
    assert out.table == {Path("/root/k"): [Path("/root/v")]}


def test_scene_warmup_key():
    from shaderlab import Scene, SceneError

    body = '[[passes]]\nkind = "fullscreen"\nprogram = "slow.glsl"\n'
    here = Path(__file__).resolve().parent.parent / "scenes" / "farm"

    def scene(text):
        return Scene.from_toml(text + body, base_dir=here)

    assert scene("warmup = 3\n").warmup == 3
    assert scene("frames = 5\nwarmup = true\n").warmup == 5
    assert scene("warmup = false\n").warmup is None
    assert scene("").warmup is None
    with pytest.raises(SceneError, match="warmup"):
        scene("warmup = -1\n")
    with pytest.raises(SceneError, match="warmup"):
        scene("warmup = 1.5\n")


def test_gpu_worker_picks_the_egl_device_of_its_cuda_id():
    from shaderlab.jobs.egl_devices import pick_egl_device

    # an NVIDIA node: EGL lists the GPUs (maybe not in CUDA order) plus a software device
    devices = [2, 0, 1, None]
    assert pick_egl_device(devices, [1]) == 2 and pick_egl_device(devices, [2]) == 0
    assert pick_egl_device(devices, [7]) is None and pick_egl_device(devices, []) is None
    assert pick_egl_device([None], [0]) is None  # Mesa: the default device

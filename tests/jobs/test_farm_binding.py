"""A Ray runtime the farm starts itself listens on loopback unless an address is named; joining a
running cluster (RAY_ADDRESS, or one `ray start` left on this machine) leaves its address alone.
The test head of tests/jobs/test_farm.py is started on 127.0.0.1 too."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from shaderlab.jobs import farm

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def no_cluster(monkeypatch):
    services = pytest.importorskip("ray._private.services")
    monkeypatch.setattr(services, "canonicalize_bootstrap_address", lambda addr, temp_dir=None: None)


def test_a_runtime_of_its_own_listens_on_loopback(no_cluster):
    assert farm.local_runtime_options(None, farm.LOOPBACK) == {"_node_ip_address": "127.0.0.1"}
    assert farm.Farm().node_ip_address == "127.0.0.1"
    assert farm.local_runtime_options(None, "10.1.2.3") == {"_node_ip_address": "10.1.2.3"}


def test_a_running_cluster_keeps_its_address(monkeypatch):
    services = pytest.importorskip("ray._private.services")
    monkeypatch.setattr(services, "canonicalize_bootstrap_address", lambda addr, temp_dir=None: "10.0.0.5:6379")
    assert farm.local_runtime_options(None, farm.LOOPBACK) == {}
    assert farm.local_runtime_options("10.0.0.5:6379", farm.LOOPBACK) == {}


@pytest.mark.parametrize("path", ["tests/jobs/test_farm.py", "tools/bench.py"])
def test_the_project_heads_start_on_loopback(path):
    text = (ROOT / path).read_text("utf-8")
    starts = [m.start() for m in re.finditer(r'"start",\s*"--head"', text)]
    assert starts
    for at in starts:
        assert "--node-ip-address=127.0.0.1" in text[at : at + 800], path


def test_loopback_addresses_switch_ray_to_loopback(monkeypatch):
    import types

    assert farm.is_loopback("127.0.0.1") and farm.is_loopback("localhost") and not farm.is_loopback("10.0.0.5")
    constants = types.SimpleNamespace(ENABLE_RAY_CLUSTER=True)
    fake_ray = types.SimpleNamespace(_private=types.SimpleNamespace(ray_constants=constants))
    monkeypatch.delenv("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", raising=False)
    farm.use_loopback(fake_ray)
    assert constants.ENABLE_RAY_CLUSTER is False
    import os

    assert os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] == "0"

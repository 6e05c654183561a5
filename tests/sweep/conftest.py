"""Shared fixtures of the sweep tests: the fake kinds in the registry, one Dask cluster per session."""

from __future__ import annotations

import logging

import pytest
from distributed import Client, LocalCluster

from sweep.fakekind import FAKE_KINDS, SEED_FIELD, RegisterFakeKinds
from uavgames.core import registry
from uavgames.sweep import spec as spec_mod


@pytest.fixture
def fake_kinds(monkeypatch):
    """The fake kinds registered in this process (with their seed field)."""
    for name, module in FAKE_KINDS.items():
        monkeypatch.setitem(registry.KINDS, name, module)
        monkeypatch.setitem(spec_mod.SEED_FIELDS, name, SEED_FIELD)


@pytest.fixture(scope="session")
def cluster():
    """Two worker processes, one thread each, no dashboard; the fake kinds registered on every worker."""
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR) as c:
        with Client(c, set_as_default=False) as client:
            client.register_plugin(RegisterFakeKinds())
        yield c


@pytest.fixture
def client(cluster):
    with Client(cluster, set_as_default=False) as cl:
        yield cl

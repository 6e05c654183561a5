"""Shared fixtures of the sweep tests: the fake kinds in the registry, one Dask cluster per session."""

from __future__ import annotations

import pytest
from distributed import Client

from sweep.fakekind import FAKE_KINDS, SEED_FIELD, RegisterFakeKinds
from uavgames.core import registry
from uavgames.sweep import spec as spec_mod
from uavgames.sweep.run import local_cluster


@pytest.fixture
def fake_kinds(monkeypatch):
    """The fake kinds registered in this process (with their seed field)."""
    for name, module in FAKE_KINDS.items():
        monkeypatch.setitem(registry.KINDS, name, module)
        monkeypatch.setitem(spec_mod.SEED_FIELDS, name, SEED_FIELD)


@pytest.fixture(scope="session")
def cluster():
    """Two worker processes, one thread each, no dashboard; the fake kinds registered on every worker."""
    with local_cluster(2) as c:
        with Client(c, set_as_default=False) as client:
            client.register_plugin(RegisterFakeKinds())
        yield c


@pytest.fixture
def client(cluster):
    with Client(cluster, set_as_default=False) as cl:
        yield cl

"""Fixtures of the sweep tests: the small spec (`sweep.reference`) and one real LocalCluster."""

from __future__ import annotations

import logging
from collections.abc import Iterator
from typing import Any

import pytest

from sweep.reference import SMALL_DOC
from twoinertia.sweep import spec_from_mapping


@pytest.fixture
def small_doc() -> dict[str, Any]:
    return dict(SMALL_DOC)


@pytest.fixture(scope="session")
def small_spec():
    return spec_from_mapping(SMALL_DOC, source="small.toml")


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    """Two worker processes, one thread each, on 127.0.0.1."""
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=":0",  # any free port: 8787 may be taken
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as c,
    ):
        yield c

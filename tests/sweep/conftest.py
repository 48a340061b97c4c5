"""Shared sweep specs and one real LocalCluster (two worker processes on 127.0.0.1).

`SMALL` is a lean sine sweep (short runs, a few hundred of them, several chunks)
whose runs are also paper cases: ``fig09_sine_invdz`` with ``eps_mrad``,
``amplitude_Nm``, ``freq_Hz`` and ``duration_s`` set (the reference of
`tests/sweep/test_runner.py`).
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from typing import Any

import pytest

from twoinertia.sweep import spec_from_mapping

EPS_MRAD = (0.0, 3.0, 6.0, 9.0)
AMPLITUDES_NM = (0.5, 1.0, 1.5)
SMALL_DOC: dict[str, Any] = {
    "name": "small",
    "scenario": "sine",
    "sampling": "grid",
    "chunk_size": 15,
    "settings": {"duration_s": "0.25 s", "freq_Hz": 8},
    "parameters": {
        "eps": {"values": [f"{e} mrad" for e in EPS_MRAD]},
        "amplitude_Nm": {"values": list(AMPLITUDES_NM)},
        "f_pd_Hz": {"range": [20, 100], "points": 10},
    },
}
"""120 runs of 0.25 s in 8 chunks."""


@pytest.fixture
def small_doc() -> dict[str, Any]:
    return dict(SMALL_DOC)


@pytest.fixture(scope="session")
def small_spec():
    return spec_from_mapping(SMALL_DOC, source="small.toml")


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as c,
    ):
        yield c

"""Executors give identical results: in-process batch, local processes, a Dask distributed cluster."""
from __future__ import annotations

import json

import numpy as np
import pytest

from furl_twin.analysis import cases as C
from furl_twin.analysis.cases import AnalysisError
from furl_twin.analysis.parallel import DaskCluster, InProcess, LocalProcesses, cpu_count, make_executor, split
from furl_twin.analysis.sweep import sweep
from furl_twin.cli.main import main

GRID = C.parse_wind("9:16:0.5")


@pytest.fixture(scope="module")
def cases(paper_spec):
    return C.make_cases(paper_spec, "MT", [8.0, 10.0, 13.0])


@pytest.fixture(scope="module")
def reference(cases):
    return sweep(cases, GRID, tc=True, executor=InProcess())


def _same(a, b):
    assert len(a.curves) == len(b.curves)
    for x, y in zip(a.curves, b.curves):
        assert (x.param, x.value, x.v_enter, x.v_exit) == (y.param, y.value, y.v_enter, y.v_exit)
        for bx, by in ((x.up, y.up), (x.down, y.down)):
            for name in ("wind", "yaw", "furl", "power", "t_settle"):
                assert np.array_equal(getattr(bx, name), getattr(by, name)), name
        assert np.array_equal(x.tc, y.tc)


def test_local_processes_identical(cases, reference):
    ex = LocalProcesses(2)
    try:
        res = sweep(cases, GRID, tc=True, executor=ex)
    finally:
        ex.close()
    assert res.executor == "local processes"
    _same(reference, res)


def test_dask_cluster_identical(cases, reference, capsys):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp://", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        ex = DaskCluster(cluster.scheduler_address)
        try:
            res = sweep(cases, GRID, tc=True, executor=ex)
        finally:
            ex.close()
        argv = ["sweep", "--param", "MT", "--values", "8,13", "--wind", "9:16:0.5", "--no-tc", "--json", "--no-progress"]
        assert main(argv + ["--scheduler", cluster.scheduler_address]) == 0
        on_dask = json.loads(capsys.readouterr().out)
    assert res.executor == "dask"
    _same(reference, res)
    assert main(argv + ["--workers", "1"]) == 0
    here = json.loads(capsys.readouterr().out)
    assert on_dask["executor"] == "dask" and here["executor"] == "in-process"
    assert on_dask["curves"] == here["curves"]


def test_split_balances_cost():
    groups = split(list(range(6)), [5, 1, 1, 1, 1, 1], 2)
    loads = sorted(sum([5, 1, 1, 1, 1, 1][i] for i in g) for g in groups)
    assert loads == [5, 5]
    assert sorted(i for g in groups for i in g) == list(range(6))


def test_executor_choice_and_errors():
    assert isinstance(make_executor(1), InProcess)
    assert isinstance(make_executor(None, work=100), InProcess)
    big = make_executor(None, work=10**6)
    assert isinstance(big, LocalProcesses if cpu_count() > 1 else InProcess)
    big.close()
    with pytest.raises(AnalysisError, match="--scheduler"):
        make_executor(None, "localhost:1")
    with pytest.raises(AnalysisError, match="cannot connect"):
        DaskCluster("tcp://127.0.0.1:9", timeout_s=0.5)

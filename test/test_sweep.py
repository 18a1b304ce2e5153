"""``riser sweep`` on Dask distributed: identical case results in-process, on a LocalCluster of
one and of two workers and on a real ``dask scheduler`` with two ``dask worker`` processes;
a killed worker loses and doubles nothing; ``--resume`` reruns only what is missing; failing
cases are reported in their rows; the long-term damage is the probability-weighted sum.

Reference: each case run directly in this process (:func:`riser_ros.sweep.case.run_case`, no
Dask). Every engine must return exactly the same numbers (bit for bit: the same code on the
same inputs, one thread per worker); only the timing keys may differ. Cases are short (4 s
of a 12-element riser with VIV) so the file stays near a minute on a loaded 2-core machine.
"""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml

from riser_ros.analysis import load_dataset
from riser_ros.analysis.fatigue import fatigue_of
from riser_ros.cli import main
from riser_ros.sweep import load_sweep, run_sweep, sweep_and_report, sweep_from_dict
from riser_ros.sweep.case import TIMING_KEYS, case_task, run_case
from riser_ros.sweep.engine import JOURNAL_NAME, case_configs, read_journal
from riser_ros.sweep.results import long_term_fatigue

ROOT = Path(__file__).resolve().parent.parent
BASE = str(ROOT / "config" / "riser.yaml")
SMALL = {"solver.n_elements": 12, "solver.dt": 0.001, "viv.enabled": True}
SCATTER = {"base": BASE, "duration": 4.0, "transient": 1.0, "set": SMALL,
           "scatter": {"speeds": [0.3, 0.6], "directions": [0.0, 90.0],
                       "probability": [[0.4, 0.1], [0.3, 0.2]]}}


def _file(tmp_path: Path, data: dict, name: str = "sweep.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def _comparable(result: dict) -> dict:
    return {k: v for k, v in result.items() if k not in TIMING_KEYS + ("recording",)}


def _bare(sweep) -> list[dict]:
    """Each case run in this process, no Dask."""
    out = []
    for case, (cfg, err, key) in zip(sweep.cases, case_configs(sweep)):
        assert err is None, err
        out.append(run_case(case_task(case.index, case.name, key, cfg, sweep.duration,
                                      sweep.sample_rate)))
    return out


@pytest.fixture(scope="module")
def scatter(tmp_path_factory):
    """(sweep file, sweep, in-process reference results) of the 2 x 2 scatter diagram."""
    path = _file(tmp_path_factory.mktemp("scatter"), SCATTER)
    sweep = load_sweep(path)
    return path, sweep, _bare(sweep)


@pytest.fixture(scope="module")
def cluster():
    """The address of a LocalCluster of two worker processes shared by the tests below (each
    cluster start costs seconds on a loaded machine); the 1-worker test starts its own, as
    ``riser sweep --workers 1`` does."""
    from distributed import LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0", silence_logs=40) as c:
        yield c.scheduler_address


def _same(results: list[dict], reference: list[dict]) -> None:
    assert len(results) == len(reference)
    for got, ref in zip(results, reference):
        assert got["status"] == "ok", got.get("error")
        assert _comparable(got) == _comparable(ref), f"case {ref['index']} differs"


def test_the_reference_cases_move_and_count_damage(scatter):
    _, _, ref = scatter
    for r in ref:
        assert r["status"] == "ok", r["error"]
        # VIV at 0.3 and 0.6 m/s: cross-flow RMS between 1e-3 D and 2 D, a mode number
        assert 1e-3 < r["max_rms_a_over_d"]["crossflow"] < 2.0
        assert r["dominant_mode"]["crossflow"] >= 1
        assert max(r["fatigue"]["damage_rate_per_year"]) > 0


def test_an_isotropic_riser_gives_the_same_case_at_0_and_90_degrees(scatter):
    """The pipe is axisymmetric: turning the current by 90 deg turns the response and leaves
    every statistic and each node's worst-spot damage the same (round-off: measured 4e-15)."""
    _, sweep, ref = scatter
    by = {(c.speed, c.direction): r for c, r in zip(sweep.cases, ref)}
    for speed in (0.3, 0.6):
        a, b = by[(speed, 0.0)], by[(speed, 90.0)]
        for key in ("max_rms_a_over_d", "dominant_frequency_hz"):
            for d in ("inline", "crossflow"):
                assert b[key][d] == pytest.approx(a[key][d], rel=1e-9)
        assert b["dominant_mode"] == a["dominant_mode"]
        np.testing.assert_allclose(b["fatigue"]["damage_rate_per_year"],
                                   a["fatigue"]["damage_rate_per_year"], rtol=1e-9, atol=0)


def test_the_long_term_damage_is_the_probability_weighted_sum(scatter):
    """sum_i p_i D_i per node and hot spot, worst spot per node, life 1 / (DFF D_lt); with all
    the probability on one bin it is that bin's damage rate exactly."""
    _, sweep, ref = scatter
    lt = long_term_fatigue(sweep, ref, dff=3.0)
    spots = sum(c.probability * np.asarray(r["fatigue"]["rate_per_year_spots"])
                for c, r in zip(sweep.cases, ref))
    np.testing.assert_allclose(lt["damage_rate_per_year"], spots.max(axis=1), rtol=1e-12)
    rate = np.asarray(lt["damage_rate_per_year"])
    inner = rate > 0
    np.testing.assert_allclose(np.asarray(lt["life_years"])[inner], 1 / (3.0 * rate[inner]),
                               rtol=1e-12)
    assert lt["probability_covered"] == pytest.approx(1.0, abs=1e-12)
    one = sweep_from_dict({**SCATTER, "scatter": {**SCATTER["scatter"],
                                                  "probability": [[0, 0], [1, 0]]}})
    lt1 = long_term_fatigue(one, ref, dff=1.0)
    np.testing.assert_array_equal(lt1["damage_rate_per_year"],
                                  ref[2]["fatigue"]["damage_rate_per_year"])


def test_one_worker_gives_the_in_process_results(scatter, tmp_path):
    _, sweep, ref = scatter
    run = run_sweep(sweep, tmp_path, workers=1, progress=False)
    assert run.workers == 1 and run.ran == 4 and run.reused == 0
    _same(run.results, ref)
    assert len(set(r["worker"] for r in run.results)) == 1
    assert all(v > 0 for v in run.memory_per_worker_bytes.values())


def test_a_local_cluster_of_two_gives_the_in_process_results(scatter, tmp_path, cluster):
    _, sweep, ref = scatter
    run = run_sweep(sweep, tmp_path, scheduler=cluster, progress=False)
    assert run.workers == 2 and run.ran == 4 and run.reused == 0
    _same(run.results, ref)
    assert len(run.memory_per_worker_bytes) == 2


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(procs: list[subprocess.Popen]) -> None:
    for p in reversed(procs):
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in reversed(procs):
        try:
            p.wait(timeout=15)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=5)


def test_a_dask_scheduler_and_two_dask_workers_give_the_same_results(scatter, tmp_path):
    """The standard commands, as separate processes on localhost, driven by ``riser sweep
    --scheduler``; then the table, CSV and summary.json are checked."""
    path, sweep, ref = scatter
    dask = Path(sys.executable).parent / "dask"
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    logs = [open(tmp_path / f"{n}.log", "w") for n in ("scheduler", "worker1", "worker2")]
    procs: list[subprocess.Popen] = []
    try:
        procs.append(subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port",
                                       str(port), "--no-dashboard"], env=env,
                                      stdout=logs[0], stderr=subprocess.STDOUT))
        for log in logs[1:]:
            procs.append(subprocess.Popen([dask, "worker", address, "--nthreads", "1",
                                           "--nworkers", "1", "--host", "127.0.0.1",
                                           "--no-dashboard"], env=env, cwd=tmp_path,
                                          stdout=log, stderr=subprocess.STDOUT))
        from distributed import Client
        deadline = time.monotonic() + 90
        while True:   # the scheduler takes a moment to listen
            try:
                with Client(address, timeout="5s") as c:
                    c.wait_for_workers(2, timeout=60)
                break
            except OSError:
                assert time.monotonic() < deadline, (tmp_path / "scheduler.log").read_text()
                time.sleep(0.5)
        out = tmp_path / "out"
        assert main(["sweep", str(path), "--scheduler", address, "--out", str(out),
                     "--quiet", "--no-plots"]) == 0
    finally:
        _stop(procs)
        for log in logs:
            log.close()
    journal = read_journal(out / JOURNAL_NAME)
    got = [journal[r["key"]] for r in ref]
    _same(got, ref)
    assert len({r["worker"] for r in got}) == 2, "both dask workers took cases"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["workers"] == 2 and summary["ok"] == 4 and summary["failed"] == 0
    lt = long_term_fatigue(sweep, ref, float(sweep.base.fatigue.dff))
    assert summary["long_term_fatigue"]["damage_rate_per_year"] == lt["damage_rate_per_year"]
    table = pq.read_table(out / "results.parquet").to_pylist()
    assert [r["case"] for r in table] == [0, 1, 2, 3]
    for row, case, r in zip(table, sweep.cases, ref):
        assert (row["current.speed"], row["current.direction"]) == (case.speed, case.direction)
        assert row["probability"] == case.probability
        assert row["max_rms_a_over_d_crossflow"] == r["max_rms_a_over_d"]["crossflow"]
        assert row["damage_rate_per_year"] == r["fatigue"]["damage_rate_per_year"]
    csv_lines = (out / "results.csv").read_text().splitlines()
    assert len(csv_lines) == 5 and csv_lines[0].split(",")[:4] == ["case", "name", "key",
                                                                   "status"]


def test_an_interrupted_sweep_resumes_without_rerunning_finished_cases(scatter, tmp_path,
                                                                       cluster):
    _, sweep, ref = scatter

    def interrupt(result, client):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(sweep, tmp_path, scheduler=cluster, progress=False, on_result=interrupt)
    first = read_journal(tmp_path / JOURNAL_NAME)
    assert len(first) == 1
    run = run_sweep(sweep, tmp_path, scheduler=cluster, progress=False, resume=True)
    assert (run.ran, run.reused) == (3, 1)
    _same(run.results, ref)
    lines = (tmp_path / JOURNAL_NAME).read_text().splitlines()
    assert sorted(json.loads(x)["key"] for x in lines) == sorted(r["key"] for r in ref)
    again = run_sweep(sweep, tmp_path, scheduler=cluster, progress=False, resume=True)
    assert (again.ran, again.reused, again.workers) == (0, 4, 0)   # no cluster started
    _same(again.results, ref)


def test_failing_cases_are_reported_in_their_rows_and_the_others_go_on(tmp_path, cluster):
    """A value the config refuses, a flow beyond divergence, and two good cases (one with a
    current profile) recorded: their fatigue from the MCAP (``riser fatigue``'s path) equals
    the row's."""
    data = {"base": BASE, "duration": 4.0, "transient": 1.0, "set": SMALL, "cases": [
        {"name": "uniform", "set": {"current.speed": 0.5}},
        {"name": "sheared", "profile": [[0.0, 0.1, 0.0], [13.12, 0.6, 0.0]]},
        {"name": "slack", "set": {"riser.top_tension": -5.0}},
        {"name": "diverging", "set": {"flow.rate": 0.05}}]}
    sweep = load_sweep(_file(tmp_path, data))
    summary = sweep_and_report(sweep, tmp_path / "out", scheduler=cluster, record=True,
                               progress=False)
    assert (summary["ok"], summary["failed"]) == (2, 2)
    rows = pq.read_table(tmp_path / "out" / "results.parquet").to_pylist()
    assert [r["status"] for r in rows] == ["ok", "ok", "failed", "failed"]
    assert rows[2]["error"].startswith("ConfigError: riser.top_tension")
    assert "Divergence" in rows[3]["error"], rows[3]["error"]
    assert rows[1]["speed_ms"] == pytest.approx(0.6, rel=1e-15)
    for row in rows[:2]:
        ds = load_dataset(row["recording"], progress=False)
        fat = fatigue_of(ds)
        spot = fat.worst_spot
        np.testing.assert_allclose(fat.rate_per_year[np.arange(spot.size), spot],
                                   row["damage_rate_per_year"], rtol=1e-12, atol=0)
    for name in ("mode_selection.png", "rms_a_over_d.png", "fatigue_life.png"):
        assert (tmp_path / "out" / name).stat().st_size > 10_000
    assert summary["long_term_fatigue"] is None   # the list gives no probabilities
    assert not math.isnan(summary["wall_s"])


def test_a_killed_worker_loses_nothing_and_counts_nothing_twice(tmp_path, cluster):
    """SIGKILL a worker that is running a case after the first result: the scheduler reruns
    its cases elsewhere (the nanny restarts it); every case ends once, with the in-process
    numbers. Last in the file: it kills a worker of the shared cluster."""
    data = {**SCATTER, "duration": 12.0, "scatter": None,
            "product": {"current.speed": [0.3, 0.4, 0.5, 0.6]}}
    del data["scatter"]
    sweep = sweep_from_dict(data)
    killed: list[str] = []
    dead: list[int] = []

    def kill(result, client):
        if killed:
            return
        busy = {w: ks for w, ks in client.processing().items() if ks}
        worker, keys = next(iter(busy.items()))
        pid = client.run(os.getpid, workers=[worker])[worker]
        os.kill(pid, signal.SIGKILL)
        killed.extend(keys)
        dead.append(pid)

    run = run_sweep(sweep, tmp_path, scheduler=cluster, progress=False, on_result=kill)
    assert killed and all(k.startswith("riser-case-") for k in killed)
    by_key = {f"riser-case-{r['key']}": r for r in run.results}
    assert all(by_key[k]["worker"] != dead[0] for k in killed), "rerun on a live worker"
    _same(run.results, _bare(sweep))
    lines = (tmp_path / JOURNAL_NAME).read_text().splitlines()
    keys = [json.loads(x)["key"] for x in lines]
    assert sorted(keys) == sorted({r["key"] for r in run.results}) and len(keys) == 4

"""Reliability of sweeps: a dead worker does not poison a
sweep, a Dask cluster without workers ends the sweep with the finished cases kept, a
result file that is not a complete record does not count, huge grids are refused at once.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from validation.cli.main import main
from validation.sweep.batch import SweepAbortError, run_sweep
from validation.sweep.file import SweepError, loads_sweep
from validation.sweep.pool import iter_pool as _iter_pool

MODES_2X2 = """
[sweep]
analysis = "modes"
model = "amm"
basis = "modes"

[grid]
"operating.speed_rpm" = [1200.0, 1710.0]
"bearings[0].stiffness_y" = [5.0e7, 1.0e8]
"""


# ----------------------------------------------------------- worker functions (spawned)
def fake_case(task: dict) -> dict:
    """A stand-in for run_case in the spawned workers: ``kill`` exits its worker process
    (as the OOM killer or a segfault would) every time, ``kill_once`` only the first
    time (an innocent victim of an external kill), anything else succeeds."""
    what, marker = task["what"], Path(task["marker"])
    if what == "kill" or (what == "kill_once" and not marker.exists()):
        marker.write_text("died once\n")
        time.sleep(0.2)  # let the other worker take its case
        os._exit(9)
    time.sleep(0.3)
    return {"status": "ok", "wall_time_s": 0.3, "result": {"pid": os.getpid()}}


def test_dead_worker_fails_only_its_own_case_and_the_pool_goes_on(tmp_path):
    # reproduction: every pending case was recorded failed (BrokenProcessPool)
    kinds = ["kill_once", "kill", "ok", "ok"]
    todo = [(SimpleNamespace(hash=f"c{i}"),
             {"what": k, "marker": str(tmp_path / f"marker{i}")}) for i, k in enumerate(kinds)]
    stats = {}
    got = dict((case.hash, out) for case, out in _iter_pool(todo, 2, fn=fake_case,
                                                            stats=stats))
    assert set(got) == {f"c{i}" for i in range(4)}  # every case accounted for, once
    assert got["c1"]["status"] == "failed"
    assert "died while running this case alone" in got["c1"]["error"]["message"]
    assert all(got[h]["status"] == "ok" for h in ("c0", "c2", "c3")), got
    assert stats["restarts"] >= 1 and stats["not_run"] == 0


def test_pool_that_keeps_breaking_leaves_the_rest_not_run(tmp_path):
    todo = [(SimpleNamespace(hash=f"c{i}"), {"what": "kill", "marker": str(tmp_path / "m")})
            for i in range(4)]
    stats = {}
    got = list(_iter_pool(todo, 2, fn=fake_case, max_restarts=0, stats=stats))
    # no restart allowed: the cases are left without a result (a rerun computes them),
    # none is recorded as failed
    assert got == [] and stats == {"restarts": 1, "not_run": 4}


# ------------------------------------------------------------------------------ Dask
def test_dask_without_workers_aborts_and_keeps_finished_cases(tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = loads_sweep(MODES_2X2)
    out = tmp_path / "out"
    first = run_sweep(spec, out, workers=1)
    assert first.n_done == 4
    files = sorted((out / "cases").glob("*.json"))
    for p in files[:2]:  # two cases not finished yet
        p.unlink()
    kept = {p.name: p.read_bytes() for p in files[2:]}
    with distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=None) as lc:
        t0 = time.perf_counter()
        with pytest.raises(SweepAbortError, match=r"no Dask worker for 1 s; 2 case\(s\) not run"):
            run_sweep(spec, out, scheduler=lc.scheduler_address, dask_timeout_s=1.0)
        assert time.perf_counter() - t0 < 30  # was: waited forever
    now = {p.name: p.read_bytes() for p in (out / "cases").glob("*.json")}
    assert now == kept
    assert len((out / "summary.csv").read_text().splitlines()) == 1 + 2


def test_dask_workers_gone_mid_sweep_abort_and_keep_finished_cases(tmp_path):
    # reproduction: the sweep waited forever once its only worker had gone
    distributed = pytest.importorskip("distributed")
    import threading

    speeds = ", ".join(f"{1200.0 + 100 * i}" for i in range(6))
    spec = loads_sweep(f"""
[sweep]
analysis = "floquet"
basis = "modes"
harmonics = 2
[grid]
"operating.speed_rpm" = [{speeds}]
""")
    out = tmp_path / "out"
    with distributed.LocalCluster(n_workers=1, processes=False, threads_per_worker=1,
                                  dashboard_address=None) as lc:
        got = {}

        def sweep():
            try:
                got["result"] = run_sweep(spec, out, scheduler=lc.scheduler_address,
                                          dask_timeout_s=1.0)
            except SweepAbortError as exc:
                got["error"] = exc

        th = threading.Thread(target=sweep)
        th.start()
        t0 = time.perf_counter()
        while not (out / "cases").is_dir() or not list((out / "cases").glob("*.json")):
            assert time.perf_counter() - t0 < 120 and th.is_alive()
            time.sleep(0.02)
        lc.scale(0)  # the only worker goes (about 1 s a case: most still pending)
        th.join(60)
        assert not th.is_alive()
    assert "error" in got, got
    n_files = len(list((out / "cases").glob("*.json")))
    assert 1 <= n_files < 6
    assert f"{6 - n_files} case(s) not run" in str(got["error"])
    for p in (out / "cases").glob("*.json"):
        assert json.loads(p.read_text())["status"] == "ok"


# -------------------------------------------------------------------- result files
def test_case_file_without_a_result_does_not_count_as_finished(tmp_path):
    spec = loads_sweep(MODES_2X2)
    out = tmp_path / "out"
    run_sweep(spec, out, workers=1)
    files = sorted((out / "cases").glob("*.json"))
    good = json.loads(files[1].read_text())
    files[0].write_text('{"status": "ok"}')  # reproduction: counted as finished
    other = dict(good, hash="0" * 16)
    files[1].write_text(json.dumps(other))  # another case's record
    files[2].write_text(json.dumps(dict(good, status="failed")))  # failed without error
    r = run_sweep(spec, out, workers=1)
    assert (r.n_done, r.n_skipped, r.n_failed) == (3, 1, 0)
    for p in files[:3]:
        rec = json.loads(p.read_text())
        assert rec["status"] == "ok" and rec["hash"] == p.stem and rec["result"]["n_dof"] > 0


def test_case_warnings_are_kept_in_its_file(tmp_path):
    spec = loads_sweep(MODES_2X2.replace('"bearings[0].stiffness_y" = [5.0e7, 1.0e8]',
                                         '"meshes[0].backlash" = [1.0e-4, 1.0e-3]'))
    r = run_sweep(spec, tmp_path / "out", workers=1)
    recs = {c.grid["meshes[0].backlash"]: json.loads(c.path.read_text()) for c in r.cases}
    assert "warnings" not in recs[1e-4]
    assert any("meshes[0].backlash = 0.001: far above" in w for w in recs[1e-3]["warnings"])


# ----------------------------------------------------------------------- huge grids
def test_million_case_grid_refused_at_once(tmp_path, capsys):
    values = ", ".join(f"{1000.0 + i}" for i in range(100))
    text = f"""
[sweep]
analysis = "modes"
[grid]
"operating.speed_rpm" = [{values}]
"bearings[0].stiffness_y" = [{", ".join(f"{1e8 + i * 1e5}" for i in range(100))}]
"bearings[1].stiffness_y" = [{", ".join(f"{1e8 + i * 1e5}" for i in range(100))}]
"""
    f = tmp_path / "big.toml"
    f.write_text(text)
    out = tmp_path / "out"
    t0 = time.perf_counter()
    assert main(["sweep", str(f), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert time.perf_counter() - t0 < 20
    assert err == ("gearbox-floquet: error: grid: 1000000 cases (100 x 100 x 100): expected "
                   "at most 10000 (--max-cases 1000000 runs them)")
    assert not out.exists()
    with pytest.raises(SweepError, match="expected at most 3"):
        run_sweep(loads_sweep(MODES_2X2), tmp_path / "o2", max_cases=3)

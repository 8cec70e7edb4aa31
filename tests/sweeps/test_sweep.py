"""Sweeps (SPEC §11) on a real Dask cluster on 127.0.0.1: same rows as in-process plans, a
worker killed mid-sweep, an interrupted sweep resumed, bad sweep files."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed", reason="needs the 'sweep' extra")
pytest.importorskip("pyarrow", reason="needs the 'sweep' extra")

import ballast  # noqa: E402
from ballast.cli import main  # noqa: E402
from ballast.sweeps import read_sweep  # noqa: E402
from ballast.sweeps.run import RESULTS, plan_batch, read_results, run_sweep  # noqa: E402
from ballast.sweeps.spec import combination_key  # noqa: E402

BIN = Path(sys.executable).parent
VALUES = ("feasible", "min_degree_free", "min_degree", "residual", "iterations", "reason")


def _scenario(tmp_path: Path) -> Path:
    """The paper's robot on a short, coarse horizon (a sweep's plans in tens of ms)."""
    text = resources.files("ballast.scenario").joinpath("builtin", "paper.toml").read_text()
    text = text.replace("dt = 0.001 ", "dt = 0.004 ").replace("rest = 1.0 ", "rest = 0.5 ")
    text = text.replace("max_jerk = 8.0 ", "max_jerk = 20.0 ")
    path = tmp_path / "short.toml"
    path.write_text(text)
    return path


def _sweep_file(tmp_path: Path, payloads=(0.0, 40.0, 80.0), decels="{ start = 1.0, stop = 7.0, "
                "num = 4 }", extra: str = "") -> Path:
    _scenario(tmp_path)
    path = tmp_path / "grid.toml"
    path.write_text(f'scenario = "short.toml"\n[vary]\n"payload.mass" = {[float(p) for p in payloads]}\n'
                    f'"motion.max_decel" = {decels}\n{extra}')
    return path


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture()
def cluster():
    """A real scheduler and two workers (no nanny: the pid is the worker's) on 127.0.0.1."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    procs = [subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port",
                               str(port), "--no-dashboard",
                               "--dashboard-address", "127.0.0.1:0"], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    for _ in range(2):
        procs.append(subprocess.Popen([str(BIN / "dask"), "worker", address, "--nthreads", "1",
                                       "--no-nanny", "--no-dashboard", "--host", "127.0.0.1"],
                                      env=env, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL))
    from distributed import Client

    client = Client(address, timeout="30s")
    client.wait_for_workers(2, timeout=60)
    try:
        yield client, procs[1:]
    finally:
        try:
            client.close(timeout=10)
        finally:
            for p in procs:
                p.kill()
                p.wait(timeout=60)


def _in_process(spec) -> dict:
    rows = plan_batch(spec.base, spec.base_source, spec.base_dir, spec.fields,
                      spec.combinations())
    return {r["key"]: r for r in rows}


def test_a_sweep_on_a_real_cluster_gives_the_in_process_rows(tmp_path, cluster):
    client, _ = cluster
    spec = read_sweep(_sweep_file(tmp_path))
    table = ballast.sweep(spec, client=client)
    assert len(table) == spec.size == 12
    assert list(table["key"]) == [combination_key(c) for c in spec.combinations()]
    expected = _in_process(spec)
    for _, row in table.iterrows():
        for name in VALUES:
            got, want = row[name], expected[row["key"]][name]
            assert got == want or (np.isnan(got) and np.isnan(want)), (row["key"], name)
    assert table["feasible"].any() and not table["feasible"].all()  # the grid crosses the edge


def test_a_worker_killed_mid_sweep_loses_and_duplicates_no_combination(tmp_path, cluster):
    client, workers = cluster
    spec = read_sweep(_sweep_file(tmp_path, payloads=tuple(np.linspace(0, 80, 10)),
                                  decels="{ start = 1.0, stop = 7.0, num = 8 }"))
    out = tmp_path / "out"
    done = {}
    thread = threading.Thread(target=lambda: done.update(run_sweep(
        spec, out, client=client, progress=False, batch=1)))
    thread.start()
    deadline = time.time() + 60
    while time.time() < deadline and len(list((out / RESULTS).glob("part-*"))) < 3:
        time.sleep(0.05)
    workers[0].send_signal(signal.SIGKILL)  # by its pid
    written_when_killed = len(list((out / RESULTS).glob("part-*")))
    thread.join(timeout=300)
    assert written_when_killed < spec.size  # it died mid-sweep
    assert done["planned"] == spec.size == 80
    import pandas as pd

    raw = pd.concat([pd.read_parquet(p) for p in (out / RESULTS).glob("part-*.parquet")])
    assert len(raw) == spec.size and raw["key"].is_unique
    assert set(raw["key"]) == {combination_key(c) for c in spec.combinations()}


def test_an_interrupted_sweep_resumes_and_plans_only_what_is_missing(tmp_path):
    path = _sweep_file(tmp_path, payloads=tuple(np.linspace(0, 80, 12)),
                       decels="{ start = 1.0, stop = 7.0, num = 20 }")
    total = 240
    out = tmp_path / "out"
    cmd = [str(BIN / "ballast"), "sweep", str(path), "--out", str(out), "--workers", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and not list((out / RESULTS).glob("part-*")):
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=120)
    partial = read_results(out)
    assert partial is not None and 0 < len(partial) < total
    resumed = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert f"planned {total - len(partial)} now ({len(partial)} already there)" in resumed.stdout
    final = read_results(out).set_index("key").sort_index()
    spec = read_sweep(path)
    expected = _in_process(spec)
    assert len(final) == total
    for key, row in final.iterrows():
        for name in VALUES:
            got, want = row[name], expected[key][name]
            assert got == want or (np.isnan(got) and np.isnan(want)), (key, name)
    assert (out / "figures" / "envelope.png").is_file()


def test_a_changed_sweep_into_the_same_folder_needs_force(tmp_path):
    path = _sweep_file(tmp_path, payloads=(0.0,), decels="[1.0, 2.0]")
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1"]) == 0
    _sweep_file(tmp_path, payloads=(10.0,), decels="[1.0, 2.0]")
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1"]) == 2
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1", "--force"]) == 0
    assert set(read_results(out)["payload.mass"]) == {10.0}


@pytest.mark.parametrize(("vary", "words"), [
    ('"payload.mas" = [1.0]', "payload.mas"),
    ('"payload.mass" = []', "empty list"),
    ('"payload.mass" = { start = 0.0, stop = 1.0, num = 0 }', "num"),
    ('"payload.mass" = ["heavy"]', "payload.mass"),
    ('"payload.mass" = [-5.0]', "payload.mass"),
    ('"payload.mass" = { start = 0.0, stop = 1.0, num = 300 }\n'
     '"motion.max_decel" = { start = 1.0, stop = 2.0, num = 300 }\n'
     '"motion.max_speed" = { start = 1.0, stop = 2.0, num = 300 }', "--force"),
    ('"arm.joints[5].initial" = [1.0]', "arm.joints has 2 entries"),
    ('"arm.joints.initial" = [1.0]', "arm.joints[0].initial"),
    # a scheduler that cannot be reached is the file's error, before anything is written
    ('"payload.mass" = [1.0]\n[run]\nscheduler = "nonsense://127.0.0.1:1"', "bad.toml: run.scheduler"),
])
def test_bad_sweep_files_exit_2_and_write_nothing(tmp_path, capsys, vary, words):
    _scenario(tmp_path)
    path = tmp_path / "bad.toml"
    path.write_text(f'scenario = "short.toml"\n[vary]\n{vary}\n')
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err, err
    assert not out.exists()


def test_an_entry_of_a_list_of_tables_is_varied_by_its_index(tmp_path):
    """"arm.joints[1].initial" (the form error messages name it by) sweeps the pitch joint's
    initial angle: each row is the plan of the scenario file written with that angle."""
    scenario = _scenario(tmp_path)
    path = tmp_path / "pitch.toml"
    path.write_text('scenario = "short.toml"\n[vary]\n"arm.joints[1].initial" = [30.0, 45.0]\n'
                    "[run]\nworkers = 1\n")
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 0
    rows = read_results(out).set_index("arm.joints[1].initial")
    text = scenario.read_text()
    assert "initial = 45.0" in text  # the pitch joint's, the only joint with that initial
    for angle in (30.0, 45.0):
        alone = tmp_path / f"alone{angle:g}.toml"
        alone.write_text(text.replace("initial = 45.0", f"initial = {angle}"))
        want = ballast.plan(ballast.load_scenario(alone))
        assert rows.loc[angle, "min_degree_free"] == pytest.approx(want.summary()["min_degree_free"],
                                                                   abs=1e-12)
    assert rows.loc[30.0, "min_degree_free"] != rows.loc[45.0, "min_degree_free"]


def test_the_builtin_sweep_is_listed_and_its_grid_is_the_papers(capsys):
    assert main(["sweep"]) == 0
    assert "paper-envelope" in capsys.readouterr().out
    spec = read_sweep("paper-envelope")
    assert spec.fields[:2] == ("payload.mass", "motion.max_decel")
    assert spec.size == 420
    assert tomllib.loads(resources.files("ballast.sweeps").joinpath(
        "builtin", "paper-envelope.toml").read_text())["scenario"] == "paper"


def test_a_sweep_runs_beside_another_dask_cluster_on_this_machine(tmp_path, capfd):
    """Dask's scheduler serves HTTP (health, metrics) on 8787 unless told otherwise; a second
    cluster on the machine (another sweep, a user's Dask) moved it with a warning and left a
    socket open (an error at teardown here). The local cluster takes a free port of its own."""
    taken = socket.socket()
    try:
        try:
            taken.bind(("127.0.0.1", 8787))
            taken.listen()
        except OSError:
            pass  # already taken by something else: the same situation
        path = _sweep_file(tmp_path, payloads=(0.0,), decels="[1.0, 2.0]")
        assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1"]) == 0
    finally:
        taken.close()
    assert len(read_results(tmp_path / "out")) == 2
    assert "8787" not in capfd.readouterr().err

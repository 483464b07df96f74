"""Fleets of plans across executors (#21), on 50 generated mixed tasks (nr, si-poe, csa; some
infeasible on purpose): `poe tasks generate` and `poe_py.batch.generate_tasks` write the same
tasks; `poe batch`, `plan_many(executor="local")` and `plan_many(executor="ray")` on a local
2-CPU Ray cluster give the same per-task statuses, messages and bit-identical joint trajectories,
and the same output directory; failures are recorded with their messages; a Ray batch killed
midway resumes and ends with the same summary (timings excluded).

Needs the wheel, ray, pyarrow and the poe binary ($POE_BIN); test.sh runs it in the wheel's venv:

    POE_BIN=target/debug/poe .venv/bin/python -m pytest tests/ray
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

ray = pytest.importorskip("ray")
import poe_py.batch as batch  # noqa: E402

GEN = dict(count=50, seed=21, obstacles=1, methods=["nr", "si-poe", "csa"], infeasible=0.15)
CLI_GEN = ["--count", "50", "--seed", "21", "--obstacles", "1", "--method", "nr,si-poe,csa", "--infeasible", "0.15"]


def poe_bin():
    p = os.environ.get("POE_BIN")
    assert p and Path(p).is_file(), "set POE_BIN to the poe binary"
    return p


@pytest.fixture(scope="module")
def cluster():
    ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR")
    yield
    ray.shutdown()


@pytest.fixture(scope="module")
def tasks(tmp_path_factory):
    d = tmp_path_factory.mktemp("tasks")
    subprocess.run([poe_bin(), "tasks", "generate", *CLI_GEN, "-o", str(d / "tasks.jsonl")], check=True)
    return d / "tasks.jsonl"


def test_both_faces_generate_the_same_tasks(tasks):
    from_wheel = [json.dumps(t, separators=(",", ":")) for t in batch.generate_tasks(**GEN)]
    from_cli = tasks.read_text().splitlines()
    assert [json.loads(a) for a in from_wheel] == [json.loads(b) for b in from_cli]


def test_both_faces_generate_the_same_urdf_tasks(tmp_path):
    urdf = Path(__file__).resolve().parents[2] / "assets" / "sawyer.urdf"
    out = tmp_path / "u.jsonl"
    args = ["tasks", "generate", "--count", "4", "--seed", "2", "--urdf", str(urdf), "--tip", "right_l6", "-o", str(out)]
    subprocess.run([poe_bin(), *args], check=True)
    from_cli = [json.loads(line) for line in out.read_text().splitlines()]
    assert from_cli == batch.generate_tasks(4, seed=2, urdf=urdf, tip="right_l6")
    assert from_cli[0]["robot"] == {"urdf": str(urdf.resolve()), "tip": "right_l6"}


def same(a, b):
    assert [r["id"] for r in a] == [r["id"] for r in b]
    for x, y in zip(a, b):
        assert (x["status"], x["message"]) == (y["status"], y["message"]), x["id"]
        assert (x["trajectory"] is None) == (y["trajectory"] is None), x["id"]
        if x["trajectory"] is not None:
            for f in ("t", "q", "qd", "qdd", "tau"):
                assert np.array_equal(x["trajectory"][f], y["trajectory"][f]), (x["id"], f)


def test_executors_give_identical_results(cluster, tasks, tmp_path):
    local = batch.plan_many(tasks)
    on_ray = batch.plan_many(tasks, executor="ray", chunk_size=8)
    same(local, on_ray)
    s = local.summary
    assert s == on_ray.summary and s["tasks"] == 50
    assert s["infeasible"] >= 3 and s["ok"] >= 30 and s["error"] == 0, s
    for r in local:
        if r["status"] != "ok":
            assert r["message"] and r["trajectory"] is None and r["metrics"] == {}
        else:
            assert r["metrics"]["max_position_error_m"] < 1e-3
    # The CLI's directory: the same records and trajectories as Ray's directory, byte for byte.
    cli = subprocess.run([poe_bin(), "batch", str(tasks), "-o", str(tmp_path / "cli"), "--json"], capture_output=True, text=True)
    assert cli.returncode == 1 and f"{local.failed} of 50 tasks failed" in cli.stderr, cli.stderr
    batch.plan_many(tasks, executor="ray", outdir=tmp_path / "ray", chunk_size=8)
    table = lambda d: (tmp_path / d / "trajectories.parquet").read_bytes()  # noqa: E731
    assert table("cli") == table("ray")
    rows = pq.read_table(tmp_path / "cli" / "summary.parquet").to_pylist()
    assert [(r["id"], r["status"], r["message"]) for r in rows] == [(r["id"], r["status"], r["message"]) for r in local]
    # And the CLI's trajectories are the wheel's arrays.
    t = pq.read_table(tmp_path / "cli" / "trajectories.parquet").to_pydict()
    first = next(r for r in local if r["status"] == "ok")
    k = [i for i, tid in enumerate(t["task_id"]) if tid == first["id"]]
    assert np.array_equal(np.array([t["q"][i] for i in k]), first["trajectory"]["q"])


# The killed run is a local one on one thread (a killed Ray driver could leave its cluster's
# processes behind); the run that resumes it is Ray's.
KILL_SCRIPT = """
import sys, poe_py.batch as batch
batch.plan_many(sys.argv[1], outdir=sys.argv[2], jobs=1)
"""


def summary_without_times(d):
    t = pq.read_table(d / "summary.parquet")
    keep = [c for c in t.column_names if not c.endswith("time_s")]  # compute_time_s, fit_time_s, …
    return t.select(keep).to_pylist()


def test_a_killed_batch_resumed_on_ray_ends_with_the_same_summary(cluster, tasks, tmp_path):
    full, part = tmp_path / "full", tmp_path / "part"
    batch.plan_many(tasks, outdir=full)
    child = subprocess.Popen([sys.executable, "-c", KILL_SCRIPT, str(tasks), str(part)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    t0 = time.time()
    while time.time() - t0 < 120 and child.poll() is None:
        if len(list((part / "tasks").glob("task-*.json"))) >= 10:
            break
        time.sleep(0.05)
    if child.poll() is None:
        os.killpg(child.pid, signal.SIGKILL)
    child.wait()
    assert not (part / "summary.parquet").exists() or child.returncode == 0
    resumed = batch.plan_many(tasks, executor="ray", outdir=part, chunk_size=8)
    assert resumed.summary["resumed"] >= 10
    assert summary_without_times(part) == summary_without_times(full)
    assert (part / "trajectories.parquet").read_bytes() == (full / "trajectories.parquet").read_bytes()

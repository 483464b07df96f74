"""poe_py.batch without Ray (#21): generate_tasks is reproducible, plan_many plans task dicts,
JSON lines and files, records failures (infeasible, timeout, bad tasks) as results, writes and
resumes an output directory, and refuses bad arguments with typed errors. The executors' parity
(local, Ray, `poe batch`) is tests/ray/test_batch_executors.py."""

import json

import numpy as np
import pytest

import poe_py
import poe_py.batch as batch


def test_generate_tasks_is_reproducible_and_valid():
    a = batch.generate_tasks(6, seed=3, obstacles=1, methods=["nr", "csa"], infeasible=0.3)
    assert a == batch.generate_tasks(6, seed=3, obstacles=1, methods=["nr", "csa"], infeasible=0.3)
    assert a != batch.generate_tasks(6, seed=4, obstacles=1, methods=["nr", "csa"], infeasible=0.3)
    assert [t["method"] for t in a] == ["nr", "csa"] * 3
    assert all("bezier" in t["path"] for t in a if t["method"] == "csa")
    with pytest.raises(poe_py.InvalidInputError, match="rrt"):
        batch.generate_tasks(2, methods=["rrt"])


def test_plan_many_records_every_outcome(tmp_path):
    tasks = batch.generate_tasks(8, seed=5, obstacles=1, methods=["nr", "si-poe"], infeasible=0.25)
    tasks.append({"id": "bad", "method": "nr", "path": {"duration": 1.0, "dt": 0.1, "line": {"to": [0.5, 0.0]}}})
    r = batch.plan_many(tasks, jobs=2)
    assert isinstance(r, batch.Results) and len(r) == 9
    assert [x["id"] for x in r] == [t["id"] for t in tasks]
    bad = r[-1]
    assert bad["status"] == "error" and "line.to: expected 3 numbers, got 2" in bad["message"]
    assert r.summary["error"] == 1 and r.summary["infeasible"] >= 1 and r.failed == r.summary["infeasible"] + 1
    for x in r:
        if x["status"] == "ok":
            tr = x["trajectory"]
            n = len(tr["joint_names"])
            assert tr["q"].shape == (len(tr["t"]), n) == tr["tau"].shape
            assert x["metrics"]["within_limits"] in (True, False)
        else:
            assert x["trajectory"] is None and x["message"]
    # The same tasks as JSON lines in a file: the same trajectories.
    f = tmp_path / "tasks.jsonl"
    f.write_text("".join(json.dumps(t) + "\n" for t in tasks))
    again = batch.plan_many(f, jobs=1)
    for x, y in zip(r, again):
        assert x["status"] == y["status"]
        if x["trajectory"] is not None:
            assert np.array_equal(x["trajectory"]["q"], y["trajectory"]["q"])


def test_timeouts_and_resuming(tmp_path):
    tasks = batch.generate_tasks(3, seed=8, methods=["si-poe"])
    timed = batch.plan_many(tasks, task_timeout=1e-9)
    assert {x["status"] for x in timed} == {"timeout"}
    assert "time limit" in timed[0]["message"]
    out = tmp_path / "out"
    first = batch.plan_many(tasks, outdir=out)
    assert (out / "summary.parquet").is_file() and (out / "trajectories.parquet").is_file()
    assert len(list((out / "plans").glob("*.mcap"))) == first.summary["ok"]
    second = batch.plan_many(tasks, outdir=out)
    assert second.summary["resumed"] == 3 and all(x["resumed"] and x["trajectory"] is None for x in second)
    # A different time limit is a different task: planned again.
    third = batch.plan_many(tasks, outdir=out, task_timeout=60.0)
    assert third.summary["resumed"] == 0


def test_bad_arguments_are_typed_errors(tmp_path):
    t = batch.generate_tasks(1)
    with pytest.raises(poe_py.InvalidInputError, match="executor"):
        batch.plan_many(t, executor="dask")
    with pytest.raises(poe_py.InvalidInputError, match="task_timeout"):
        batch.plan_many(t, task_timeout=-1.0)
    with pytest.raises(poe_py.InvalidInputError, match="chunk_size"):
        batch.plan_many(t, chunk_size=0)
    with pytest.raises(poe_py.InvalidInputError, match="line 1: unknown field `pth`"):
        batch.plan_many([{"id": "a", "pth": "x.toml"}])
    with pytest.raises(poe_py.InvalidInputError, match="missing.jsonl"):
        batch.plan_many(tmp_path / "missing.jsonl")

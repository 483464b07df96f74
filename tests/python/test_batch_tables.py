"""Reads the tables `poe batch` writes (crates/poe-io/src/batch/parquet.rs) with pyarrow, as a
user who trains on motion data would, and checks them against the task records, the per-task
MCAP plan files (read with the `mcap` package) and an independent numpy PoE FK of the Sawyer:

- summary.parquet: one row per task in task-file order, the documented fixed columns and types,
  statuses and messages equal to tasks/<id>.json, metrics columns for the ok rows;
- trajectories.parquet: one row group per ok task, in order; q has 7 entries; t starts at 0 and
  increases; tool_x..z is FK(q) (numpy, Eq. 1.13-1.15) and tool_q* its rotation; q equals the
  MCAP file's /joint_states positions.

    pip install pyarrow mcap numpy pytest
    POE_BIN=target/debug/poe python3 -m pytest tests/python/test_batch_tables.py
"""

import json
import subprocess

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from test_mcap_read import fk, poe_binary


@pytest.fixture(scope="module")
def outdir(tmp_path_factory):
    d = tmp_path_factory.mktemp("batch")
    poe = str(poe_binary())
    gen = [poe, "tasks", "generate", "--count", "9", "--seed", "12", "--obstacles", "1",
           "--method", "nr,si-poe,csa", "--infeasible", "0.2", "-o", str(d / "tasks.jsonl")]
    subprocess.run(gen, check=True, capture_output=True)
    run = subprocess.run([poe, "batch", str(d / "tasks.jsonl"), "-o", str(d / "out"), "--json"],
                         capture_output=True, text=True)
    assert run.returncode in (0, 1), run.stderr
    summary = json.loads(run.stdout)
    ids = [json.loads(line)["id"] for line in (d / "tasks.jsonl").read_text().splitlines()]
    return d / "out", ids, summary


def records(out, ids):
    return [json.loads((out / "tasks" / f"{i}.json").read_text()) for i in ids]


def test_summary_has_one_typed_row_per_task(outdir):
    out, ids, summary = outdir
    t = pq.read_table(out / "summary.parquet")
    assert t.num_rows == len(ids) == summary["tasks"]
    assert t.schema.metadata[b"poe.schema"] == b"summary/1"
    want = {"id": pa.string(), "method": pa.string(), "robot": pa.string(), "status": pa.string(),
            "message": pa.string(), "compute_time_s": pa.float64()}
    for name, typ in want.items():
        assert t.schema.field(name).type == typ, name
    assert not t.schema.field("id").nullable and t.schema.field("message").nullable
    rows = t.to_pylist()
    assert [r["id"] for r in rows] == ids
    for r, rec in zip(rows, records(out, ids)):
        assert (r["status"], r["message"], r["method"]) == (rec["status"], rec["message"], rec["method"])
        if r["status"] == "ok":
            assert r["max_position_error_m"] == rec["metrics"]["max_position_error_m"]
            assert len(r["peak_torque"]) == 7
        else:
            assert r["message"] and r["max_position_error_m"] is None
    statuses = [r["status"] for r in rows]
    assert statuses.count("ok") == summary["ok"] and statuses.count("infeasible") == summary["infeasible"]
    assert summary["infeasible"] >= 1, "the generated set has infeasible tasks"


def test_trajectories_are_the_plans(outdir):
    out, ids, _ = outdir
    f = pq.ParquetFile(out / "trajectories.parquet")
    t = f.read()
    ok = [rec["id"] for rec in records(out, ids) if rec["status"] == "ok"]
    assert f.num_row_groups == len(ok) >= 3
    assert t.schema.field("q").type == pa.list_(pa.field("element", pa.float64(), nullable=False))
    for g, task_id in enumerate(ok):
        part = f.read_row_group(g).to_pydict()
        assert set(part["task_id"]) == {task_id}
        assert part["sample"] == list(range(len(part["t"])))
        ts = np.array(part["t"])
        assert ts[0] == 0.0 and np.all(np.diff(ts) > 0)
        q = np.array(part["q"])
        assert q.shape[1] == 7 and np.array(part["tau"]).shape == q.shape
        for k in range(0, len(ts), 7):
            T = fk(q[k])
            assert np.allclose(T[:3, 3], [part["tool_x"][k], part["tool_y"][k], part["tool_z"][k]], atol=1e-9)
            w, x, y, z = (part[c][k] for c in ("tool_qw", "tool_qx", "tool_qy", "tool_qz"))
            R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                          [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                          [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
            assert np.allclose(R, T[:3, :3], atol=1e-9)
        # The same joint positions as the task's plan file.
        with open(out / "plans" / f"{task_id}.mcap", "rb") as fh:
            reader = make_reader(fh, decoder_factories=[DecoderFactory()])
            states = [d for _, _, _, d in reader.iter_decoded_messages(topics=["/joint_states"])]
        assert len(states) == len(ts)
        for k in (0, len(ts) - 1):
            assert np.array_equal(np.array(states[k].position[:7]), q[k])


def test_the_dataset_loads_as_one_table(outdir):
    out, _, _ = outdir
    t = pq.read_table(out / "trajectories.parquet", columns=["task_id", "t", "q"])
    assert t.num_rows == sum(pq.ParquetFile(p).metadata.num_rows for p in (out / "tasks").glob("*.parquet"))

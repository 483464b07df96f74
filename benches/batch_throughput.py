#!/usr/bin/env python3
"""Throughput of fleets of plans (#21): N generated SI-PoE tasks through `poe batch` on 1 and 2
threads, through `plan_many(executor="local")`, and through `plan_many(executor="ray")` on a
local Ray cluster of 2 CPUs, each into a fresh output directory (plan files, records, tables:
the whole job), in one run, interleaved by repetition.

Usage (a venv with poe_py built in release mode, ray and pyarrow; a release poe binary):

    cargo build --release -p poe-cli
    python benches/batch_throughput.py [--count 1000] [--repeat 2] [--chunk-size 50] [--poe target/release/poe]

Prints the machine, then per executor `throughput <name> <plans/s> <wall s>` (best of
--repeat), and the derived figures:

    scaling poe_batch 1->2 threads <ratio>            (#21 target: >= 1.8)
    ray_overhead <fraction of the local 2-thread throughput lost> <ms per task>   (target <= 10 %)

Every run must give the same trajectories table (checked: the bytes of trajectories.parquet).
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import poe_py
import poe_py.batch as batch

REPO = Path(__file__).resolve().parents[1]


def cpu_model() -> str:
    model = platform.processor() or "unknown CPU"
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        fields = dict(line.split(":", 1) for line in out.splitlines() if ":" in line)
        model = fields.get("Model name", model).strip()
        fam, mdl = fields.get("CPU family", "").strip(), fields.get("Model", "").strip()
        if fam:
            model += f" (family {fam}, model {mdl})"
    except OSError:
        pass
    return model


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--count", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--chunk-size", type=int, default=50)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--poe", default=str(REPO / "target" / "release" / "poe"))
    args = ap.parse_args()
    import ray  # the optional extra

    work = Path(tempfile.mkdtemp(prefix="poe-batch-bench-"))
    tasks = work / "tasks.jsonl"
    gen = [args.poe, "tasks", "generate", "--count", str(args.count), "--seed", str(args.seed), "--obstacles", "2",
           "--method", "si-poe", "-o", str(tasks)]
    subprocess.run(gen, check=True, capture_output=True)
    print(f"poe_py {poe_py.__version__}; {args.count} SI-PoE tasks (2 obstacles each, seed {args.seed}); "
          f"{os.cpu_count()} logical CPUs ({cpu_model()}); Python {platform.python_version()}; ray {ray.__version__}")

    def cli(jobs: int):
        def run(out: Path) -> None:
            r = subprocess.run([args.poe, "batch", str(tasks), "-o", str(out), "--jobs", str(jobs), "-q"],
                               capture_output=True, text=True)
            assert r.returncode in (0, 1), r.stderr
        return run

    ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR")
    # Warm the workers once (process start and import are one-off costs of a cluster).
    batch.plan_many(batch.generate_tasks(4, seed=1), executor="ray", chunk_size=2)
    runs = {
        "poe_batch_1": cli(1),
        "poe_batch_2": cli(2),
        "plan_many_local_2": lambda out: batch.plan_many(tasks, outdir=out, jobs=2),
        "plan_many_ray_2cpu": lambda out: batch.plan_many(tasks, executor="ray", outdir=out, chunk_size=args.chunk_size),
    }
    best = {name: float("inf") for name in runs}
    tables = {}
    for _ in range(args.repeat):
        for name, run in runs.items():
            out = work / name
            shutil.rmtree(out, ignore_errors=True)
            t0 = time.perf_counter()
            run(out)
            best[name] = min(best[name], time.perf_counter() - t0)
            tables[name] = (out / "trajectories.parquet").read_bytes()
    ray.shutdown()
    first = next(iter(tables.values()))
    assert all(t == first for t in tables.values()), "the executors wrote different trajectories"
    for name, s in best.items():
        print(f"throughput {name} {args.count / s:.1f} {s:.2f}")
    print(f"scaling poe_batch 1->2 threads {best['poe_batch_1'] / best['poe_batch_2']:.2f}")
    local, on_ray = best["plan_many_local_2"], best["plan_many_ray_2cpu"]
    print(f"ray_overhead {(on_ray - local) / on_ray:.3f} {(on_ray - local) / args.count * 1e3:.2f}")
    print("identical trajectories tables from every executor")
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()

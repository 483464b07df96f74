"""Fleets of plans: many tasks on all local cores, or on a Ray cluster (#21).

A task is one line of a task file (JSON Lines) — the format ``poe batch`` reads, documented in
the README ("Fleets of plans"): ``{"id", "path" (a path file or the path inline), "obstacles",
"method", "options", "seed", "robot", ...}``. :func:`generate_tasks` draws random ones (as
``poe tasks generate``), :func:`plan_many` plans them::

    import poe_py.batch as batch
    tasks = batch.generate_tasks(100, seed=1, obstacles=2, methods=["nr", "si-poe"])
    results = batch.plan_many(tasks)                             # Rust threads, GIL released
    results = batch.plan_many(tasks, executor="ray")             # Ray tasks (pip install "poe_py[ray]")
    results = batch.plan_many("tasks.jsonl", outdir="out/")      # the same directory as `poe batch`

Each result is a dict: ``id``, ``status`` ("ok", "infeasible", "timeout" or "error"),
``message`` (why, when not ok), ``method``, ``robot``, ``compute_time_s``, ``metrics`` (those
of ``poe plan --json``), ``resumed`` (done by an earlier run into ``outdir``) and
``trajectory`` (ok tasks planned in this call: ``joint_names``, ``t`` (N,), ``q``, ``qd``,
``qdd``, ``tau`` (N, n) arrays). The list has a ``summary`` attribute with the counts. A failed
task never raises: it is a result with its status and message.

The planning is the library's (the same as ``poe batch``), and deterministic: the same task
gives the same trajectory, bit for bit, whatever the executor or the number of workers. With
``executor="ray"`` the driver resolves the tasks (robots, files) and ships chunks of
``chunk_size`` tasks as Ray tasks, each carrying its robots serialized with their resolved
collision geometry (workers need poe_py installed, but no URDF or mesh file); results come back
as they finish and are written into ``outdir`` at once, so an interrupted run resumes.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Dict, Iterable, List, Optional, Tuple, Union

from . import _poe

__all__ = ["Results", "generate_tasks", "plan_many"]

TaskLike = Union[str, Dict[str, Any]]
PathLike = Union[str, "os.PathLike[str]"]
Result = Dict[str, Any]


class Results(List[Result]):
    """The per-task results of :func:`plan_many` (a list, in task order) and their ``summary``:
    counts of tasks, ok, infeasible, timeout, error and resumed."""

    summary: Dict[str, int]

    def __init__(self, items: Iterable[Result], summary: Dict[str, int]):
        super().__init__(items)
        self.summary = summary

    @property
    def failed(self) -> int:
        """Tasks that did not end ok."""
        s = self.summary
        return int(s["infeasible"] + s["timeout"] + s["error"])


def generate_tasks(
    count: int,
    seed: int = 0,
    obstacles: int = 0,
    methods: Iterable[str] = ("si-poe",),
    duration_range: Tuple[float, float] = (2.0, 4.0),
    dt: float = 0.05,
    infeasible: float = 0.0,
    margin: float = 0.02,
    urdf: Optional[PathLike] = None,
    base: Optional[str] = None,
    tip: Optional[str] = None,
    lock: Optional[Dict[str, float]] = None,
    srdf: Optional[PathLike] = None,
    package_paths: Optional[Iterable[PathLike]] = None,
) -> List[Dict[str, Any]]:
    """A random, reproducible task set, as ``poe tasks generate`` writes it (the same seed and
    options give the same tasks from both): a list of task dicts, ready for :func:`plan_many`
    or for a task file (one ``json.dumps`` per line). The robot is the built-in Sawyer, or a
    URDF's chain with ``base``, ``tip``, ``lock``, ``srdf`` and ``package_paths`` as
    ``poe tasks generate --urdf`` takes them."""
    lines = _poe.generate_task_lines(
        count, seed, obstacles, list(methods), (float(duration_range[0]), float(duration_range[1])), dt, infeasible, margin,
        None if urdf is None else os.fspath(urdf), base, tip, lock,
        None if srdf is None else os.fspath(srdf),
        None if package_paths is None else [os.fspath(p) for p in package_paths],
    )
    return [dict(json.loads(line)) for line in lines]


def _task_text(tasks: Union[PathLike, Iterable[TaskLike]], base_dir: Optional[PathLike]) -> Tuple[str, str, Path]:
    """(text, origin, base_dir) of a task file path or an iterable of task dicts / JSON lines."""
    if isinstance(tasks, os.PathLike) or (isinstance(tasks, str) and not tasks.lstrip().startswith("{")):
        path = Path(tasks)
        return _poe.read_task_file(path), str(path), Path(base_dir) if base_dir is not None else path.parent
    items: Iterable[TaskLike] = [tasks] if isinstance(tasks, str) else tasks
    lines: List[str] = []
    for t in items:
        lines.append(t if isinstance(t, str) else json.dumps(t))
    return "\n".join(lines) + "\n", "<tasks>", Path(base_dir) if base_dir is not None else Path.cwd()


def _ray_plan_chunk(chunk: str) -> List[Dict[str, Any]]:
    """The body of a Ray task: one chunk on one core (its num_cpus)."""
    from poe_py import _poe as native

    return native.plan_chunk_json(chunk, 1)


def plan_many(
    tasks: Union[PathLike, Iterable[TaskLike]],
    executor: str = "local",
    outdir: Optional[PathLike] = None,
    jobs: int = 0,
    task_timeout: Optional[float] = None,
    mcap: bool = True,
    chunk_size: int = 50,
    base_dir: Optional[PathLike] = None,
) -> Results:
    """Plans every task (module docs: tasks and results).

    Args:
        tasks: a task file (path), or task dicts (or their JSON lines).
        executor: "local" (Rust threads in this process, the GIL released) or "ray" (Ray tasks
            of ``chunk_size`` tasks each; calls ``ray.init()`` unless Ray is initialised).
        outdir: also write the output directory of ``poe batch`` (and resume into it); None:
            results only.
        jobs: local threads (0: one per core); with "ray", Ray decides (one CPU per task).
        task_timeout: stop a task after this many seconds (status "timeout").
        mcap: write each ok task's MCAP plan file into ``outdir/plans``.
        chunk_size: tasks per Ray task.
        base_dir: where relative file names in the tasks resolve (default: the task file's
            directory, or the current one for task dicts).

    Raises:
        InvalidInputError: a task file that is not one (the message names the line).
        ImportError: executor "ray" without the ``ray`` package.
    """
    text, origin, base = _task_text(tasks, base_dir)
    if executor not in ("local", "ray"):
        raise _poe.InvalidInputError(f"executor: expected 'local' or 'ray', got {executor!r}")
    if chunk_size < 1:
        raise _poe.InvalidInputError(f"chunk_size: must be at least 1, got {chunk_size}")
    out = None if outdir is None else os.fspath(outdir)
    session = _poe.BatchSession(text, origin, os.fspath(base), out, jobs, task_timeout, mcap)
    trajectories: Dict[int, Any] = {}
    if executor == "local":
        session.run_local()
    else:
        try:
            import ray  # type: ignore[import-not-found, unused-ignore]
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError('executor="ray" needs the ray package: pip install "poe_py[ray]"') from e
        if not ray.is_initialized():
            ray.init()
        remote = ray.remote(num_cpus=1)(_ray_plan_chunk)
        waiting = [remote.remote(c) for c in session.chunks(chunk_size)]
        while waiting:
            ready, waiting = ray.wait(waiting, num_returns=1)
            for outputs in ray.get(ready):
                session.accept(outputs)
                for o in outputs:
                    trajectories[o["index"]] = o["trajectory"]
    results, summary = session.finish()
    for i, r in enumerate(results):
        if r["trajectory"] is None and i in trajectories:
            r["trajectory"] = trajectories[i]
    return Results(results, summary)

"""Production batches: 40 pieces of the shipped examples on 1 and on 2 workers, on both engines.

Run: python benchmarks/bench_batch.py [--quick] [--repeat R] [--no-figures] [--dask-profile]
The pieces: 16 wire jobs (the shipped wire cell's job, the goal's headings 50 … 65 degrees),
16 blade jobs (the shipped blade contour, its middle point raised 0 … 15 mm) as TOML ``[job]``
tables, and 8 hot-blade designs (the shipped design mesh shifted −3 … 3 mm across the block and
stretched ±3 %): three batches (one per cell) run back to back on one engine. Engines: the local
process pool (:func:`planner.batch.local_pool`, spawned) and a ``distributed.LocalCluster`` of
worker processes (one thread each; the workers' statistical profiler off, as docs/batch.md
advises for batches, or, with ``--dask-profile``, on, Dask's default), each with 1 and with 2
workers, started anew for every
measurement (their start-up, the imports and the kernels' cache load in every worker, counted).
The batches run as ``wireplan batch`` runs them (``plan_batch``'s defaults: the pieces handed out
the longest expected first, twice the workers in flight), with the pieces' figures or, with
``--no-figures``, without.
Prints per engine and worker count the wall time (median of R runs), the speed-up of 2 workers
over 1, and the overhead per piece: the workers' time not planning or writing a piece
(workers × wall time − work, over the pieces: the engine's start-up, the imports and kernel
loads, the hand-over of tasks and results, workers idle at a batch's end); the work (the
workers' planning and writing, summed); the machine's load while measuring: the share of its
CPU time busy and the share the hypervisor gave to other machines (steal, ``/proc/stat``), the
load average after. Target: a speed-up of at least 1.8 on 2 cores, both engines.

Then the compiled kernels' first-use cost in a new worker process: its imports, and each job's
first plan less its second (the kernels' load from the numba cache next to the sources); and the
same with an empty cache (``NUMBA_CACHE_DIR`` a new folder: the kernels compile).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from planner.batch import local_pool, plan_batch
from planner.config import builtin_config_dir

TARGET_SPEEDUP = 1.8
CONFIGS = builtin_config_dir()


def _job_toml(table: dict[str, Any]) -> str:
    lines = ["[job]"]
    for key, value in table.items():
        lines.append(f"{key} = {_toml_value(value)}")
    return "\n".join(lines) + "\n"


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(value)


def make_pieces(folder: Path, counts: tuple[int, int, int]) -> list[tuple[Path, list[Path]]]:
    """(cell, designs) of the three batches: ``counts`` wire, blade and hot-blade pieces."""
    wire, blade, hot = counts
    wire_job = tomllib.loads((CONFIGS / "wire_cell.toml").read_text())["job"]
    blade_job = tomllib.loads((CONFIGS / "blade_cell.toml").read_text())["job"]
    batches: list[tuple[Path, list[Path]]] = [(CONFIGS / "wire_cell.toml", []), (CONFIGS / "blade_cell.toml", [])]
    for i, heading in enumerate(np.linspace(50.0, 65.0, wire)):
        job = {**wire_job, "goal": [[20.0, 30.0, float(heading)], [160.0, 60.0, -float(heading)]]}
        path = folder / f"wire_{i:02d}.toml"
        path.write_text(_job_toml(job))
        batches[0][1].append(path)
    for i, rise in enumerate(np.linspace(0.0, 15.0, blade)):
        points = [list(p) for p in blade_job["points"]]
        points[2][1] += float(rise)
        path = folder / f"blade_{i:02d}.toml"
        path.write_text(_job_toml({**blade_job, "points": points}))
        batches[1][1].append(path)
    shipped = CONFIGS / "hotblade_design.stl"
    hot_designs = []
    for i, (dy, sy) in enumerate(zip(np.linspace(-3.0, 3.0, hot), np.linspace(0.97, 1.03, hot)[::-1])):
        mesh = trimesh.load_mesh(shipped)
        mesh.apply_transform(np.diag([1.0, sy, 1.0, 1.0]))
        mesh.apply_translation([0.0, dy, 0.0])
        path = folder / f"hotblade_{i:02d}.stl"
        mesh.export(path)
        hot_designs.append(path)
    batches.append((CONFIGS / "hotblade_cell.toml", hot_designs))
    return batches


@contextmanager
def pool_engine(workers: int) -> Iterator[Any]:
    with local_pool(workers) as pool:
        yield pool


def dask_engine(profile: bool) -> Callable[[int], Any]:
    """A LocalCluster engine, its workers' profiler on or off."""

    @contextmanager
    def engine(workers: int) -> Iterator[Any]:
        import dask
        from distributed import Client, LocalCluster

        with dask.config.set({"distributed.worker.profile.enabled": profile}):  # the workers' config
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        with cluster, Client(cluster) as client:
            yield client

    return engine


def cpu_times() -> list[int] | None:
    """The machine's CPU time counters (``/proc/stat``: user, nice, system, idle, iowait, irq,
    softirq, steal, ...), None where there is none."""
    try:
        return [int(v) for v in Path("/proc/stat").read_text().splitlines()[0].split()[1:]]
    except (OSError, ValueError):
        return None


def busy_and_steal(before: list[int] | None, after: list[int] | None) -> tuple[float, float]:
    """The share of the machine's CPU time that was busy, and that the hypervisor gave to others
    (steal), between two :func:`cpu_times` (NaN without them)."""
    if before is None or after is None:
        return float("nan"), float("nan")
    d = [b - a for a, b in zip(before, after)]
    total = sum(d[:8])
    return (total - d[3] - d[4]) / total, d[7] / total


def run(
    engine: Callable[[int], Any], workers: int, batches: list[tuple[Path, list[Path]]], figures: bool
) -> dict[str, Any]:
    """One measurement: a new engine, the three batches into a new folder; wall time and rows."""
    counters = cpu_times()
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as out:
        start = time.perf_counter()
        with engine(workers) as executor:
            rows = []
            for cell, designs in batches:
                result = plan_batch(cell, designs, Path(out) / cell.stem, executor=executor, figures=figures)
                rows += result.rows
        wall = time.perf_counter() - start
    failed = [r for r in rows if r["status"] != "planned"]
    if failed:
        raise SystemExit(f"pieces did not plan: {[(r['piece'], r['error']) for r in failed]}")
    work = sum(r["plan_time_s"] + r["write_time_s"] for r in rows)
    writing = sum(r["write_time_s"] for r in rows)
    busy, steal = busy_and_steal(counters, cpu_times())
    return {
        "wall": wall,
        "overhead": (workers * wall - work) / len(rows),
        "work": work,
        "writing": writing,
        "busy": busy,
        "steal": steal,
        "load": os.getloadavg()[0],
    }


FIRST_USE = r"""
import sys, time, json
t0 = time.perf_counter()
from planner.config import load_config
from planner import jobs
imports = time.perf_counter() - t0
out = {"imports_s": imports}
for name in ("wire_cell", "blade_cell", "hotblade_cell"):
    config = load_config(sys.argv[1] + "/" + name + ".toml")
    times = []
    for _ in range(2):
        t = time.perf_counter()
        jobs.plan(config)
        times.append(time.perf_counter() - t)
    out[name] = times
print(json.dumps(out))
"""


def first_use(cache: str | None) -> dict[str, Any]:
    """Imports and each job's first and second plan in a new process (``cache``: NUMBA_CACHE_DIR)."""
    env = dict(os.environ)
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = cache
    done = subprocess.run(
        [sys.executable, "-c", FIRST_USE, str(CONFIGS)], env=env, capture_output=True, text=True, check=True
    )
    result: dict[str, Any] = json.loads(done.stdout.strip().splitlines()[-1])
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="8 pieces (4 wire, 2 blade, 2 hot-blade), one run")
    parser.add_argument("--repeat", type=int, default=1, help="runs per measurement (median; default 1)")
    parser.add_argument("--no-first-use", action="store_true", help="skip the kernels' first-use measurement")
    parser.add_argument("--no-figures", action="store_true", help="the pieces without their figures")
    parser.add_argument("--dask-profile", action="store_true", help="the Dask workers' profiler on (Dask's default)")
    args = parser.parse_args()
    counts = (4, 2, 2) if args.quick else (16, 16, 8)
    with tempfile.TemporaryDirectory(prefix="bench-batch-designs-") as folder:
        batches = make_pieces(Path(folder), counts)
        n = sum(len(d) for _, d in batches)
        print(
            f"{n} pieces: {counts[0]} wire, {counts[1]} blade, {counts[2]} hot-blade; {os.cpu_count()} cores; "
            f"figures {'off' if args.no_figures else 'on'}; "
            f"the Dask workers' profiler {'on' if args.dask_profile else 'off'}"
        )
        print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
        results: dict[tuple[str, int], list[dict[str, Any]]] = {}
        for name, engine in (("local pool", pool_engine), ("dask LocalCluster", dask_engine(args.dask_profile))):
            for workers in (1, 2):
                results[name, workers] = [
                    run(engine, workers, batches, not args.no_figures) for _ in range(args.repeat)
                ]
                wall = statistics.median(r["wall"] for r in results[name, workers])
                print(f"  {name}, {workers} worker(s): {wall:.1f} s", flush=True)
        print(f"load average after:  {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print()
    print(
        "| engine | workers | wall [s] | speed-up | overhead per piece [s] | work [s] | of it writing [s] "
        "| CPU busy | steal | load (1 min) |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    verdicts = []
    for name in ("local pool", "dask LocalCluster"):
        one = statistics.median(r["wall"] for r in results[name, 1])
        for workers in (1, 2):
            runs = results[name, workers]
            wall, overhead, work, writing, busy, steal, load = (
                statistics.median(r[k] for r in runs)
                for k in ("wall", "overhead", "work", "writing", "busy", "steal", "load")
            )
            print(
                f"| {name} | {workers} | {wall:.1f} | {one / wall:.2f} | {overhead:.3f} | {work:.1f} | "
                f"{writing:.1f} | {100 * busy:.0f} % | {100 * steal:.1f} % | {load:.2f} |"
            )
        verdicts.append((name, one / statistics.median(r["wall"] for r in results[name, 2])))
    for name, speedup in verdicts:
        met = "met" if speedup >= TARGET_SPEEDUP else "NOT met"
        print(f"{name}: 2 workers {speedup:.2f} x faster than 1 (target >= {TARGET_SPEEDUP}: {met})")
    if args.no_first_use:
        return
    print()
    print("| first use in a new worker process | imports [s] | wire: 1st, 2nd plan [s] | blade [s] | hot blade [s] |")
    print("|---|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory(prefix="bench-batch-numba-") as cache:
        for label, where in (("kernels cached", None), ("empty cache (compile)", cache)):
            r = first_use(where)
            cells = " | ".join(f"{r[c][0]:.2f}, {r[c][1]:.2f}" for c in ("wire_cell", "blade_cell", "hotblade_cell"))
            print(f"| {label} | {r['imports_s']:.2f} | {cells} |")


if __name__ == "__main__":
    main()

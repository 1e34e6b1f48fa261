"""Shared helpers of the benchmark scripts (run them as ``python benchmarks/bench_x.py``)."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def median_time(fn: Callable[[], object], repeat: int = 15) -> float:
    """Median wall time (s) of ``repeat`` calls of ``fn`` after one warm-up call."""
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def interleaved_medians(fns: list[Callable[[], object]], repeat: int) -> list[float]:
    """Median wall times (s) of ``repeat`` calls of each of ``fns``, called in turn (one
    round calls each once, after one warm-up round), so that a spell of load on a shared
    machine falls on all of them alike."""
    for fn in fns:
        fn()
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeat):
        for fn, t in zip(fns, times):
            t0 = time.perf_counter()
            fn()
            t.append(time.perf_counter() - t0)
    return [statistics.median(t) for t in times]


def print_side_by_side(rows: list[tuple[str, float, str, float, float | str]], first: str = "case") -> None:
    """A Markdown table of (name, wireplan s, peer name, peer s, difference) rows: times in ms
    and their ratio wireplan / peer; a float difference printed as %.1e, a string as is."""
    print(f"| {first} | wireplan [ms] | peer | peer [ms] | wireplan / peer | max difference |")
    print("|---|---:|---|---:|---:|---:|")
    for name, ours_t, peer, peer_t, diff in rows:
        shown = f"{diff:.1e}" if isinstance(diff, float) else diff
        print(f"| {name} | {1e3 * ours_t:.3f} | {peer} | {1e3 * peer_t:.3f} | {ours_t / peer_t:.3f} | {shown} |")

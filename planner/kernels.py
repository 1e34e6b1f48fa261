"""Compiled (numba) kernels: will their first call compile, and saying so on the progress line.

Every ``@numba.njit(cache=True)`` kernel compiles on its first call in a process unless
numba's cache (``__pycache__`` beside its module, or the folder ``NUMBA_CACHE_DIR`` names)
holds a build of it for this source, numba version and CPU; then it loads in milliseconds.
So the first solve after an install (or an upgrade of numba, or an edit of a kernel's
module) compiles - about 10 s for the GNB kernels on a 2-core machine - and every later
process loads the cache (the CBS kernels, :data:`CBS_MODULES`, compile in about as long, the
chart integrator of :mod:`planner.rod`, :data:`ROD_MODULES`, in about 5 s, the hot blade's
curves and point-triangle distances, :data:`HOTBLADE_MODULES`, in about 12 s).
:func:`compiling` reports that pause as a progress stage.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

from numba.core.caching import FunctionCache
from numba.core.registry import CPUDispatcher

from planner.progress import Progress

#: The modules whose kernels every GNB solve (:func:`planner.gnb.solve`) runs
#: (``planner.gnb._twins``' kernel runs on symmetric configurations only).
GNB_MODULES = (
    "planner.banded",
    "planner.gnb._jacobi",
    "planner.gnb._elements",
    "planner.gnb._guess",
    "planner.gnb._newton",
    "planner.gnb._element_sampling",
    "planner.gnb._stability",
)
#: The modules whose kernels a CBS solve (:func:`planner.cbs.solve`) runs.
CBS_MODULES = (
    "planner.banded",
    "planner.cbs._solve",
    "planner.cbs._clothoid",
    "planner.cbs._initial_placement",
    "planner.cbs._tmm",
)
#: The modules whose kernels a chart integration (:func:`planner.rod.integrate`) runs.
ROD_MODULES = ("planner.rod._costate_chart",)
#: The modules whose kernels a 3D rod solve (:func:`planner.rod3d.solve`) runs, its planar
#: cold start's GNB kernels included (``planner.rod3d._contact``'s runs on first use of the
#: contact distance only).
ROD3D_MODULES = (
    *GNB_MODULES,
    "planner.rod3d._rotation",
    "planner.rod3d._flow",
    "planner.rod3d._newton",
    "planner.rod3d._sampling",
    "planner.rod3d._stability",
)
#: The modules whose kernels the hot-blade job runs beside GNB's and the chart's: the blade fit's
#: curves and foot points, the deviation of the cut from the design.
HOTBLADE_MODULES = ("planner.jobs.hotblade._hermite", "planner.jobs.hotblade._closest")
#: The progress stage reported while kernels compile.
STAGE = "compiling kernels, once per install"


def will_compile(kernel: CPUDispatcher) -> bool:
    """True when calling ``kernel`` compiles it: it has not been compiled in this process and
    numba's cache holds no valid build of it (none at all, or one for another source, numba
    version or CPU). A kernel without a cache, or inlined into its callers (``inline="always"``:
    compiled only as part of them), counts as not compiling.

    Reads numba's per-function cache index the way numba does when it loads a kernel (its
    ``FunctionCache`` internals, stable since numba 0.49; ``tests/test_kernels.py`` checks them).
    """
    if kernel.signatures or kernel.targetoptions.get("inline") == "always":
        return False
    cache = kernel._cache  # type: ignore[attr-defined]  # numba's stubs omit the dispatcher's cache
    if not isinstance(cache, FunctionCache):
        return False
    codegen = kernel.targetctx.codegen()  # type: ignore[attr-defined]  # on CPUContext, not the BaseContext typed
    index = cache._cache_file._load_index()  # {} when missing, stale or of another numba
    return not any(key == cache._index_key(key[0], codegen) for key in index)


def _built(kernel: CPUDispatcher) -> bool:
    """True when ``kernel`` is compiled in this process or has a valid build in the cache."""
    return not will_compile(kernel) and kernel.targetoptions.get("inline") != "always"


def cold(modules: Sequence[str]) -> bool:
    """True when the kernels of some module in ``modules`` (names, imported here) have never
    been built on this install: none of its kernels is compiled in this process or cached.

    Judged per module, not per kernel: a kernel only some solves run (the load stiffness of a
    normal pressure, say) compiles on its own first use in about a second, which is not the
    long first-use pause this reports.
    """
    for name in modules:
        kernels = [
            value
            for value in vars(importlib.import_module(name)).values()
            if isinstance(value, CPUDispatcher) and value.__module__ == name
        ]
        if kernels and not any(_built(kernel) for kernel in kernels):
            return True
    return False


@contextmanager
def compiling(progress: Progress, modules: Sequence[str]) -> Iterator[None]:
    """Around the first use of ``modules``' kernels: when that compiles them (:func:`cold`),
    report the stage :data:`STAGE` at 0 before and at 1 after; otherwise report nothing."""
    if not cold(modules):
        yield
        return
    progress(STAGE, 0.0)
    yield
    progress(STAGE, 1.0)

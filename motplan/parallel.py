"""How many processes a run may use: the cores this process may run on (its affinity
mask, e.g. a taskset or a job scheduler's allocation), shared by the search's side
process (:func:`motplan.search._parallel_second`) and the refinements' pool
(:func:`motplan.refining.refine_all`)."""
from __future__ import annotations

import os


def refine_workers(n_jobs: int, workers: int | None = None) -> int:
    """Processes for ``n_jobs`` refinements: ``workers``, else the cores this process may
    use, at most one per job."""
    if workers is None:
        try:
            workers = len(os.sched_getaffinity(0))
        except (AttributeError, OSError):
            workers = os.cpu_count() or 1
    return max(1, min(int(n_jobs), int(workers)))

"""Would splitting each campaign run into a search task and a refinement task pack better?

Run: ``python benchmarks/sim_campaign_packing.py`` (a second; no motplan needed).

A list-scheduling simulation on 2 workers of the 8 runs of ``bench_campaign.py``, with
the search and refinement times measured there (sequential pass, result.json's
``time_total`` and ``refined.time`` of each run, 2026-12-14). Refinement times cannot be
predicted, so each trial draws them in a random order over the runs. Printed: the mean
and 90th percentile of the makespan over the ideal (total work / 2) for

- whole runs as tasks, costliest (MODE) first: what ``motplan campaign`` does;
- split, a run's refinement queued ahead of every search (depth first);
- split, every search ahead of every refinement (breadth first).

Measured: 1.054 / 1.054 / 1.048 (means): refinement is about 75% of a refined run, so
the split would not shorten a campaign, and it was not built.
"""
import heapq

import numpy as np

MODE = [(3.09, 5.04), (2.82, 3.91), (2.61, 4.33), (3.82, 6.70)]  # (search, refine) [s]
NSGA2 = [(0.78, 5.20), (0.64, 6.44), (0.56, 4.81), (0.55, 7.92)]


def makespan(tasks, workers=2):
    """tasks: (priority, duration, index of the task it waits for or None)."""
    n = len(tasks)
    done, started = [None] * n, [False] * n
    free, now, running = workers, 0.0, []
    while any(d is None for d in done):
        ready = [i for i in range(n) if not started[i] and (
            tasks[i][2] is None or (done[tasks[i][2]] is not None and done[tasks[i][2]] <= now))]
        ready.sort(key=lambda i: -tasks[i][0])
        while free and ready:
            i = ready.pop(0)
            started[i], free = True, free - 1
            heapq.heappush(running, (now + tasks[i][1], i))
        now, i = heapq.heappop(running)
        done[i], free = now, free + 1
    return max(done)


def main(trials=2000, seed=0):
    rng = np.random.default_rng(seed)
    out = {"whole runs": [], "split, depth first": [], "split, breadth first": []}
    for _ in range(trials):
        refine = rng.permutation([r for _, r in MODE + NSGA2])
        runs = list(zip([e for e, _ in MODE + NSGA2], refine))
        ideal = sum(e + r for e, r in runs) / 2
        out["whole runs"].append(makespan([(10 - i, e + r, None)
                                           for i, (e, r) in enumerate(runs)]) / ideal)
        search = [(10 - i, e, None) for i, (e, _) in enumerate(runs)]
        out["split, depth first"].append(makespan(
            search + [(100 - i, r, i) for i, (_, r) in enumerate(runs)]) / ideal)
        search = [(100 - i, e, None) for i, (e, _) in enumerate(runs)]
        out["split, breadth first"].append(makespan(
            search + [(10 - i, r, i) for i, (_, r) in enumerate(runs)]) / ideal)
    for k, v in out.items():
        print(f"{k:<22} makespan / ideal: mean {np.mean(v):.3f}, p90 {np.percentile(v, 90):.3f}")


if __name__ == "__main__":
    main()

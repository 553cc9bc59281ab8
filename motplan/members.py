"""``motplan refine RUN --member ALG:K``: one front member refined into its run folder.

The member is refined exactly as the run refines (:func:`motplan.runner.refine_all`,
:func:`refine.stage.refine_pick`): the run's own refinement options (its scenario's
``[refine]`` table under its profile), warm-started from the member, certified feasible
at every instant by the dense certificate, and accepted only when it is certified and,
for a member that is feasible, not worse on the scalarisation it minimised. Two
scalarisations, the two the run uses:

- ``member`` (default): the achievement (Chebyshev) scalarisation at the member's own
  place, unit weights and the member as the reference point
  (:func:`refine.polish.member_options`, as the front polishing refines its members): a
  negative value improves every objective at once, so the refined motion keeps the
  trade-off the member was chosen for;
- ``pick``: the scalarisation the fuzzy pick is refined with (``[refine] objective``,
  by default ``1 - mu_avg`` on the front's ranges), which moves the member toward the
  run's compromise.

Both normalise on the ranges of the front the member belongs to (its algorithm's, or
the polishing's for ``polish:J``). The outcome is appended to ``result.json`` as
``member_refinements[j]`` (one entry per member and scalarisation: a second refinement
of the same replaces the first), with the record a refined pick has (status, reason,
certificate, trajectory...), and an accepted motion's per-node arrays go into
``samples.npz`` as ``member_{j}_*``; ``motplan verify`` re-checks every accepted one.
Both files are rewritten atomically (samples first), so an interruption leaves the old
folder or the new one.
"""
from __future__ import annotations

import time
from pathlib import Path


from refine.polish import member_options

from .errors import UserError
from .record import (SAMPLES_FILE, MemberRefinement, Refinement, RunFolderError, load_run,
                     load_samples, write_samples)

SCALARISATIONS = ("member", "pick")


def _scenario(record):
    from .scenario import scenario_from_dict
    if not isinstance(record.scenario, dict):
        raise UserError(record.where, "scenario", "missing: the run cannot be refined again")
    return scenario_from_dict(record.scenario, str(record.scenario_source or record.where),
                              record.profile)


def load_member(run_dir, key: str):
    """``(record, member)`` of a run folder, or a :class:`UserError` naming the file and
    ``--member`` (exit code 2)."""
    try:
        record = load_run(run_dir)
    except RunFolderError as exc:
        raise UserError(exc.file, exc.key, exc.reason) from None
    try:
        return record, record.member(key)
    except ValueError as exc:
        raise UserError(record.where, "--member", str(exc)) from None


def refine_member(run_dir, key: str, scalarisation: str = "member", threads: int = 1,
                  problem=None) -> dict:
    """Refine front member ``key`` of the run folder ``run_dir`` (module docstring) and
    record it; returns ``(j, entry)``: the :class:`~motplan.record.MemberRefinement`
    and its index in ``member_refinements``.

    Raises
    ------
    UserError
        The folder is not a readable run, ``key`` is not a member of it, or
        ``scalarisation`` is not one of :data:`SCALARISATIONS`.
    """
    from .refining import refine_all, refine_problem
    if scalarisation not in SCALARISATIONS:
        raise UserError(None, "--scalarisation", f"{scalarisation!r} is not one of "
                        f"{', '.join(SCALARISATIONS)}")
    run_dir = Path(run_dir)
    record, m = load_member(run_dir, key)
    sc = _scenario(record)
    if problem is None:
        problem = sc.problem()
    # the refinements' space ([refine] segments): a front member (the search's space) is
    # lifted onto it exactly, a polished motion is in it already
    fine = refine_problem(sc, problem)
    if m.x.shape == (problem.n_var,):
        from symbolic.trajectory import lift
        x = lift(problem.param, fine.param, m.x)
    elif m.x.shape == (fine.n_var,):
        x = m.x
    else:
        sizes = sorted({problem.n_var, fine.n_var})
        raise UserError(record.where, "--member", f"{key}: {m.x.size} decision variables, "
                        f"the run's problems have {' or '.join(map(str, sizes))}")
    problem = fine
    base = sc.refine.options(threads)
    opts = member_options(base, m.f) if scalarisation == "member" else base
    t0 = time.perf_counter()
    ref = refine_all(problem, {key: (x, m.zmin, m.zmax, opts)}, parallel=False)[key]
    entry = MemberRefinement(
        m.key, scalarisation, opts.objective, None if opts.weights is None else list(opts.weights),
        None if opts.reference is None else list(opts.reference), m.zmin, m.zmax, m.f,
        Refinement.of(problem, ref, m.zmin, m.zmax, threads=threads, reason=ref.reason_for("member")),
        time.perf_counter() - t0)
    recs = record.member_refinements
    j = next((i for i, r in enumerate(recs) if r.member == m.key
              and r.scalarisation == scalarisation), len(recs))
    recs[j:j + 1] = [entry]
    samples = load_samples(run_dir) or {}
    samples = {k: v for k, v in samples.items() if not k.startswith(f"member_{j}_")}
    if ref.accepted:
        samples.update({f"member_{j}_{q}": v for q, v in problem.sample(ref.x).items()})
    write_samples(run_dir / SAMPLES_FILE, samples)
    record.write(run_dir)
    return j, entry

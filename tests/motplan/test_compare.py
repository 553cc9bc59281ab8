"""``motplan compare``'s tables (:mod:`motplan.compare`), from a run's record: the picks
against their refinements, and the evolutionary front against the polished one."""
from dataclasses import replace

import numpy as np
from fake_run import make_run

from motplan.compare import compare_rows, dominance, front_table, markdown_table
from motplan.record import PolishedFront, PolishRecord, PolishSolution, load_run


def test_dominance_and_table(tmp_path):
    assert dominance([1, 1, 0, 1, 1, 2], [2, 1, 0, 1, 1, 1]) == "dominates"
    assert dominance([2, 1, 0, 1, 1, 1], [1, 1, 0, 1, 1, 2]) == "dominated"
    assert dominance([1, 2, 0, 1, 1, 1], [2, 1, 0, 1, 1, 1]) == "non-dominated"
    rec = load_run(make_run(tmp_path / "run", algorithms=("nsga2",))).algorithms["nsga2"]
    refined = replace(rec.refined, accepted=True, status="Solve_Succeeded", time=2.0,
                      solution=replace(rec.refined.solution, f=np.array([0.5, 1, 0, 1, 1, 1.5])))
    rec = replace(rec, zmin=np.zeros(6), zmax=np.full(6, 2.0), time_total=1.5,
                  pick=replace(rec.pick, f=np.array([1, 1, 0, 1, 1, 1.0])), refined=refined)
    rows = compare_rows({"nsga2": rec})
    assert [r["solution"] for r in rows] == ["pick", "refined"]
    assert rows[1]["relation"].startswith("dominates")
    assert rows[1]["mu_avg"] > rows[0]["mu_avg"]
    assert "| nsga2 | refined |" in markdown_table(rows)


def test_front_table_names_every_refinement_and_its_start(tmp_path):
    run = load_run(make_run(tmp_path / "run", algorithms=("nsga2",)))
    ref = run.algorithms["nsga2"].refined
    sols = [PolishSolution("member", {"algorithm": "nsga2", "index": 1}, np.zeros(6), ref),
            PolishSolution("min_time", {"algorithm": "nsga2", "index": 0}, np.zeros(6),
                           replace(ref, accepted=False, solution=None))]
    evo = PolishedFront(np.zeros((5, 6)), [{"algorithm": "nsga2", "index": k} for k in range(5)],
                        0.25, 6.0)
    pol = PolishedFront(np.zeros((5, 6)), [{"polish": 0}] + evo.origin[1:], 0.3, 5.5)
    polish = PolishRecord(
        members=1, min_time_starts=1, zmin=np.zeros(6), zmax=np.ones(6), time=12.34,
        evolutionary=evo, solutions=sols, front=pol,
        min_time={"starts": [{"start": {"algorithm": "nsga2", "index": 0}, "start_duration": 6.0,
                              "duration": None, "reason": "not feasible"}], "best": None},
        ends=[{"objective": "z2_energy", "start": {"algorithm": "nsga2", "index": 3},
               "start_value": 1234.5, "value": 1200.25, "reason": "improved"}])
    lines = front_table(polish).splitlines()
    assert lines[2] == ("| evolutionary | 5 | 0.2500 | 6.0000 | non-dominated union of the "
                        "algorithms' certified fronts |")
    assert lines[3] == ("| polished | 5 | 0.3000 | 5.5000 | 1 of 2 refinements accepted, 1 "
                        "refined motions on the front; 12.3 s |")
    assert "| nsga2 front member 0 | 6.0000 | kept start (not feasible) |" in lines
    assert "| z2_energy | nsga2 front member 3 | 1234.5 | 1200.25 |" in lines

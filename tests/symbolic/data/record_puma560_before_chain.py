"""Record the DH-only code's PUMA 560 values for tests/symbolic/test_chain.py.

Run once on motplan main at commit b74fc1a (the DH-only code, before the serial chain of
issue 13, with the node grid of issue 11; first recorded at 4a7ac17 before that grid
changed the objectives and constraints), from the repository root: ``python tests/symbolic/data/record_puma560_before_chain.py
tests/symbolic/data/puma560_before_chain.json``. Kept as the provenance of the JSON.
"""
import json, subprocess, sys
import casadi as ca
import numpy as np
from symbolic import kinematics as kin
from symbolic.dynamics import inverse_dynamics, mass_matrix, rnea_terms
from symbolic.task import paper_task
from symbolic.problem import TrajectoryProblem
from symbolic.model import TrajectoryModel

task = paper_task()
puma, dyn = task.robot, task.dynamics_robot
rng = np.random.default_rng(20261215)
n = 4
Q = rng.uniform(-np.pi, np.pi, (n, 6)); QD = rng.uniform(-2, 2, (n, 6)); QDD = rng.uniform(-5, 5, (n, 6))
fk, jac, man = kin.fk(puma), kin.jacobian(puma), kin.manipulability(puma)
tau_f = inverse_dynamics(dyn, "rnea", True); tau_n = inverse_dynamics(puma, "rnea", False)
M = mass_matrix(dyn)
q, qd, qdd = (ca.SX.sym(k, 6) for k in ("q", "qd", "qdd"))
rn = rnea_terms(dyn, q, qd, qdd)
fl = ca.Function("fl", [q, qd, qdd], [rn["omega"][5], rn["omegad"][5], rn["acc"][5]])
out = {"source": "recorded by tests/symbolic/data/record_puma560_before_chain.py from motplan main at commit "
       + subprocess.check_output(["git", "rev-parse", "HEAD"], text=True).strip()
       + " (the DH-only code before issue 13), seeded numpy Generator 20261215",
       "q": Q.tolist(), "qd": QD.tolist(), "qdd": QDD.tolist(), "states": []}
for i in range(n):
    w, wd, a = fl(Q[i], QD[i], QDD[i])
    out["states"].append({
        "fk": fk(Q[i]).full().tolist(), "jacobian": jac(Q[i]).full().tolist(),
        "manipulability": float(man(Q[i])),
        "tau_payload_friction": tau_f(Q[i], QD[i], QDD[i]).full().ravel().tolist(),
        "tau_nopayload_nofriction": tau_n(Q[i], QD[i], QDD[i]).full().ravel().tolist(),
        "mass_matrix_payload": M(Q[i]).full().tolist(),
        "flange_omega": w.full().ravel().tolist(), "flange_omegad": wd.full().ravel().tolist(),
        "flange_acc": a.full().ravel().tolist()})
prob = TrajectoryProblem(task, compiled=False)
X = rng.uniform(prob.xl, prob.xu, (3, prob.n_var))
F, G = prob.evaluate(X)
out["problem"] = {"x": X.tolist(), "F": F.tolist(), "G": G.tolist()}
model = TrajectoryModel(task)
out["physics_n_instructions"] = model.physics.n_instructions()
json.dump(out, open(sys.argv[1], "w"), indent=1)
print(out["physics_n_instructions"], F[0], G[0][:5])
# the work cell with the whole-arm collision check (arm points through link_frames)
from dataclasses import replace
from motplan.scenario import load_scenario
wc = replace(load_scenario("examples/puma560_workcell.toml").task, collision_points="arm")
prob = TrajectoryProblem(wc, compiled=False)
X = rng.uniform(prob.xl, prob.xu, (3, prob.n_var))
F, G = prob.evaluate(X)
s = prob.sample(X[0])
out["workcell_arm"] = {"x": X.tolist(), "F": F.tolist(), "G": G.tolist(),
                       "re_sample0": s["re"].tolist()}
json.dump(out, open(sys.argv[1], "w"), indent=1)
print(F[0])

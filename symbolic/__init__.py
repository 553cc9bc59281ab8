"""Robot kinematics, dynamics, NURBS trajectories, grasp and obstacle models in CasADi,
assembled into a compiled batch evaluation of trajectory decision vectors."""
import os

# IPOPT's MUMPS runs on the OpenBLAS bundled with CasADi, which starts one thread per
# core. The refinement's small dense systems gain nothing from them: measured on the
# paper task, one thread refines in 8.0-9.1 s against 9.9-12.0 s, and makes the result
# independent of the machine's core count (it otherwise differs in the 14th digit).
# Set before casadi's plugins load; a value the user set is kept.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

"""motplan: multi-objective trajectory planning for industrial robot arms.

Ties the symbolic model (``symbolic``), the evolutionary engine (``evolution``) and
the IPOPT refinement (``refine``) together: scenarios, run folders, plots, export and
verification of planned trajectories.
"""

__version__ = "0.1.0"

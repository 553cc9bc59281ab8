"""The evolutionary algorithms' names, in one place: the key that scenarios, the command
line, run folders and checkpoints spell (each algorithm class's ``name``), and the name
that figures, reports and summaries show."""

ALGORITHMS = {"nsga2": "NSGA-II", "mode": "MODE"}  # key -> display name

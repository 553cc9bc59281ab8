"""The algorithms' names in one place (evolution/names.py): the keys are the classes'
``name``, in the same order (the default run order of both algorithms)."""
from evolution import ALGORITHM_CLASSES, ALGORITHMS, MODE, NSGA2


def test_the_names_and_the_classes():
    assert ALGORITHMS == {"nsga2": "NSGA-II", "mode": "MODE"}
    assert list(ALGORITHMS) == ["nsga2", "mode"]
    assert ALGORITHM_CLASSES == {"nsga2": NSGA2, "mode": MODE}
    assert list(ALGORITHM_CLASSES) == list(ALGORITHMS)
    assert all(cls.name == key for key, cls in ALGORITHM_CLASSES.items())

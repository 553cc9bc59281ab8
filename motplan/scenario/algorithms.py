"""``[algorithms]``: which algorithms run, their parameters, the stop rule and the initial
populations, as an :class:`AlgorithmsSection` (values of the run profile,
:data:`motplan.profiles.PROFILES`, where the file sets none)."""
from __future__ import annotations

from dataclasses import dataclass, fields

from evolution.names import ALGORITHMS as NAMES

from ..errors import UserError, did_you_mean, kind_of
from ..profiles import DEFAULT, PROFILES
from .tables import _Table

ALGORITHMS = tuple(NAMES)  # evolution.names


class _Params:
    def kwargs(self) -> dict:
        """The keyword arguments of the algorithm's class (``evolution.NSGA2`` /
        ``evolution.MODE``): the fields, less those that are None (the class's default)."""
        return {f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None}


@dataclass(frozen=True)
class NSGA2Params(_Params):
    """``[algorithms.nsga2]``: the keyword arguments of :class:`evolution.NSGA2`
    (``mutation_prob`` None: 1 / n_var)."""

    pop_size: int
    n_gen: int
    crossover_prob: float
    eta_c: float
    eta_m: float
    mutation_prob: float | None
    eliminate_duplicates: bool


@dataclass(frozen=True)
class MODEParams(_Params):
    """``[algorithms.mode]``: the keyword arguments of :class:`evolution.MODE`."""

    pop_size: int
    n_gen: int
    CR: float
    F: float
    stop_when_all_rank1: bool


@dataclass(frozen=True)
class StopSection:
    """``[algorithms.stop]``: stop on hypervolume stagnation (less than ``tol`` relative
    gain over ``window`` generations, a multiple of 10) and after ``max_time`` [s] (None:
    no wall-clock cap), besides each algorithm's ``n_gen``."""

    hv_stagnation: bool
    window: int
    tol: float
    max_time: float | None

    def rule(self, seed: int = 0):
        """The :class:`evolution.HVStagnation` of this table, or None (the generation
        budget alone)."""
        if not self.hv_stagnation:
            return None
        from evolution import HVStagnation
        return HVStagnation(window=int(self.window), tol=float(self.tol), samples=4000,
                            min_gen=int(self.window), seed=seed)


@dataclass(frozen=True)
class AlgorithmsSection:
    """``[algorithms]`` (the run's ``seed``, also read from this table, is
    :attr:`motplan.scenario.Scenario.seed`).

    Attributes
    ----------
    run : tuple of str
        The algorithms to run, in order (of :data:`ALGORITHMS`).
    profile : str
        The run profile (:data:`motplan.profiles.PROFILES`) the defaults came from.
    nsga2 : NSGA2Params
    mode : MODEParams
    stop : StopSection
    straight_fraction : float
        Fraction of each initial population that are straight joint-space motions
        (:func:`motplan.runner.initial_population`; 0: the paper's purely random start).
    seeds : bool
        Seeds at the front's ends in each initial population (:mod:`symbolic.seeds`).
    """

    run: tuple
    profile: str
    nsga2: NSGA2Params
    mode: MODEParams
    stop: StopSection
    straight_fraction: float
    seeds: bool

    def params(self, name: str) -> NSGA2Params | MODEParams:
        """The parameters of algorithm ``name`` (``"nsga2"`` or ``"mode"``)."""
        if name not in ALGORITHMS:
            raise KeyError(name)
        return getattr(self, name)

    @classmethod
    def read(cls, top: _Table, profile: str | None = None):
        """``(section, seed, raw)`` of the file's ``[algorithms]`` (``top``: the file's
        table); ``profile`` (``motplan run --profile``) replaces the table's ``profile``."""
        t = top.table("algorithms", ("run", "seed", "profile", "nsga2", "mode", "stop",
                                     "straight_fraction", "seeds"))
        file = t.file
        run = t._get("run", list(ALGORITHMS))
        names = list(ALGORITHMS) if run is None else run[0]
        if not isinstance(names, (list, tuple)) or not names:
            raise t.error("run", f"expected a non-empty array of algorithm names, got {kind_of(names)}")
        for i, n in enumerate(names):
            key = f"{t.sub('run')}[{i}]"
            if not isinstance(n, str):
                raise UserError(file, key, f"expected an algorithm name, got {kind_of(n)}")
            if n not in ALGORITHMS:
                raise UserError(file, key, f'unknown algorithm "{n}"{did_you_mean(n, ALGORITHMS)}; '
                                           'expected "nsga2" or "mode"')
            if n in names[:i]:
                raise UserError(file, key, f'"{n}" is listed twice')
        seed = t.integer("seed", 1, ge=0)
        chosen = t.text("profile", profile or DEFAULT, tuple(PROFILES))
        if profile:  # motplan run --profile: the command line chooses
            chosen = profile
        P = PROFILES[chosen]
        a = t.table("nsga2", ("pop_size", "n_gen", "crossover_prob", "eta_c", "eta_m",
                              "mutation_prob", "eliminate_duplicates"))
        d = P["nsga2"]
        nsga2 = {"pop_size": a.integer("pop_size", d["pop_size"], ge=4),
                 "n_gen": a.integer("n_gen", d["n_gen"], ge=1),
                 "crossover_prob": a.number("crossover_prob", d["crossover_prob"], ge=0.0, le=1.0),
                 "eta_c": a.number("eta_c", d["eta_c"], ge=0.0),
                 "eta_m": a.number("eta_m", d["eta_m"], ge=0.0),
                 "mutation_prob": a.number("mutation_prob", d["mutation_prob"], ge=0.0, le=1.0),
                 "eliminate_duplicates": a.flag("eliminate_duplicates", d["eliminate_duplicates"])}
        m = t.table("mode", ("pop_size", "n_gen", "CR", "F", "stop_when_all_rank1"))
        d = P["mode"]
        mode = {"pop_size": m.integer("pop_size", d["pop_size"], ge=4),
                "n_gen": m.integer("n_gen", d["n_gen"], ge=1),
                "CR": m.number("CR", d["CR"], ge=0.0, le=1.0), "F": m.number("F", d["F"], gt=0.0, le=2.0),
                "stop_when_all_rank1": m.flag("stop_when_all_rank1", d["stop_when_all_rank1"])}
        st = t.table("stop", ("hv_stagnation", "window", "tol", "max_time"))
        d = P["stop"]
        stop = {"hv_stagnation": st.flag("hv_stagnation", d["hv_stagnation"]),
                "window": st.integer("window", d["window"], ge=10),
                "tol": st.number("tol", d["tol"], ge=0.0),
                "max_time": st.number("max_time", d["max_time"], gt=0.0)}
        if stop["window"] % 10:
            raise st.error("window", f"must be a multiple of 10 generations (the front is "
                                     f"recorded every 10), got {stop['window']}")
        frac = t.number("straight_fraction", 0.1, ge=0.0, le=1.0)
        seeds = t.flag("seeds", P["seeds"])
        section = cls(run=tuple(names), profile=chosen, nsga2=NSGA2Params(**nsga2),
                      mode=MODEParams(**mode), stop=StopSection(**stop), straight_fraction=frac,
                      seeds=seeds)
        raw = {"run": list(names), "seed": seed, "profile": chosen, "straight_fraction": frac,
               "seeds": seeds,
               "nsga2": dict(nsga2), "mode": dict(mode), "stop": dict(stop)}
        return section, seed, raw

"""Campaign spec files: parsing and checking (see :mod:`motplan.campaign` for the schema)."""

from __future__ import annotations

import copy
import os
import re
from dataclasses import dataclass
from pathlib import Path

from .errors import UserError, did_you_mean, kind_of, read_toml
from .profiles import PROFILES


PAPER = "paper"
DEFAULT_N_SEEDS = 11
SPEC_KEYS = ("name", "description", "scenarios", "seeds", "n_seeds", "variants", "refine",
             "dask", "statistics")
# the fields of motplan.scenario's NSGA2Params and MODEParams (a test checks): written out
# here, so that the CLI's argument parser does not import the scenario reader (and CasADi)
ALGORITHM_PARAMS = {
    "nsga2": ("pop_size", "n_gen", "crossover_prob", "eta_c", "eta_m", "mutation_prob",
              "eliminate_duplicates"),
    "mode": ("pop_size", "n_gen", "CR", "F", "stop_when_all_rank1"),
}
DASK_KEYS = ("workers", "threads_per_worker", "retries", "tail_threads")
STATISTICS_KEYS = ("attainment",)
RUNS = "runs"
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


@dataclass(frozen=True)
class Variant:
    """An algorithm with parameter overrides (``params``: keyword arguments of
    ``evolution.NSGA2`` / ``evolution.MODE``), on a run profile
    (:data:`motplan.profiles.PROFILES`; None: the scenario's)."""

    name: str
    algorithm: str
    params: dict
    profile: str | None = None


@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign: everything a worker needs (plain, picklable data)."""

    id: str
    scenario: str
    variant: str
    algorithm: str
    seed: int
    folder: str
    raw: dict
    source: str
    refine: bool
    cost: float


@dataclass
class Campaign:
    """A checked campaign spec (module docstring)."""

    name: str
    description: str
    source: str
    scenarios: dict  # {folder-safe name: Scenario}
    variants: tuple
    seeds: tuple
    refine: bool
    workers: int
    threads_per_worker: int
    retries: int
    attainment: tuple
    raw: dict
    tail_threads: int | None = None  # None: the cluster's worker threads if local, else 1

    def runs(self, out_dir) -> list:
        """Every (scenario, variant, seed) as a :class:`RunSpec` under ``out_dir/runs``."""
        out_dir = Path(out_dir).resolve()
        out = []
        for sname, sc in self.scenarios.items():
            for v in self.variants:
                base = variant_raw(sc.raw, v, self.refine)
                params = variant_scenario(sc, v, self.refine).algorithms.params(v.algorithm)
                cost = float(params.pop_size) * float(params.n_gen)
                for seed in self.seeds:
                    raw = copy.deepcopy(base)
                    raw["algorithms"]["seed"] = int(seed)
                    rid = f"{sname}__{v.name}__seed{seed}"
                    out.append(RunSpec(rid, sname, v.name, v.algorithm, int(seed),
                                       str(out_dir / RUNS / rid), raw, sc.source,
                                       self.refine, cost))
        return out


# ---------------------------------------------------------------------- the spec
def load_campaign(path) -> Campaign:
    """Read and check a campaign spec file; raises :class:`UserError` naming the key."""
    source = str(path)
    data = read_toml(path, "campaign spec")
    return campaign_from_dict(data, source, Path(path).resolve().parent,
                              default_name=Path(path).stem)


def campaign_from_dict(data: dict, source: str = "<dict>", base_dir=None,
                       default_name: str = "campaign") -> Campaign:
    """Check a parsed spec; scenario paths are relative to ``base_dir`` (default: cwd)."""
    base_dir = Path(base_dir or ".")
    _keys(data, "", SPEC_KEYS, source)
    name = _text(data, "name", source, default_name)
    description = _text(data, "description", source, "", allow_empty=True)
    scenarios = _scenarios(data, source, base_dir)
    seeds = _seeds(data, source)
    variants = _variants(data, source)
    refine = data.get("refine", False)
    if not isinstance(refine, bool):
        raise UserError(source, "refine", f"expected true or false, got {kind_of(refine)}")
    d = data.get("dask", {})
    if not isinstance(d, dict):
        raise UserError(source, "dask", f"expected a table, got {kind_of(d)}")
    _keys(d, "dask", DASK_KEYS, source)
    workers = _int(d, "workers", source, default_workers(), 1, "dask.")
    threads = _int(d, "threads_per_worker", source, 1, 1, "dask.")
    retries = _int(d, "retries", source, 3, 0, "dask.")
    tail_threads = None if d.get("tail_threads") is None else _int(d, "tail_threads", source,
                                                                    None, 1, "dask.")
    st = data.get("statistics", {})
    if not isinstance(st, dict):
        raise UserError(source, "statistics", f"expected a table, got {kind_of(st)}")
    _keys(st, "statistics", STATISTICS_KEYS, source)
    attainment = _attainment(st, source)
    # every (scenario, variant) must make a valid scenario: check now, naming the spec key
    for sc in scenarios.values():
        for i, v in enumerate(variants):
            _check_variant(sc, v, i, refine, source)
    raw = {"name": name, "description": description,
           "scenarios": {k: s.source for k, s in scenarios.items()},
           "seeds": list(seeds), "refine": refine,
           "variants": [{"name": v.name, "algorithm": v.algorithm,
                         **({"profile": v.profile} if v.profile else {}), **v.params}
                        for v in variants],
           "dask": {"workers": workers, "threads_per_worker": threads, "retries": retries,
                    "tail_threads": tail_threads},
           "statistics": {"attainment": list(attainment)}}
    return Campaign(name, description, source, scenarios, variants, seeds, refine, workers,
                    threads, retries, attainment, raw, tail_threads)


def default_workers() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def variant_raw(raw: dict, variant: Variant, refine: bool) -> dict:
    """A scenario's ``raw`` for one variant: only its algorithm runs, with the overrides,
    and refinement on or off as the campaign says (so the run folder's scenario echo
    reproduces the run with ``motplan run``)."""
    raw = copy.deepcopy(raw)
    raw["algorithms"]["run"] = [variant.algorithm]
    if variant.profile is not None:
        # the profile's algorithm, stop, seeds, representation and polishing settings
        # replace the scenario's
        from .profiles import PROFILES
        P = PROFILES[variant.profile]
        raw["algorithms"]["profile"] = variant.profile
        raw["algorithms"][variant.algorithm] = dict(P[variant.algorithm])
        raw["algorithms"]["stop"] = dict(P["stop"])
        raw["refine"]["polish"] = P["polish"]["members"]
        raw["refine"]["min_time_starts"] = P["polish"]["min_time_starts"]
        raw["refine"]["ends"] = P["polish"]["ends"]
        raw["algorithms"]["seeds"] = P["seeds"]
        raw["trajectory"]["segments"] = P["trajectory"]["segments"]
        raw["trajectory"]["weights"] = list(P["trajectory"]["weights"])
        raw["refine"]["max_iter"] = P["polish"]["max_iter"]
        raw["refine"]["pick_max_iter"] = P["polish"]["pick_max_iter"]
    raw["algorithms"][variant.algorithm].update(variant.params)
    raw["refine"]["enabled"] = bool(refine)
    return raw


def variant_scenario(sc, variant: Variant, refine: bool):
    """The :class:`motplan.scenario.Scenario` of one variant of the scenario ``sc`` (its
    :func:`variant_raw`, read and checked)."""
    from .scenario import scenario_from_dict
    return scenario_from_dict(variant_raw(sc.raw, variant, refine), sc.source)


def _keys(data, prefix, allowed, source):
    for k in data:
        if k not in allowed:
            raise UserError(source, f"{prefix}.{k}" if prefix else k,
                            f"unknown key{did_you_mean(k, allowed)}")


def _text(data, key, source, default, allow_empty=False, prefix=""):
    v = data.get(key, default)
    if not isinstance(v, str) or not (v.strip() or allow_empty):
        raise UserError(source, prefix + key, f"expected a non-empty string, got {kind_of(v)}")
    return v


def _int(data, key, source, default, ge, prefix=""):
    v = data.get(key, default)
    if not isinstance(v, int) or isinstance(v, bool):
        raise UserError(source, prefix + key, f"expected an integer, got {kind_of(v)}")
    if v < ge:
        raise UserError(source, prefix + key, f"must be >= {ge}, got {v}")
    return v


def _scenarios(data, source, base_dir) -> dict:
    from .scenario import load_scenario
    items = data.get("scenarios", [PAPER])
    if isinstance(items, str):
        items = [items]
    if not isinstance(items, list) or not items:
        raise UserError(source, "scenarios", "expected a non-empty array of scenario files "
                        f'(or "{PAPER}"), got {kind_of(items)}')
    out, where = {}, {}
    for i, item in enumerate(items):
        key = f"scenarios[{i}]"
        if not isinstance(item, str) or not item.strip():
            raise UserError(source, key, f"expected a scenario file name, got {kind_of(item)}")
        if item == PAPER:
            sc = load_scenario(None)
        else:
            path = (base_dir / item).resolve()
            if not path.is_file():
                raise UserError(source, key, f'no such scenario file "{item}" (looked for {path})')
            sc = load_scenario(path)
        name = re.sub(r"[^A-Za-z0-9_.-]", "-", sc.name) or "scenario"
        if name in out:
            raise UserError(source, key, f'scenario "{sc.name}" is already listed as '
                            f"{where[name]} (two scenarios need distinct names)")
        out[name], where[name] = sc, key
    return out


def _seeds(data, source) -> tuple:
    if "seeds" in data and "n_seeds" in data:
        raise UserError(source, "n_seeds", "give either 'seeds' or 'n_seeds', not both")
    if "seeds" in data:
        s = data["seeds"]
        if not isinstance(s, list) or not s:
            raise UserError(source, "seeds", f"expected a non-empty array of integers, got {kind_of(s)}")
        for i, v in enumerate(s):
            if not isinstance(v, int) or isinstance(v, bool) or v < 0:
                raise UserError(source, f"seeds[{i}]", f"expected an integer >= 0, got {kind_of(v)}")
            if v in s[:i]:
                raise UserError(source, f"seeds[{i}]", f"seed {v} is listed twice")
        return tuple(s)
    n = _int(data, "n_seeds", source, DEFAULT_N_SEEDS, 1)
    return tuple(range(1, n + 1))


def _variants(data, source) -> tuple:
    items = data.get("variants")
    if items is None:
        return (Variant("nsga2", "nsga2", {}), Variant("mode", "mode", {}))
    if not isinstance(items, list) or not items:
        raise UserError(source, "variants", "expected a non-empty array of tables "
                        f"([[variants]]), got {kind_of(items)}")
    out, names = [], {}
    for i, d in enumerate(items):
        key = f"variants[{i}]"
        if not isinstance(d, dict):
            raise UserError(source, key, f"expected a table, got {kind_of(d)}")
        if "algorithm" not in d:
            raise UserError(source, f"{key}.algorithm", 'required key is missing ("nsga2" or "mode")')
        alg = d["algorithm"]
        if alg not in ALGORITHM_PARAMS:
            hint = did_you_mean(alg, ALGORITHM_PARAMS) if isinstance(alg, str) else ""
            raise UserError(source, f"{key}.algorithm",
                            f"unknown algorithm {alg!r}{hint}; expected \"nsga2\" or \"mode\"")
        _keys(d, key, ("name", "algorithm", "profile", *ALGORITHM_PARAMS[alg]), source)
        profile = d.get("profile")
        if profile is not None and profile not in PROFILES:
            hint = did_you_mean(profile, PROFILES) if isinstance(profile, str) else ""
            raise UserError(source, f"{key}.profile", f"unknown profile {profile!r}{hint}; "
                            f"expected one of {', '.join(PROFILES)}")
        name = _text(d, "name", source, alg, prefix=key + ".")
        if not _NAME.fullmatch(name) or "__" in name:
            raise UserError(source, f"{key}.name", f'"{name}" is not usable in a folder name '
                            "(letters, digits, '.', '_', '-'; no '__')")
        if name in names:
            raise UserError(source, f"{key}.name", f'variant "{name}" is already defined by '
                            f"{names[name]} (give each [[variants]] a distinct name)")
        names[name] = key
        out.append(Variant(name, alg, {k: v for k, v in d.items()
                                       if k not in ("name", "algorithm", "profile")}, profile))
    return tuple(out)


def _attainment(st, source) -> tuple:
    from symbolic.model import OBJECTIVES
    pair = st.get("attainment", ["z1_time", "z2_energy"])
    if not (isinstance(pair, list) and len(pair) == 2):
        raise UserError(source, "statistics.attainment",
                        f"expected two objective names, got {kind_of(pair)}")
    for i, p in enumerate(pair):
        if p not in OBJECTIVES:
            hint = did_you_mean(p, OBJECTIVES) if isinstance(p, str) else ""
            raise UserError(source, f"statistics.attainment[{i}]",
                            f"unknown objective {p!r}{hint}; expected one of {', '.join(OBJECTIVES)}")
    if pair[0] == pair[1]:
        raise UserError(source, "statistics.attainment[1]", "the two objectives must differ")
    return tuple(pair)


def _check_variant(sc, v: Variant, i: int, refine: bool, source):
    try:
        variant_scenario(sc, v, refine)
    except UserError as exc:
        prefix = f"algorithms.{v.algorithm}."
        if exc.key and exc.key.startswith(prefix) and exc.key[len(prefix):] in v.params:
            raise UserError(source, f"variants[{i}].{exc.key[len(prefix):]}", exc.reason) from None
        raise


def seed_text(seeds) -> str:
    s = list(seeds)
    if s == list(range(s[0], s[0] + len(s))) and len(s) > 2:
        return f"seeds {s[0]}..{s[-1]}"
    return "seeds " + ", ".join(map(str, s))


def campaign_intro(c: Campaign, n_runs: int) -> str:
    lines = []
    if c.description:
        lines += [c.description, ""]
    lines += [f"{n_runs} runs: {len(c.scenarios)} scenario(s) x {len(c.variants)} variants x "
              f"{len(c.seeds)} seeds ({seed_text(c.seeds)}); refinement "
              f"{'on' if c.refine else 'off'}.", "",
              "| variant | algorithm | parameters (scenario's unless given) |", "|---|---|---|"]
    for v in c.variants:
        sc = next(iter(c.scenarios.values()))
        p = variant_scenario(sc, v, c.refine).algorithms.params(v.algorithm)
        shown = ", ".join(f"{k}={x}" for k, x in p.kwargs().items())
        lines.append(f"| {v.name} | {v.algorithm} | {shown} |")
    return "\n".join(lines)

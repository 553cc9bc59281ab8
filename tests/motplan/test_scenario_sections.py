"""The scenario's typed sections (:mod:`motplan.scenario`): ``[algorithms]``, ``[refine]``,
``[codegen]`` and ``[collision]`` are frozen dataclasses built when the file is read;
:meth:`RefineSection.options` is the refinement stage's options (what
``motplan.runner.refine_options`` built from the ``refine`` dict before); a profile
gives the defaults and the file's keys override them."""
from __future__ import annotations

import dataclasses
import json
import pickle

import pytest

from motplan.campaign_spec import ALGORITHM_PARAMS
from motplan.errors import UserError
from motplan.scenario import (AlgorithmsSection, CodegenSection, CollisionSection, MODEParams,
                              NSGA2Params, RefineSection, StopSection, load_scenario,
                              scenario_from_dict)
from refine.stage import RefineOptions

START = {"task": {"start": [0.1] * 6, "goal": [0.2] * 6}}


def _sections(sc):
    a = sc.algorithms
    return [a, a.nsga2, a.mode, a.stop, sc.refine, sc.codegen, sc.collision]


@pytest.mark.parametrize("profile", ["default", "paper"])
def test_sections_are_frozen_dataclasses(profile):
    sc = load_scenario(None, profile=profile)
    kinds = (AlgorithmsSection, NSGA2Params, MODEParams, StopSection, RefineSection,
             CodegenSection, CollisionSection)
    for section, kind in zip(_sections(sc), kinds):
        assert type(section) is kind
        assert dataclasses.is_dataclass(section) and section.__dataclass_params__.frozen
        name = dataclasses.fields(section)[0].name
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(section, name, getattr(section, name))
        hash(section)  # no mutable field (ipopt: a tuple of pairs)
    again = pickle.loads(pickle.dumps(sc))
    assert again == sc and _sections(again) == _sections(sc)


def test_the_algorithm_tables_are_the_algorithms_keywords():
    """The parameter tables' fields are the campaign spec's variant keys, and ``kwargs``
    leaves out the unset ``mutation_prob`` (evolution.NSGA2's own 1 / n_var)."""
    for name, kind in (("nsga2", NSGA2Params), ("mode", MODEParams)):
        assert tuple(f.name for f in dataclasses.fields(kind)) == ALGORITHM_PARAMS[name]
    sc = load_scenario(None)
    assert sc.algorithms.params("nsga2") is sc.algorithms.nsga2
    assert sc.algorithms.params("mode") is sc.algorithms.mode
    with pytest.raises(KeyError):
        sc.algorithms.params("run")
    assert sc.algorithms.nsga2.mutation_prob is None
    assert "mutation_prob" not in sc.algorithms.nsga2.kwargs()
    from motplan.search import _algorithm
    alg = _algorithm("mode", sc.algorithms.mode)
    assert (alg.pop_size, alg.default_n_gen, alg.CR, alg.F, alg.stop_when_all_rank1) == \
        (500, 400, 0.9, 0.5, False)


def test_refine_options_of_the_builtin_task_by_hand():
    """RefineSection.options for both profiles of the built-in paper task, field by field
    against values worked out by hand from motplan/profiles.py (``polish``) and
    motplan/data/puma560_paper.toml (what runner.refine_options gave from the dict):
    objective, weights, friction_eps, compile from the file's [refine], margin from its
    collision.margin, max_iter the profile's polish max_iter (default 60, paper 200),
    segments the profile's segments_factor x trajectory.segments (default 2 x 8 = 16,
    paper None: the search's own), the rest RefineOptions' defaults (enabled is not
    passed on: the runner decides)."""
    common = {"enabled": True, "objective": "fuzzy", "weights": (1.0,) * 6, "reference": None,
              "friction_eps": 0.01, "margin": 0.01, "ipopt": {}, "compile": False,
              "expand": True, "hessian": "points", "exchange_rounds": 6, "slots": 16}
    expected = {"default": {**common, "max_iter": 60, "segments": 16, "threads": 3},
                "paper": {**common, "max_iter": 200, "segments": None, "threads": 3}}
    # and the runner's own keys: polish members, minimum-time starts, ends, the picks' cap
    runner_keys = {"default": (6, 2, False, 200), "paper": (0, 0, False, 200)}
    for profile, want in expected.items():
        section = load_scenario(None, profile=profile).refine
        opts = section.options(3)
        assert type(opts) is RefineOptions
        got = {f.name: getattr(opts, f.name) for f in dataclasses.fields(RefineOptions)}
        assert got == want, profile
        assert type(opts.ipopt) is dict and opts.ipopt is not section.options(3).ipopt
        assert (section.polish, section.min_time_starts, section.ends,
                section.pick_max_iter) == runner_keys[profile], profile
    assert load_scenario(None).refine.options().threads == 1


def _old_refine_options(cfg, threads=1):
    """motplan.runner.refine_options as it was (on the ``refine`` dict), verbatim."""
    cfg = dict(cfg or {})
    keep = {k: cfg[k] for k in ("objective", "weights", "reference", "max_iter",
                                "friction_eps", "margin", "compile", "expand", "ipopt",
                                "segments")
            if cfg.get(k) is not None}
    for k in ("weights", "reference"):
        if k in keep:
            keep[k] = tuple(keep[k])
    return RefineOptions(**keep, threads=threads)


def test_refine_options_are_what_the_dict_gave():
    """Every [refine] key set, and none: the options equal those of the old dict path
    (the dict being the section's fields, ipopt as a table)."""
    full = {**START, "collision": {"margin": 0.03},
            "refine": {"objective": "chebyshev", "weights": [1, 2, 0, 0, 1, 1],
                       "reference": [4.0, 1e3, 0, 1e-3, 1e-3, 0.1], "max_iter": 17,
                       "pick_max_iter": 19, "friction_eps": 0.02, "compile": True,
                       "expand": False, "polish": 3, "min_time_starts": 1, "ends": True,
                       "segments": 24, "ipopt": {"tol": 1e-7, "print_level": 2,
                                                 "mu_strategy": "adaptive"}}}
    for data in (START, full):
        for profile in ("default", "paper"):
            section = scenario_from_dict(data, profile=profile).refine
            as_dict = {**dataclasses.asdict(section), "ipopt": dict(section.ipopt)}
            assert section.options(2) == _old_refine_options(as_dict, 2)
    opts = scenario_from_dict(full).refine.options()
    assert opts.ipopt == {"tol": 1e-7, "print_level": 2, "mu_strategy": "adaptive"}
    assert list(opts.ipopt) == ["tol", "print_level", "mu_strategy"]  # the file's order
    assert (opts.objective, opts.weights, opts.margin, opts.segments) == \
        ("chebyshev", (1.0, 2.0, 0.0, 0.0, 1.0, 1.0), 0.03, 24)


def test_the_files_keys_override_the_profile():
    """Explicit keys win over the profile (the file's ``algorithms.profile`` or
    ``--profile``); the keys left out are the profile's (motplan/profiles.py)."""
    data = {**START,
            "algorithms": {"profile": "default", "seeds": False, "nsga2": {"pop_size": 40},
                           "mode": {"CR": 0.7}, "stop": {"window": 20}},
            "trajectory": {"segments": 6},
            "refine": {"max_iter": 33, "polish": 1, "ends": True, "segments": 12}}
    for profile in (None, "paper"):  # the file's default profile, then --profile paper
        sc = scenario_from_dict(json.loads(json.dumps(data)), profile=profile)
        a, r = sc.algorithms, sc.refine
        assert a.profile == (profile or "default")
        assert (a.seeds, a.nsga2.pop_size, a.mode.CR, a.stop.window) == (False, 40, 0.7, 20)
        assert (r.max_iter, r.polish, r.ends, r.segments) == (33, 1, True, 12)
        assert sc.task.trajectory.segments == 6
        assert r.options().max_iter == 33 and r.options().segments == 12
        # not set in the file: the profile's
        if profile == "paper":
            assert (a.nsga2.n_gen, a.nsga2.crossover_prob, a.mode.stop_when_all_rank1) == \
                (100, 0.6, True)
            assert (a.stop.hv_stagnation, r.min_time_starts, r.pick_max_iter) == (False, 0, 200)
            assert a.stop.rule(1) is None
        else:
            assert (a.nsga2.n_gen, a.nsga2.crossover_prob, a.mode.stop_when_all_rank1) == \
                (400, 0.9, False)
            assert (a.stop.hv_stagnation, r.min_time_starts, r.pick_max_iter) == (True, 2, 200)
            rule = a.stop.rule(5)
            assert (rule.window, rule.tol, rule.min_gen, rule.samples) == (20, 0.002, 20, 4000)
    # the profile's refinement spans follow the file's trajectory.segments
    assert scenario_from_dict({**START, "trajectory": {"segments": 6}}).refine.segments == 12


def test_codegen_and_collision_sections():
    sc = scenario_from_dict({**START, "codegen": {"flags": ["-O2"], "compiler": "cc"},
                             "collision": {"points": "arm", "margin": 0.02}})
    assert sc.codegen == CodegenSection(flags=("-O2", "-fPIC", "-shared",
                                               "-fno-semantic-interposition"), compiler="cc")
    assert sc.raw["codegen"] == {"flags": list(sc.codegen.flags), "compiler": "cc"}
    assert sc.collision == CollisionSection(points="arm", margin=0.02, allow_ends_inside=False,
                                            constraint=True)
    assert sc.refine.margin == sc.collision.margin and sc.task.collision_points == "arm"
    # the clearance is a constraint of the default profile, not of the paper's; the file decides
    paper = scenario_from_dict({**START, "algorithms": {"profile": "paper"}})
    off = scenario_from_dict({**START, "collision": {"constraint": False}})
    assert not paper.collision.constraint and not off.collision.constraint
    assert paper.task.clearance is None and off.task.clearance is None


def test_clearance_margins_of_the_paper_task():
    """The built-in task's start and goal lie inside prism 2's sphere (verify measures the
    start 0.617 m deep), so prism 2 is left to z3; prism 1 and the wall keep the margin,
    as constraints named after them."""
    sc = load_scenario(None)
    assert sc.task.clearance == (("prism1", 0.01), ("prism2", None), ("wall", 0.01))
    assert sc.problem(compiled=False).constraint_names[-2:] == ("clear_prism1", "clear_wall")
    half = scenario_from_dict({**sc.raw, "collision": {**sc.raw["collision"], "margin": 5.0}})
    from symbolic.preflight import end_clearances
    cl = end_clearances(sc.task)
    assert cl[1] < 0 < cl[0] < 5.0  # a margin the ends lack is halved to theirs
    assert half.task.clearance[0][1] == pytest.approx(cl[0] / 2) and half.task.clearance[1][1] is None


def test_collision_radii_and_spacing_keys():
    sc = scenario_from_dict({**START, "collision": {"points": "arm", "tool_radius": 0.05,
                                                    "link_radius": 0.04, "spacing": 0.1}})
    t = sc.task
    assert (t.tool_radius, t.link_radius, t.link_spacing) == (0.05, 0.04, 0.1)
    assert scenario_from_dict(sc.raw, "echo") == sc  # the echo reads back
    with pytest.raises(UserError, match=r"collision.link_radius.*only used with points = \"arm\""):
        scenario_from_dict({**START, "collision": {"link_radius": 0.04}})
    with pytest.raises(UserError, match=r"collision.spacing"):
        scenario_from_dict({**START, "collision": {"points": "arm", "spacing": 0.0}})

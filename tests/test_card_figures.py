"""The figures that define each current bar task, as its env card reports them, on its evaluation seeds.

* **Floors**, every one of ``experiments/bar_floors.py`` (the card's command): zero and random
  actions, every policy of the constant-action grid and of the open-loop schedules, and
  `random_skills` at the card's settings (the shipped skills every 10 steps) and at the hierarchy
  recipe's (`baselines.random_skills.compare_config`: the arm's object-aware skills every 5
  steps), plus the arm's best floor (the shipped `arm` skills every 5 steps, three skill seeds).
* **Need-two**, by the planners the card reports (``experiments/bar_planner.py``'s
  `make_planner`, with its command's arguments): the pair succeeds, and every lone strategy fails.

CI runs a stated subset of the 20 evaluation seeds (`CI_SEEDS`, also in each card); ``python -m
pytest -m benchmark tests/test_card_figures.py`` runs the same checks on all 20 (the card's own
figures; about an hour on 2 cores, most of it the lone ants' planners). Episodes run two at a time,
each thread on its own env (MuJoCo releases the GIL in ``mj_step``), so the figures are those of
one episode at a time.

Bounds: a floor or a lone strategy may succeed (once, or at the end: termination is off) in at most
`FLOOR_LIMIT` of its episodes, rounded down (one of the 20; none of a smaller subset); the card's
figures are all 0.00 but the arm's best floor, whose three skill seeds together may land at most
its card count plus one episode (a CPU's last bits may flip one chaotic episode). The pair's
planner must succeed in every CI episode (its card: 19 of 20, the failure not among CI's seeds).
"""

from __future__ import annotations

import importlib.util
import math
import sys
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from baselines.run.evaluation import eval_seeds

REPO = Path(__file__).resolve().parent.parent
EVAL_SEEDS = eval_seeds(20)
#: The issue's bound on a floor's or a lone robot's success rate.
FLOOR_LIMIT = 0.05
#: The seeds CI runs, by check (the benchmark mark runs each on all 20). The floors that cost one
#: episode per seed (zero, random, random_skills) run on all 20 in CI; each grid policy on the first
#: few; the planners on the seeds below (the pair's card failure, 1000015, is not among them).
CI_SEEDS = {
    "cheap floors": EVAL_SEEDS,
    "ant grid floors": EVAL_SEEDS[:3],
    "arm grid floors": EVAL_SEEDS[:5],
    "arm pair": EVAL_SEEDS[:5],
    "ant pair": EVAL_SEEDS[:5],
    "arm lone": EVAL_SEEDS[:3],
    "ant lone": EVAL_SEEDS[:1],
}
#: The lone ants' strategies CI runs (on `CI_SEEDS`["ant lone"]): each ant at its own post, the
#: cheapest two (a lone ant's planner costs 1-3 minutes an episode on 2 cores); walking and at the
#: centre run under the benchmark mark only.
CI_LONE_ANT_SPOTS = ("end",)
ANT, ARM = "two_ant_bar_push_v2", "two_manipulator_bar_push_v2"


def _experiment(name: str):
    """An ``experiments/`` script as a module (``bar_floors`` imports its sibling ``bar_planner``)."""
    if name not in sys.modules:
        sys.path.insert(0, str(REPO / "experiments"))
        spec = importlib.util.spec_from_file_location(name, REPO / "experiments" / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


floors = _experiment("bar_floors")
planners = _experiment("bar_planner")


def _seed_sets(check: str) -> list:
    """``CI_SEEDS[check]``, and all 20 evaluation seeds under the benchmark mark where CI runs fewer."""
    ci = CI_SEEDS[check]
    sets = [pytest.param(ci, id=f"ci{len(ci)}")]
    if len(ci) < len(EVAL_SEEDS):
        sets.append(pytest.param(EVAL_SEEDS, id="all20", marks=pytest.mark.benchmark))
    return sets


def _in_threads(run_one, seeds, make_env):
    """``run_one(env, seed)`` for every seed, two threads, each with its own ``make_env()``."""
    local = threading.local()
    envs = []

    def work(seed):
        if not hasattr(local, "env"):
            local.env = make_env()
            envs.append(local.env)
        return run_one(local.env, seed)

    try:
        with ThreadPoolExecutor(max_workers=2) as pool:
            return list(pool.map(work, seeds))
    finally:
        for env in envs:
            env.close()


def _allowed(episodes: int) -> int:
    """How many successful episodes a check allows: the issue's bound as whole episodes, rounded
    down."""
    return math.floor(FLOOR_LIMIT * episodes + 1e-9)


def _floor_outcomes(task: str, policy, seeds) -> list[dict]:
    def run_one(env, seed):
        start = {}
        actions = policy(seed)

        def act(env, actions=actions, start=start):
            start.setdefault("pose", env.bar_pose())
            return actions(env)

        info = floors.run_episode(env, seed=seed, actions=act)
        return {"once": bool(info["success_once"]), "end": bool(info["is_success"]),
                "moved": floors.bar_moved(start["pose"], env.bar_pose())}

    return _in_threads(run_one, seeds, lambda: planners.make_task(task, {}))


def _grid(task: str) -> list[tuple[str, object]]:
    if task == ANT:
        return [*floors.ant_constant_grid(), *floors.ant_schedules(gate=True)]
    return [*floors.constant_grid(), *floors.schedules()]


CHEAP_FLOORS = [(task, name, policy) for task in (ANT, ARM)
                for name, policy in (("zero actions", lambda _seed: floors.zero_actions),
                                     ("random actions", floors.random_actions))]
GRID_FLOORS = [(task, name, policy) for task in (ANT, ARM) for name, policy in _grid(task)]


@pytest.mark.parametrize("task, name, policy", CHEAP_FLOORS, ids=[f"{t}:{n}" for t, n, _ in CHEAP_FLOORS])
def test_a_floor_that_looks_at_nothing_fails(task, name, policy):
    runs = _floor_outcomes(task, policy, CI_SEEDS["cheap floors"])
    for key in ("once", "end"):
        assert sum(r[key] for r in runs) <= _allowed(len(runs)), (task, name, key, runs)


def _grid_cases() -> list:
    return [pytest.param(task, name, policy, seeds.values[0], id=f"{task}:{name}:{seeds.id}",
                         marks=seeds.marks)
            for task, name, policy in GRID_FLOORS
            for seeds in _seed_sets("ant grid floors" if task == ANT else "arm grid floors")]


@pytest.mark.parametrize("task, name, policy, seeds", _grid_cases())
def test_every_grid_floor_fails(task, name, policy, seeds):
    """The cards' constant actions (the ants' 24, none reaching the gate; the arms' 54) and open-loop
    schedules (the ants' 20, the arms' 30)."""
    runs = _floor_outcomes(task, policy, seeds)
    for key in ("once", "end"):
        assert sum(r[key] for r in runs) <= _allowed(len(runs)), (name, key)


def _recipe(task: str) -> dict:
    from baselines.hier_her import HierHerConfig

    recipe = HierHerConfig.for_task(task)
    return {"primitives": recipe.primitives, "skill_interval": recipe.skill_interval,
            "action_scale": recipe.action_scale}


#: `random_skills` as the card runs it (the shipped skills every 10 steps, skill seed 0), as the
#: comparison runs it (the hierarchy's recipe for the task), and the arm's best floor (the shipped
#: `arm` skills every 5 steps, skill seeds 0-2: 0.10, 0.05, 0.00 on the AMD EPYC, 3 of 60).
RANDOM_SKILLS = {
    f"{ANT} card": (ANT, {}, (0,), 0),
    f"{ARM} card": (ARM, {}, (0,), 0),
    f"{ARM} recipe": (ARM, "recipe", (0,), 0),
    f"{ARM} arm every 5 steps": (ARM, {"primitives": "arm", "skill_interval": 5}, (0, 1, 2), 3),
}


def test_the_ant_recipes_random_skills_are_the_cards():
    """The ant gate's hierarchy recipe draws the shipped skills every 10 steps at the ant's scale:
    the card's `random_skills` row is the comparison's, so it runs once."""
    from coopskill_envs.robots.ant import SPEC

    assert _recipe(ANT) == {"primitives": "shipped", "skill_interval": 10, "action_scale": None}
    assert SPEC.action_scale == 0.6


@pytest.mark.parametrize("case", sorted(RANDOM_SKILLS))
def test_random_skills_fail(case):
    task, settings, skill_seeds, card_count = RANDOM_SKILLS[case]
    settings = _recipe(task) if settings == "recipe" else settings
    seeds = CI_SEEDS["cheap floors"]
    results = [floors.random_skills_floor(task, {}, seeds, skill_seed=s, **settings) for s in skill_seeds]
    episodes = len(seeds) * len(skill_seeds)
    allowed = max(_allowed(episodes), card_count + 1) if card_count else _allowed(episodes)
    for key in ("success_once", "success_at_end"):
        successes = round(sum(getattr(r, key) for r in results) * len(seeds))
        assert successes <= allowed, (case, key, results)
    assert np.mean([r.moved for r in results]) > 0.5, results  # they do move the object


# --- need-two, by the planners of the cards -----------------------------------------------------
#: The planners each card reports, as ``experiments/bar_planner.py`` arguments: the pair at the
#: card's reference scale, and every lone strategy.
PAIR_PLANNERS = {
    ARM: {"robots": "both"},
    ANT: {"robots": "both", "action_scale": 0.6},
}
LONE_PLANNERS = {
    ARM: [{"robots": r, "beam": 0} for r in ("0", "1")],
    ANT: [{"robots": r, "spot": spot, "amplitudes": [0.6, 1.0]}
          for spot in ("walk", "centre", "end") for r in ("0", "1")],
}


def _planner_outcomes(task: str, arguments: dict, seeds) -> list:
    arguments = dict(arguments)
    if arguments.get("spot") == "end":  # each ant at its own post
        arguments["spot"] = f"end{arguments['robots']}"
    config = planners.PlannerConfig(task=task, **arguments)

    def run_one(env, seed):
        planner, _ = planners.make_planner(env, config)
        result = planner.run_episode(seed=seed)
        assert not env.data.xfrc_applied.any()  # the robots' own actuators only
        return result

    return _in_threads(run_one, seeds, lambda: planners.make_task(task, {}))


@pytest.mark.parametrize("seeds", _seed_sets("arm pair"))
def test_two_arms_planner_succeeds(seeds):
    results = _planner_outcomes(ARM, PAIR_PLANNERS[ARM], seeds)
    assert sum(r.success for r in results) >= len(results) - (len(results) == len(EVAL_SEEDS)), \
        [r.info["bar_distance"] for r in results]
    assert all(min(r.info["contact_impulse_shares"]) > 0.2 for r in results if r.success)  # both pushed
    assert all(r.simulated_steps > 0 for r in results)


@pytest.mark.parametrize("seeds", _seed_sets("ant pair"))
def test_two_ants_planner_succeeds(seeds):
    results = _planner_outcomes(ANT, PAIR_PLANNERS[ANT], seeds)
    assert sum(r.success for r in results) >= len(results) - (len(results) == len(EVAL_SEEDS)), \
        [r.info["bar_distance"] for r in results]
    assert all(min(r.info["contact_impulse_shares"]) > 0.3 for r in results if r.success)


def _lone_cases() -> list:
    cases = []
    for task in (ARM, ANT):
        for arguments in LONE_PLANNERS[task]:
            in_ci = task == ARM or arguments["spot"] in CI_LONE_ANT_SPOTS
            sets = _seed_sets("arm lone" if task == ARM else "ant lone") if in_ci else [
                pytest.param(EVAL_SEEDS, id="all20", marks=pytest.mark.benchmark)]
            cases += [pytest.param(task, arguments, seeds.values[0], id=f"{task}:{arguments}:{seeds.id}",
                                   marks=seeds.marks) for seeds in sets]
    return cases


@pytest.mark.parametrize("task, arguments, seeds", _lone_cases())
def test_a_lone_robots_planner_fails(task, arguments, seeds):
    results = _planner_outcomes(task, arguments, seeds)
    for key in ("success_once", "success"):
        assert sum(getattr(r, key) for r in results) <= _allowed(len(results)), (task, arguments, key)
    lone = int(arguments["robots"])
    assert all(r.info["contact_impulse_shares"][1 - lone] < 0.5 for r in results)

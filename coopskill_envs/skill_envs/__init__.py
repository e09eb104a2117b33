"""Single-robot, reward-free envs in which each robot's skill primitives are learnt.

Each is a `gymnasium.Env` whose observation is exactly its robot's proprioception (the first part
of that robot's per-agent observation in the multi-agent tasks; the arm's env can append its box's
features, ``observe_object=True``, see `coopskill_envs.robots.object_features`) and which says what
skill discovery should look at through ``skill_input()`` / ``info["skill_input"]``. Each runs on
the task loop: its ``task`` is a one-robot, reward-free `MultiRobotEnv`
(`coopskill_envs.core.skill_env.NullTask`), so reset, action validation, the instability check
and rendering are those of every task. Their ids, entry points and time limits are written out
here, as Gymnasium lists its own envs, so that registering them (at ``import coopskill_envs``)
imports no robot module, nor MuJoCo: the robot's module loads when its env is made. They are
those of each robot's `RobotSpec` (``tests/test_robot_specs.py`` checks it, and names the line a
new robot kind adds here).

This package holds only the registration; the base class every skill env shares is
`coopskill_envs.core.skill_env.SingleRobotSkillEnv`, below the robots that use it. Each
skill env is defined in its robot's module, beside the robot and its ``SPEC`` (the ant's
`coopskill_envs.robots.ant.AntSkillEnv`, the arm's `coopskill_envs.robots.fetch.ArmSkillEnv`).
"""

from __future__ import annotations

import gymnasium

#: Registered ids -> (entry point, time limit in env steps), one per robot kind: each its
#: `RobotSpec`'s ``skill_env_id``, ``skill_env_entry_point`` and ``skill_env_max_steps``.
SKILL_ENVS = {
    "coopskill/AntSkill-v0": ("coopskill_envs.robots.ant:AntSkillEnv", 200),
    "coopskill/ArmSkill-v0": ("coopskill_envs.robots.fetch:ArmSkillEnv", 200),
    "coopskill/JacoSkill-v0": ("coopskill_envs.robots.jaco:JacoSkillEnv", 200),
}


def register_skill_envs() -> None:
    """Register every skill env with Gymnasium (idempotent)."""
    for env_id, (entry_point, max_episode_steps) in SKILL_ENVS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=entry_point, max_episode_steps=max_episode_steps)


__all__ = ["SKILL_ENVS", "register_skill_envs"]

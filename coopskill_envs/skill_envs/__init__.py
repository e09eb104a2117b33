"""Single-robot, reward-free envs in which each robot's skill primitives are learnt.

Each is a `gymnasium.Env` whose observation is exactly its robot's proprioception (the first part
of that robot's per-agent observation in the multi-agent tasks; the arm's env can append its box's
features, ``observe_object=True``, see `coopskill_envs.robots.object_features`) and which says what
skill discovery should look at through ``skill_input()`` / ``info["skill_input"]``. Each runs on
the task loop: its ``task`` is a one-robot, reward-free `MultiRobotEnv`
(`coopskill_envs.core.skill_env.NullTask`), so reset, action validation, the instability check
and rendering are those of every task. Their ids, entry points and time limits are read from the
robot specs (`coopskill_envs.robots.robot_specs`).

This package holds only the registration; the base class every skill env shares is
`coopskill_envs.core.skill_env.SingleRobotSkillEnv`, below the robots that use it. Each
skill env is defined in its robot's module, beside the robot and its ``SPEC`` (the ant's
`coopskill_envs.robots.ant.AntSkillEnv`, the arm's `coopskill_envs.robots.fetch.ArmSkillEnv`).
"""

from __future__ import annotations

import gymnasium

from coopskill_envs.robots import robot_specs

#: Registered ids -> (entry point, time limit in env steps), one per robot kind.
SKILL_ENVS = {
    spec.skill_env_id: (spec.skill_env_entry_point, spec.skill_env_max_steps)
    for spec in robot_specs().values()
}


def register_skill_envs() -> None:
    """Register every skill env with Gymnasium (idempotent)."""
    for env_id, (entry_point, max_episode_steps) in SKILL_ENVS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=entry_point, max_episode_steps=max_episode_steps)


__all__ = ["SKILL_ENVS", "register_skill_envs"]

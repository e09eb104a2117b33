"""The tasks wrapped for the trainers: what SB3 and the run layer step.

* :mod:`baselines.envs.goal_env`: `TaskGoalEnv` (a task's joint action as one goal-conditioned
  Gymnasium env for HER) and `JointActionGoalEnv`.
* :mod:`baselines.envs.hierarchy`: `SkillHierarchyEnv`, a task driven through frozen skill
  primitives: the meta policy's action is one latent skill per robot every ``skill_interval`` steps.
* :mod:`baselines.envs.vector_sb3`: `BatchedVecEnv`, the batched tasks as a Stable-Baselines3 `VecEnv`.
* :mod:`baselines.envs.env_process`: `EnvProcess`, the training env stepped in a second process.

They import the run layer (:mod:`baselines.run`) and nothing above it.
"""

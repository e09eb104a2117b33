"""The PPO trainer on TorchRL's multi-agent modules, shared by ``mappo`` and ``ippo``
(:mod:`baselines.ppo.torchrl_ppo`): they differ only in the critic's input."""

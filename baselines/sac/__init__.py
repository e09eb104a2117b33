"""The SAC parts of the off-policy methods (``hier_her``, ``flat_her``).

* :mod:`baselines.sac.sac_her`: the shared trainer, SB3's SAC (or sb3-contrib's TQC) with
  `HerReplayBuffer` on a goal env, its config, evaluation, checkpoints and ``--model``.
* :mod:`baselines.sac.her`: the HER buffer that relabels with goals the episode did not reach.
* :mod:`baselines.sac.fused_sac`, :mod:`baselines.sac.lean_updates`,
  :mod:`baselines.sac.precision`: the fast paths of its updates (one graph for the losses, a lean
  actor step, bf16 on AMX), each checked against SB3's plain update in the tests.
"""

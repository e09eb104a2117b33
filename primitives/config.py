"""The trainer's configuration: one dataclass, every field documented with its unit or range."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

from coopskill_envs.core.checks import (
    check_finite,
    check_non_negative,
    check_positive,
    check_range,
    check_seed,
)
from coopskill_envs.core.files import run_folder
from coopskill_envs.core.robot_spec import START_HEADING_FRAME, check_frame
from primitives.objectives import OBJECTIVES

#: The skill objectives, one module each in `primitives.objectives`.
ALGOS = tuple(OBJECTIVES)
#: Config fields that are arguments of the skill env (`RobotSpec.skill_env_options`), and the
#: check of each value (the skill env's own).
SKILL_ENV_OPTION_CHECKS = {"start_heading": check_finite, "start_heading_range": check_range,
                           "frame": check_frame, "object_bearing_range": check_range,
                           "object_friction": check_non_negative, "object_mass": check_positive,
                           "object_distance": check_positive}
#: Config fields renamed, old -> new (docs/index.md "Command-line vocabulary"): the one migration of
#: a config saved in an older checkpoint (`TrainConfig.from_dict`).
RENAMED_FIELDS = {"lr": "learning_rate", "episode_length": "max_cycles", "discount": "gamma"}
#: Fields of older checkpoints' configs that are gone, with the value that needs no conversion.
RETIRED_FIELDS = {"run_dir": ""}


@dataclass
class TrainConfig:
    """Everything a skill-discovery run depends on; saved in every checkpoint."""

    robot: str = "ant"
    """Which robot's skill env to train in: a key of `primitives.robots.ROBOTS` ("ant", "arm")."""
    algo: str = "metra"
    """Skill objective: "metra" (Eq. 4 of METRA), "metra_diayn" (METRA + diayn_alpha * DIAYN), "diayn",
    "metra_speed" (METRA's phi, SAC's reward -1/2 ||dphi - z||^2: skills in the unit ball, whose
    length is the speed)."""
    seed: int = 0
    """Seed of every generator of the run (envs, skills, network init, minibatches); any int >= 0."""
    skill_dim: int = 2
    """Dimension D of the continuous skill z, drawn uniformly on the unit sphere S^(D-1) (in the
    unit ball for "metra_speed"); >= 2."""
    skill_input: str | None = None
    """What phi / the discriminator see; None = the env's default ("xy" ant, "box" arm)."""
    observe_object: bool = False
    """Give the policy the object's 6 features after the proprioception (the skill env's
    ``observe_object``; robots whose spec has ``object_observation``, the arm)."""
    start_heading: float | None = None
    """Which way the robot faces at the start, radians about the vertical (0: +x); None = the skill
    env's default (the ant: 0). The bar tasks' ants face +y (pi / 2): a primitive whose object
    features and skills are in the world frame is learnt for the heading it will push in. Robots
    whose skill env has the argument (the ant); finite."""
    start_heading_range: tuple[float, float] | None = None
    """Draw the start heading per episode, uniformly in (low, high), radians (e.g. ``-3.1416 3.1416``,
    the whole circle), the whole start (the object too) turned with it; None = always
    ``start_heading``. Robots whose skill env has the argument (the ant)."""
    frame: str | None = None
    """What frame the policy's observation and the skill input are in: "world", or
    "start_heading", seen from the robot's heading at the episode's start, so that a skill means
    the same whichever way the robot faces (the hierarchy turns the task's observations the same
    way at each skill choice); None = the skill env's default ("world"). Recorded in the policy
    file. Robots whose spec has ``heading_frame`` (the ant); not with ``skill_switch_every``."""
    object_bearing_range: tuple[float, float] | None = None
    """Where the object's start is drawn, radians (low, high) of its bearing from the robot (0:
    where it faces, ``start_heading``); None = the skill env's default (the ant: (-0.5, 0.5), the
    sled ahead). Robots whose skill env has the argument (the ant), with ``observe_object``; e.g.
    ``-3.1416 3.1416`` for the whole circle, where pushing the sled back means walking round it."""
    object_friction: float | None = None
    """The object's floor friction coefficient (its dry friction over its weight); None = the skill
    env's default (the ant's sled: 0.0255, 1.25 N on its 5 kg; the task's sled needs 3.75 N from
    each ant, 0.0765 here). Robots whose skill env has the argument, with ``observe_object``; >= 0."""
    object_mass: float | None = None
    """The object's mass, kg; None = the skill env's default (the ant's sled: 5 kg). Its dry
    friction scales with it: 15 kg at the default coefficient is half the task's 30 kg sled and
    its 7.5 N, what one of two ants must push. As ``object_friction``; > 0."""
    object_distance: float | None = None
    """How far the object's centre starts from the robot's, m; None = the skill env's default (the
    ant's sled: 1.5, its near face 1.2 m from the torso; the gate's posts in `two_ant_bar_push_v2`
    stand about 2.25 m ahead of the ants). As ``object_friction``; > 0, and the env refuses a
    start within the robot's reach."""
    init_policy: str | None = None
    """A policy file (``policy.pt`` or a shipped name, e.g. "ant") whose weights the new run's
    policy starts from; its observation must be the first entries of this run's (e.g. the
    proprioception of an object-aware run), and the first layer's rows for the inputs it never
    saw (the object's features) start at zero, so that the run starts acting as that primitive.
    The critics and the objective's networks start afresh. Used only when a run starts."""
    num_envs: int = 8
    """Episodes collected per epoch, one per env copy, each with its own z; >= 1."""
    max_cycles: int = 200
    """Env steps per episode (the coverage metric's rollout length); >= 2."""
    terminate_on_flip: bool = False
    """End a robot's episode when it falls over (the ant on its back) as a terminal transition,
    without bootstrapping, and start a fresh one, so that SAC learns to stay upright: without it
    the first shipped METRA ant flipped in 10 of 16 rollouts of 500 steps. Ant only."""
    skill_switch_every: int = 0
    """Env steps between fresh skills inside an episode; 0 = one skill per episode (METRA's way).
    The hierarchy switches skills every few steps, and primitives that never saw a switch tend to
    flip the ant when asked to turn at speed; >= 0."""
    epochs: int = 1000
    """Epochs to train; an epoch = num_envs episodes collected, then updates_per_epoch updates."""
    updates_per_epoch: int = 400
    """Gradient steps (all networks at once) per epoch; >= 0."""
    batch_size: int = 256
    """Transitions per gradient step; >= 1."""
    hidden_size: int = 256
    """Width of every hidden layer of the policy and the twin critics; >= 1."""
    hidden_layers: int = 2
    """Hidden layers per network; >= 1."""
    skill_hidden_size: int = 128
    """Hidden width of phi and the discriminator (their input is small: x-y, object positions); >= 1."""
    buffer_size: int = 1_000_000
    """Replay capacity in transitions (a ring buffer); >= batch_size."""
    learning_rate: float = 3e-4
    """Adam learning rate of the policy, the critics and the SAC temperature; > 0."""
    phi_lr: float = 1e-4
    """Adam learning rate of phi, the dual variable lambda and the discriminator (METRA's 1e-4); > 0."""
    gamma: float = 0.99
    """SAC's discount per env step, in [0, 1)."""
    tau: float = 0.005
    """Polyak rate of the target critics per gradient step, in (0, 1]."""
    actor_warmup_updates: int = 0
    """Gradient steps at the start of a run in which the policy and the temperature stay as they
    are (their gradients are dropped) while the critics and the objective's networks learn, on
    the data of the policy the run starts with (e.g. ``init_policy``), before the actor follows
    the critics; >= 0."""
    init_alpha: float = 0.1
    """Initial SAC temperature (entropy weight), > 0; tuned automatically afterwards."""
    target_entropy: float | None = None
    """SAC's target policy entropy in nats; None = -action_dim."""
    dual_lambda_init: float = 30.0
    """Initial dual variable lambda of the temporal-distance constraint (METRA's 30); > 0."""
    dual_slack: float = 1e-3
    """Slack epsilon of the constraint: the penalty min(1 - ||dphi||^2, epsilon) (METRA's 1e-3); > 0."""
    diayn_alpha: float = 0.1
    """Weight of alpha * (log q(z|s') - log p(z)) in the skill reward for "metra_diayn"; >= 0."""
    diayn_kappa: float = 4.0
    """Concentration of the von Mises-Fisher discriminator q(z|s') on the unit sphere; > 0."""
    skill_zero_share: float = 0.1
    """For "metra_speed": the share of skill draws (episodes, or intervals with
    skill_switch_every) whose z is exactly 0, the skill that holds still; the others have a
    length uniform on [0, 1]. In [0, 1); the other objectives draw unit skills and ignore it."""
    checkpoint_every: int = 32_000
    """Env steps between atomic checkpoints, taken at the end of the epoch that reaches each (and at
    the last epoch); >= 1 (the default: every 20 epochs of 8 x 200 steps)."""
    eval_freq: int = 40_000
    """Env steps between coverage evaluations logged to tensorboard, at the end of the epoch that
    reaches each; 0 = never (the default: every 25 epochs of 8 x 200 steps)."""
    checkpoint_buffer: bool = True
    """Store the replay buffer in checkpoints, so that --resume continues exactly (else refilled)."""
    compile: bool = False
    """Run the loss computation through torch.compile (see docs/benchmarks.md for its effect)."""
    bf16: Literal["auto", "on", "off"] = "off"
    """Gradient steps in bf16 autocast: "auto" (on where the CPU has bf16 units: AMX or
    avx512_bf16), "on", "off" (see primitives.precision; fp32 weights and losses either way). Off by
    default: in two seeds of 20 epochs bf16 reached a lower coverage (docs/benchmarks.md), and fp32
    runs do not depend on the CPU."""
    device: Literal["auto", "cpu", "cuda"] = "auto"
    """Where the networks and updates run: "auto" (cuda if torch sees a GPU), "cpu", "cuda"."""
    threads: int = 1
    """torch threads for the updates (acting uses 1); >= 1; on a busy 2-core box 2 was 2.4x slower."""
    out: str = "runs"
    """The folder the run's folder goes under, as every command's --out: checkpoints, the policy
    and tensorboard events go to out/<algo>/<robot>_s<seed>."""

    def validate(self) -> None:
        """Raise ValueError naming the first field that is out of range."""
        from primitives.robots import ROBOTS

        if self.robot not in ROBOTS:
            raise ValueError(f"robot must be one of {sorted(ROBOTS)}, got {self.robot!r}")
        if self.algo not in ALGOS:
            raise ValueError(f"algo must be one of {list(ALGOS)}, got {self.algo!r}")
        for name, low in (("skill_dim", 2), ("num_envs", 1), ("max_cycles", 2),
                          ("skill_switch_every", 0), ("epochs", 0), ("actor_warmup_updates", 0),
                          ("updates_per_epoch", 0), ("batch_size", 1), ("hidden_size", 1),
                          ("hidden_layers", 1), ("skill_hidden_size", 1),
                          ("checkpoint_every", 1), ("eval_freq", 0),
                          ("threads", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
        check_seed("--seed", self.seed)
        from primitives.precision import BF16_MODES, DEVICES

        if self.bf16 not in BF16_MODES:
            raise ValueError(f"bf16 must be one of {list(BF16_MODES)}, got {self.bf16!r}")
        if self.device not in DEVICES:
            raise ValueError(f"device must be one of {list(DEVICES)}, got {self.device!r}")
        if self.observe_object and not ROBOTS[self.robot].object_observation:
            raise ValueError(f"observe_object: the {self.robot}'s skill env has no object features")
        options = self.skill_env_options()
        ROBOTS[self.robot].check_skill_env_options(options, self.observe_object)
        for name, check in SKILL_ENV_OPTION_CHECKS.items():
            if name in options:
                check(name, options[name])
        if self.frame == START_HEADING_FRAME and self.skill_switch_every:
            raise ValueError("frame 'start_heading' with skill_switch_every: the frame is the "
                             "episode's start heading, not each skill's; use one skill per episode")
        if self.terminate_on_flip and ROBOTS[self.robot].flip_key is None:
            raise ValueError(f"terminate_on_flip: the {self.robot} cannot fall over (ant only)")
        if self.buffer_size < self.batch_size:
            raise ValueError(
                f"buffer_size ({self.buffer_size}) must be >= batch_size ({self.batch_size})"
            )
        for name in ("learning_rate", "phi_lr", "init_alpha", "dual_lambda_init", "dual_slack",
                     "diayn_kappa"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if not 0 <= self.gamma < 1:
            raise ValueError(f"gamma must be in [0, 1), got {self.gamma!r}")
        if not 0 < self.tau <= 1:
            raise ValueError(f"tau must be in (0, 1], got {self.tau!r}")
        if self.diayn_alpha < 0:
            raise ValueError(f"diayn_alpha must be >= 0, got {self.diayn_alpha!r}")
        if not 0 <= self.skill_zero_share < 1:
            raise ValueError(f"skill_zero_share must be in [0, 1) (a share of the skill draws), "
                             f"got {self.skill_zero_share!r}")

    def skill_env_options(self) -> dict:
        """The skill env's arguments this run sets (`RobotSpec.skill_env_options`; those not
        None), by name."""
        values = {name: getattr(self, name) for name in SKILL_ENV_OPTION_CHECKS}
        return {name: value for name, value in values.items() if value is not None}

    @property
    def steps_per_epoch(self) -> int:
        """Env steps of one epoch: ``num_envs`` episodes of ``max_cycles`` steps."""
        return self.num_envs * self.max_cycles

    def epochs_between(self, name: str) -> int:
        """``checkpoint_every`` or ``eval_freq`` (env steps) in whole epochs, at least one (0: never)."""
        steps = getattr(self, name)
        return 0 if steps == 0 else max(1, steps // self.steps_per_epoch)

    def resolved_run_dir(self) -> str:
        """The run's folder: out/<algo>/<robot>_s<seed> (`coopskill_envs.core.files.run_folder`)."""
        return run_folder(self.out, self.algo, self.robot, self.seed).as_posix()

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, values: dict) -> TrainConfig:
        """The config of a checkpoint; one written before a field was renamed has the old name
        (`RENAMED_FIELDS`); one of a field now gone (`RETIRED_FIELDS`) must hold the value that
        needs no conversion."""
        values = dict(values)
        for name, harmless in RETIRED_FIELDS.items():
            value = values.pop(name, harmless)
            if value != harmless:
                raise ValueError(f"config field {name!r} is gone (a run's folder is "
                                 f"out/<algo>/<robot>_s<seed>); this checkpoint set it to {value!r}")
        values = {RENAMED_FIELDS.get(k, k): v for k, v in values.items()}
        if "eval_every" in values:  # saved when checkpoint_every and eval_every counted epochs
            epoch = values.get("num_envs", cls.num_envs) * values.get("max_cycles", cls.max_cycles)
            values["eval_freq"] = values.pop("eval_every") * epoch
            values["checkpoint_every"] = values.get("checkpoint_every", 20) * epoch
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown config fields {unknown}, expected a subset of {sorted(known)}")
        return cls(**values)

"""The PettingZoo ParallelEnv layer that every coopskill task shares.

A task subclasses :class:`MultiRobotEnv` and supplies the scene (robots plus arena and objects),
the episode initialisation, the task part of each agent's observation, the goal view used for the
sparse reward and for Hindsight Experience Replay, and its diagnostics. This base class owns what
is the same for all tasks:

* the model is composed and compiled once per env instance; ``reset`` resets the `MjData`;
* ``reset`` checks ``seed`` (``None`` or an int >= 0), ``options`` (``None`` or a mapping whose
  keys are among the task's `reset_option_keys`: an unknown key, a typo such as ``goals`` for
  ``goal``, is refused, where Gymnasium's convention ignores it) and the task's known keys' values
  (``_parse_options``) before it changes anything: a refused reset raises a
  `~coopskill_envs.core.errors.ResetError` and leaves the env, its RNG and its episode as they were;
* ``step`` validates every action *before* touching the simulation, clips finite out-of-range
  values to the action space, writes all controls and advances ``frame_skip`` physics steps with
  one `mj_step` call. It runs in three public phases, the *stepping protocol*:
  ``step(actions)`` is exactly ``begin_step(actions)``, ``step_physics()``, then
  ``return end_step()``. `coopskill_envs.vector` drives the phases itself, to run the physics
  phase of many copies in threads (MuJoCo releases the GIL in `mj_step`) and the Python phases
  around it; a task customises the step through its hooks, never by overriding the phases;
* after every change of the state it makes (``reset``, each step) it calls the task's `_measure`
  once, then success, the observations and the infos read what it measured: a quantity is
  computed once per step, and no hook depends on another having run;
* per-agent observations are the robot's proprioception followed by the task part
  (`_plain_observations`; success is `_plain_success`); a task's faster versions of these are
  marked with `~coopskill_envs.core.fast_paths.fast_path_of` and checked against them;
* each agent's info is its own (`_agent_info`, from its robot's `Robot.info`), then the shared
  ones (`_task_info`), then the outcome and the cycle: each key is written in one place, and
  ``info(agent)`` builds one agent's alone;
* a physics blow-up (MuJoCo's bad qpos/qvel/qacc warnings) ends the episode as truncated with
  ``info[agent]["physics_unstable"] = True``; the next ``reset`` starts cleanly;
* spaces are created once and the same objects are returned on every call;
* ``state()`` / ``state_space`` give the global state for centralised critics;
* ``physical_state()`` / ``physical_state_space``: the same without its task part (the goal), for
  goal-conditioned learners that are given the goal separately (HER relabels it);
* ``render_mode`` ``"rgb_array"`` and ``"human"`` through Gymnasium's `MujocoRenderer`, with a
  ``render_preset``: ``"default"`` (MuJoCo's look) or ``"fast"`` (no shadows, reflections or
  multisampling: about 10x the frame rate of software rendering, for videos of long runs);
* instances pickle (`EzPickle`: the copy is rebuilt from the constructor arguments, as a fresh env).
"""

from __future__ import annotations

import abc
import math
from collections.abc import Mapping, Sequence
from collections.abc import Set as AbstractSet
from typing import Any, ClassVar, Literal

import gymnasium
import mujoco
import numpy as np
from gymnasium.utils import EzPickle, seeding
from pettingzoo import ParallelEnv

from coopskill_envs.core.checks import check_positive_int
from coopskill_envs.core.errors import ActionError, UnknownAgentError
from coopskill_envs.core.fast_paths import fast_path_of
from coopskill_envs.core.reset_checks import check_options, check_seed, describe, tensor_to_numpy
from coopskill_envs.core.robot import Robot
from coopskill_envs.core.task_arguments import TaskArguments

#: MuJoCo warnings that mean the state is no longer physical.
_BAD_QPOS, _BAD_QVEL, _BAD_QACC = (
    int(mujoco.mjtWarning.mjWARN_BADQPOS), int(mujoco.mjtWarning.mjWARN_BADQVEL),
    int(mujoco.mjtWarning.mjWARN_BADQACC),
)
_CASTABLE_KINDS = frozenset("biuf")
#: The native dtypes of those kinds that cast safely to float64: a set look-up per action.
_SAFE_DTYPES = frozenset(
    np.dtype(t) for t in (np.bool_, np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16,
                          np.uint32, np.uint64, np.float16, np.float32, np.float64)
)


def instability_warning_count(warning_numbers: np.ndarray) -> int:
    """The total count of MuJoCo's bad qpos/qvel/qacc warnings; it only grows until a reset, so a
    change between two steps means a new warning.

    Args:
        warning_numbers: ``data.warning.number``, a view into the `MjData` kept by the caller.
    """
    counts = warning_numbers.tolist()  # seven small ints: cheaper than any numpy reduction
    return counts[_BAD_QPOS] + counts[_BAD_QVEL] + counts[_BAD_QACC]


def action_array(owner: str, action: Any, expected: tuple[int, ...]) -> np.ndarray:
    """An action that is not a numpy array, as one: torch tensors (also those that require grad,
    on any device, or bfloat16), numpy scalars, lists and other array-likes.

    Raises `ActionError` whose message starts with ``owner`` (``"agent 'ant_0'"``) for a string,
    ``None``, a mapping, a set, a ragged nesting of sequences or anything else numpy cannot make an
    array of; shape and dtype are the caller's to check.
    """
    wanted = f"expected an array of shape {expected} of real numbers"
    if action is None or isinstance(action, (str, bytes, Mapping, AbstractSet)):
        raise ActionError(f"{owner}: action is {describe(action)}, {wanted}")
    try:
        array = tensor_to_numpy(action)
        return np.asarray(action) if array is None else array
    except (ValueError, TypeError, RuntimeError, NotImplementedError) as error:
        ragged = "inhomogeneous" in str(error)
        why = "is ragged (its sequences differ in length)" if ragged else f"cannot be made an array ({error})"
        raise ActionError(f"{owner}: action {describe(action)} {why}, {wanted}") from None


def render_in_own_context(renderer, render_mode: str) -> np.ndarray | None:
    """``renderer.render(render_mode)`` for a Gymnasium `MujocoRenderer`, in its own GL context.

    Gymnasium's renderer switches GL contexts only between its own viewers: after another env
    made its context current, this one would draw with that one's buffers (a garbled frame).
    """
    renderer._get_viewer(render_mode).make_context_current()
    return renderer.render(render_mode)


RENDER_MODES = ("human", "rgb_array")
RENDER_PRESETS = ("default", "fast")
RenderPreset = Literal["default", "fast"]
#: Scene flags the ``fast`` preset switches off: the shadow-map and reflection passes, each one more
#: rendering of the scene (with multisampling, about 90% of a software-rendered frame here; see
#: docs/benchmarks.md).
_FAST_PRESET_OFF = (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION)


class MultiRobotEnv(ParallelEnv, EzPickle, abc.ABC):
    """Base class of the coopskill tasks; see the module docstring for what it provides.

    Args:
        robots: the robots, one per agent, in agent order; their names are the agent names.
        frame_skip: physics steps per env step.
        max_cycles: env steps after which the episode is truncated; ``None``: never (the
            single-robot skill envs leave their time limit to Gymnasium's ``TimeLimit``).
        render_mode: ``None``, ``"rgb_array"`` or ``"human"``.
        width: rendered image width, pixels.
        height: rendered image height, pixels.
        camera_name: the scene camera used for rendering.
        ezpickle_kwargs: the subclass's constructor arguments, so that pickling rebuilds it.
        render_preset: ``"default"`` or ``"fast"`` (shadows, reflections and multisampling off);
            can also be set later through the :attr:`render_preset` property.
    """

    #: End the episode at the first success step; tasks take it as a constructor argument.
    terminate_on_success: bool = True

    metadata: ClassVar[dict[str, Any]] = {
        "name": "multi_robot_env",
        "render_modes": list(RENDER_MODES),
        "render_fps": 20,
        "is_parallelizable": True,
    }

    #: The ``reset(options=...)`` keys the task takes (`_parse_options` reads them); any other
    #: key is refused with a `~coopskill_envs.core.errors.ResetOptionError` that lists these.
    reset_option_keys: ClassVar[frozenset[str]] = frozenset()
    #: The task's arguments dataclass (`~coopskill_envs.core.task_arguments`), named by
    #: ``arguments=`` in the class statement; ``None``: a task that spells them in its ``__init__``.
    Arguments: ClassVar[type[TaskArguments] | None] = None
    #: The parsed arguments of a task with an `Arguments` dataclass (its ``__init__`` sets them).
    arguments: TaskArguments

    def __init_subclass__(
        cls, *, name: str | None = None, render_fps: int | None = None,
        arguments: type[TaskArguments] | None = None, **kwargs,
    ):
        """A public task names itself in its class statement, and the dataclass of its arguments:
        ``class TwoAntReachEnv(MultiRobotEnv, name="two_ant_reach_v0", render_fps=20,
        arguments=TwoAntReachArguments)``; the class's signature is then the dataclass's fields."""
        super().__init_subclass__(**kwargs)
        if name is not None:
            cls.metadata = {**cls.metadata, "name": name}
        if render_fps is not None:
            cls.metadata = {**cls.metadata, "render_fps": render_fps}
        if arguments is not None:
            cls.Arguments = arguments
            cls.__signature__ = arguments.signature()

    def __init__(
        self,
        *,
        robots: Sequence[Robot],
        frame_skip: int,
        max_cycles: int | None,
        render_mode: str | None,
        width: int,
        height: int,
        camera_name: str,
        ezpickle_kwargs: Mapping[str, Any],
        render_preset: RenderPreset = "default",
    ) -> None:
        EzPickle.__init__(self, **ezpickle_kwargs)
        check_positive_int("frame_skip", frame_skip)
        if max_cycles is not None:
            check_positive_int("max_cycles", max_cycles)
        check_positive_int("width", width)
        check_positive_int("height", height)
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be one of {RENDER_MODES} or None, got {render_mode!r}")
        self.frame_skip = int(frame_skip)
        self.max_cycles = None if max_cycles is None else int(max_cycles)
        self._cycle_limit = math.inf if max_cycles is None else self.max_cycles
        self.render_mode = render_mode
        self._width, self._height, self._camera_name = int(width), int(height), camera_name

        self.robots = tuple(robots)
        self.possible_agents = [robot.name for robot in self.robots]
        self.agents: list[str] = []
        self._agent_keys = frozenset(self.possible_agents)

        scene = self._build_scene()
        for robot in self.robots:
            robot.attach(scene)
        self.model = scene.compile()
        self.data = mujoco.MjData(self.model)
        self._warning_numbers = self.data.warning.number
        for robot in self.robots:
            robot.bind(self.model)
        # Robots of one class read and write all at once (see Robot.proprioception_reader).
        robot_class = type(self.robots[0]) if len({type(r) for r in self.robots}) == 1 else Robot
        self._read_proprioception = robot_class.proprioception_reader(self.robots)
        self._read_positions = robot_class.position_reader(self.robots)
        self._write_actions = robot_class.action_writer(self.robots)
        self._read_robot_infos = robot_class.info_reader(self.robots)
        self._read_robot_info = [robot_class.info_reader([robot]) for robot in self.robots]
        self._agent_index = {agent: i for i, agent in enumerate(self.possible_agents)}
        self._read_sensing = robot_class.sensing_reader(self.robots)
        self._sensing_gather = robot_class.sensing_gather(self.robots, self.model)
        self._bind_task()

        self.dt = self.model.opt.timestep * self.frame_skip
        self.metadata = {**type(self).metadata, "render_fps": int(round(1.0 / self.dt))}

        self._action_spaces = {robot.name: robot.action_space for robot in self.robots}
        self._action_dim = self.robots[0].action_space.shape[0]
        if any(r.action_space.shape != (self._action_dim,) for r in self.robots):
            raise ValueError("all robots of one task must share one action shape")
        self._action_low = np.stack([r.action_space.low for r in self.robots]).astype(np.float64)
        self._action_high = np.stack([r.action_space.high for r in self.robots]).astype(np.float64)
        # The range every action component must be in to need no clipping (the tightest bounds).
        self._action_floor = float(self._action_low.max())
        self._action_ceiling = float(self._action_high.min())
        self._action_buffer = np.zeros((len(self.robots), self._action_dim))

        self._observation_spaces = {
            robot.name: gymnasium.spaces.Box(
                -np.inf, np.inf, (robot.proprioception_size + self.task_observation_size,), np.float64
            )
            for robot in self.robots
        }
        self.state_space = gymnasium.spaces.Box(
            -np.inf, np.inf, (self.model.nq + self.model.nv + self.task_state_size,), np.float64
        )
        self.physical_state_space = gymnasium.spaces.Box(
            -np.inf, np.inf, (self.model.nq + self.model.nv,), np.float64
        )

        self._np_random, self._np_random_seed = seeding.np_random(None)
        self._cycle = 0
        self._goal_reached = False
        self._renderer = None
        self.render_preset = render_preset

    # ------------------------------------------------------------------------------------------
    # What a task supplies
    # ------------------------------------------------------------------------------------------
    @abc.abstractmethod
    def _build_scene(self) -> mujoco.MjSpec:
        """The arena and task objects, before the robots are attached."""

    def _bind_task(self) -> None:
        """Resolve the task's own names (objects, sites) in :attr:`model`; called once."""

    @property
    @abc.abstractmethod
    def task_observation_size(self) -> int:
        """Length of the task part of each agent's observation."""

    @property
    @abc.abstractmethod
    def task_state_size(self) -> int:
        """Length of the task part of :meth:`state` (after qpos and qvel): the desired goal."""

    def _parse_options(self, options: Mapping[str, Any]) -> Any:
        """Check the values of the task's ``reset`` option keys (`reset_option_keys`; ``reset`` has
        refused any other key) and return them in the form that `_initialize_episode` takes.

        Called before anything is reset, so it must only read: a bad value raises a
        `~coopskill_envs.core.errors.ResetOptionError` (or its `TypeError` flavour) while the env
        is still as it was. A task without options keeps this default, which returns ``None``.
        """
        return None

    @abc.abstractmethod
    def _initialize_episode(self, rng: np.random.Generator, parsed_options: Any) -> None:
        """Sample goals and object poses, and write non-robot initial state into :attr:`data`.

        ``parsed_options`` is what `_parse_options` returned; this hook must not raise for it.
        """

    @abc.abstractmethod
    def _task_observations(self) -> np.ndarray:
        """The task part of every agent's observation, ``(n_agents, task_observation_size)``."""

    @abc.abstractmethod
    def _task_state(self) -> np.ndarray:
        """The task part of the global state."""

    @abc.abstractmethod
    def achieved_goal(self) -> np.ndarray:
        """The achieved part of the goal view, a new array."""

    @abc.abstractmethod
    def desired_goal(self) -> np.ndarray:
        """The desired part of the goal view, a new array."""

    @abc.abstractmethod
    def compute_reward(
        self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any
    ) -> np.ndarray | float:
        """Vectorised sparse reward over ``(..., goal_size)`` arrays; equals the env's own reward."""

    def _after_physics_step(self) -> None:
        """Per-step bookkeeping of the task (contact statistics, ...), after the physics step
        (skipped on a step whose physics blew up)."""

    def _measure(self) -> None:
        """Compute and keep the per-step quantities that `_evaluate_success`, the observations and
        the infos read (a bar's pose, a team's distances to its goals); nothing by default.

        Called once after every change of the state that the env makes: at the end of ``reset``
        and after the physics (and `_after_physics_step`) of every step. Code that changes
        :attr:`data` by hand and then reads success, observations or infos calls it too.
        """

    @abc.abstractmethod
    def _task_info(self) -> dict[str, Any]:
        """Diagnostics shared by all agents, added to every ``info[agent]`` (a new dict)."""

    def _agent_info(self, index: int, robot_info: dict[str, Any]) -> dict[str, Any]:
        """The diagnostics of the agent at ``index`` (agent order), a new dict that becomes its
        info: by default its robot's own, ``robot_info`` (`Robot.info`, a new dict), which a task
        may extend with its per-agent keys."""
        return robot_info

    def _agent_label(self, agent: str) -> str:
        """How an error message names ``agent``'s action (``"agent 'ant_0'"``)."""
        return f"agent {agent!r}"

    # ------------------------------------------------------------------------------------------
    # PettingZoo API
    # ------------------------------------------------------------------------------------------
    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        try:
            return self._observation_spaces[agent]
        except KeyError:
            raise UnknownAgentError(agent, self.possible_agents) from None

    def action_space(self, agent: str) -> gymnasium.spaces.Box:
        try:
            return self._action_spaces[agent]
        except KeyError:
            raise UnknownAgentError(agent, self.possible_agents) from None

    @property
    def np_random(self) -> np.random.Generator:
        """The generator that ``reset(seed=...)`` sets; all of the env's randomness comes from it."""
        return self._np_random

    @property
    def np_random_seed(self) -> int | None:
        """The seed of :attr:`np_random` (Gymnasium's ``Env.np_random_seed``): the last seeded
        ``reset``'s, or the one drawn from the OS's entropy before any."""
        return self._np_random_seed

    def reset(
        self, seed: int | None = None, options: Mapping[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        # Everything that can be refused is checked before the RNG, the data or the model change.
        seed = check_seed(seed)
        parsed_options = self._parse_options(check_options(options, self.reset_option_keys))
        if seed is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seed)
        mujoco.mj_resetData(self.model, self.data)
        for robot in self.robots:
            robot.reset(self.model, self.data, self._np_random)
        self._initialize_episode(self._np_random, parsed_options)
        mujoco.mj_forward(self.model, self.data)
        self._warning_counts = self._instability_warning_count()
        self._cycle = 0
        self.agents = list(self.possible_agents)
        self._measure()
        self._goal_reached = self._evaluate_success()
        self._outcome = (self._goal_reached, False)
        infos = self._infos()
        if self.render_mode == "human":
            self.render()
        return self._observations(), infos

    def step(self, actions: Mapping[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        self.begin_step(actions)
        self.step_physics()
        return self.end_step()

    def begin_step(self, actions: Mapping[str, Any]) -> None:
        """First phase of `step`: validate every action, then write the controls. Raises
        (`ActionError`, or `RuntimeError` on a finished episode) before anything changes."""
        if not self.agents:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        self._validate_actions(actions)
        self._write_actions(self.data, self._action_buffer)

    def step_physics(self) -> None:
        """Second phase of `step`, after `begin_step`: ``frame_skip`` physics steps. Touches only
        :attr:`data`, and MuJoCo releases the GIL meanwhile, so copies of an env may run this phase
        in threads."""
        mujoco.mj_step(self.model, self.data, nstep=self.frame_skip)

    def end_step(self) -> tuple[dict, dict, dict, dict, dict]:
        """Last phase of `step`, after `step_physics`: instability check, task bookkeeping,
        success, and what `step` returns."""
        success, terminated, truncated = self._finish_step()
        agents = self.possible_agents
        return (
            self._observations(),
            dict.fromkeys(agents, 1.0 if success else 0.0),
            dict.fromkeys(agents, terminated),
            dict.fromkeys(agents, truncated),
            self._infos(),
        )

    def step_rows(self, actions: np.ndarray) -> tuple[bool, bool, bool]:
        """`step` for a wrapper that acts for every robot and reads only what it needs (the skill
        hierarchy, the joint-action goal env of the baselines): ``actions`` are the agents'
        actions as the rows of one ``(num_agents, action_size)`` array, in agent order; the return
        is the step's ``(success, terminated, truncated)``, the same for every agent.

        It checks, clips and simulates exactly as `step` (the same trajectory, bit for bit:
        `tests/test_env_contract.py`), but builds no observation and info dicts; `proprioception`,
        `observations`, `infos` and `info` give them afterwards, where the caller needs them.
        """
        if not self.agents:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        self._validate_action_rows(actions)
        return self.step_bounded_rows(self._action_buffer)

    def step_bounded_rows(self, actions: np.ndarray) -> tuple[bool, bool, bool]:
        """`step_rows` without its checks, for a caller that vouches for ``actions``: one float64
        array of shape ``(num_agents, action_size)``, finite and within every agent's action space
        (where `step_rows` would neither refuse nor clip them, the same step bit for bit).

        The skill hierarchy's path: its primitives' outputs are bounded by construction (a tanh
        times a scale in (0, 1]), which it checks once, when it is built, against the action spaces.
        """
        if not self.agents:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        self._write_actions(self.data, actions)
        self.step_physics()
        return self._finish_step()

    def _finish_step(self) -> tuple[bool, bool, bool]:
        """The bookkeeping after the physics of a step: the cycle, the instability check, the
        task's own (`_after_physics_step`), success once, and the end of the episode."""
        self._cycle += 1
        warnings = instability_warning_count(self._warning_numbers)
        physics_unstable = warnings != self._warning_counts
        self._warning_counts = warnings
        if not physics_unstable:
            self._after_physics_step()
        self._measure()
        self._goal_reached = self._evaluate_success()
        success = self._goal_reached and not physics_unstable
        terminated = success and self.terminate_on_success
        truncated = physics_unstable or (self._cycle >= self._cycle_limit and not terminated)
        self._outcome = (success, physics_unstable)
        if terminated or truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return success, terminated, truncated

    def proprioception(self) -> np.ndarray:
        """Every robot's proprioception now, as the rows of one ``(num_agents, proprioception_size)``
        array in agent order: the first part of each agent's observation."""
        return self._read_proprioception(self.data)

    def observations(self) -> dict[str, np.ndarray]:
        """Each agent's observation now: what the last `reset` or `step` returned."""
        return self._observations()

    def infos(self) -> dict[str, dict[str, Any]]:
        """Each agent's info for the last `reset`, `step` or `step_rows`: what `step` returned."""
        return self._infos()

    def info(self, agent: str) -> dict[str, Any]:
        """``infos()[agent]``, building that agent's info alone (for a caller that keeps one, as
        the goal envs keep the first agent's)."""
        try:
            index = self._agent_index[agent]
        except KeyError:
            raise UnknownAgentError(agent, self.possible_agents) from None
        own = self._agent_info(index, self._read_robot_info[index](self.data)[0])
        own.update(self._shared_info())
        return own

    @property
    def goal_reached(self) -> bool:
        """Whether the state of the last `reset` or step reaches the task's own goal, as that step
        evaluated it once: ``compute_reward(achieved_goal(), desired_goal(), None) > 0``. Unlike the
        step's success it is not cleared on a step whose physics blew up."""
        return self._goal_reached

    def state(self) -> np.ndarray:
        return np.concatenate((self.data.qpos, self.data.qvel, self._task_state()))

    def physical_state(self) -> np.ndarray:
        """``qpos`` and ``qvel``: :meth:`state` without its task part (the goals).

        What a goal-conditioned learner observes beside the goal: Hindsight Experience Replay
        relabels the desired goal of stored transitions, so an observation that also carried the
        original goal would contradict the relabelled one on most training samples.
        """
        return np.concatenate((self.data.qpos, self.data.qvel))

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; pass render_mode=...")
            return None
        if self._renderer is None:
            self._renderer = self._make_renderer()
        return render_in_own_context(self._renderer, self.render_mode)

    @property
    def render_preset(self) -> RenderPreset:
        """``"default"`` or ``"fast"`` (no shadows, reflections or multisampling); settable."""
        return self._render_preset

    @render_preset.setter
    def render_preset(self, preset: RenderPreset) -> None:
        if preset not in RENDER_PRESETS:
            raise ValueError(f"render_preset must be one of {RENDER_PRESETS}, got {preset!r}")
        self._render_preset = preset
        # Multisampling is fixed when the GL context is made, so a new preset needs a new renderer.
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def _make_renderer(self):
        from gymnasium.envs.mujoco.mujoco_rendering import MujocoRenderer

        renderer = MujocoRenderer(
            self.model,
            self.data,
            width=self._width,
            height=self._height,
            camera_name=self._camera_name,
            max_geom=2000,
        )
        if self._render_preset == "fast":
            quality = self.model.vis.quality
            samples = quality.offsamples
            quality.offsamples = 0  # read once, when the viewer makes its MjrContext
            try:
                # MujocoRenderer makes its viewer lazily; make it now to reach the scene's flags.
                viewer = renderer._get_viewer(self.render_mode)
            finally:
                quality.offsamples = samples
            for flag in _FAST_PRESET_OFF:
                viewer.scn.flags[flag] = 0
        return renderer

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------------------------------
    # Internals
    # ------------------------------------------------------------------------------------------
    def _plain_success(self) -> bool:
        """The definition of success: the sparse reward of the current goal view is positive."""
        return bool(self.compute_reward(self.achieved_goal(), self.desired_goal(), None) > 0.0)

    @fast_path_of("_plain_success")
    def _evaluate_success(self) -> bool:
        """Whether the current state succeeds; called once per step, after `_measure`.

        A task may override it to test what `_measure` kept; the override is checked against
        `_plain_success` (`coopskill_envs.core.fast_paths`).
        """
        return self._plain_success()

    def _plain_observations(self) -> dict[str, np.ndarray]:
        """The definition of the observations: each robot's proprioception, then its task part."""
        task = self._task_observations()
        return {
            robot.name: np.concatenate((robot.proprioception(self.data), task[i]))
            for i, robot in enumerate(self.robots)
        }

    @fast_path_of("_plain_observations")
    def _observations(self) -> dict[str, np.ndarray]:
        # All robots' proprioception in one read (Robot.proprioception_reader), one concatenation.
        rows = np.concatenate((self._read_proprioception(self.data), self._task_observations()), axis=1)
        return dict(zip(self.possible_agents, rows))

    def _shared_info(self) -> dict[str, Any]:
        """What every agent's info ends with: the task's shared diagnostics (`_task_info`), then the
        outcome of the last `reset` or step and its cycle."""
        success, physics_unstable = self._outcome
        shared = self._task_info()
        shared["is_success"] = success
        shared["physics_unstable"] = physics_unstable
        shared["cycle"] = self._cycle
        return shared

    def _plain_infos(self) -> dict[str, dict[str, Any]]:
        """The definition of the infos of the last `reset` or step: each agent's own
        (`_agent_info` of its robot's `Robot.info`), then the shared ones (`_shared_info`)."""
        shared = self._shared_info()
        infos = {}
        for i, (agent, robot) in enumerate(zip(self.possible_agents, self.robots)):
            own = self._agent_info(i, robot.info(self.data))
            own.update(shared)
            infos[agent] = own
        return infos

    @fast_path_of("_plain_infos")
    def _infos(self) -> dict[str, dict[str, Any]]:
        """The infos of the last `reset` or step: `_plain_infos` with every robot's own info read
        at once (`Robot.info_reader`)."""
        shared = self._shared_info()
        infos = {}
        for i, (agent, robot_info) in enumerate(zip(self.possible_agents, self._read_robot_infos(self.data))):
            own = self._agent_info(i, robot_info)
            own.update(shared)
            infos[agent] = own
        return infos

    def _instability_warning_count(self) -> int:
        return instability_warning_count(self._warning_numbers)

    def _validate_actions(self, actions: Mapping[str, Any]) -> None:
        """Check every agent's action and copy it, clipped, into the action buffer.

        Raises before anything is written to the simulation, so a bad action leaves the state
        exactly as it was.
        """
        if type(actions) is not dict and not isinstance(actions, Mapping):
            raise ActionError(
                f"actions must be a dict mapping agent names to arrays, got {type(actions).__name__}"
            )
        if actions.keys() != self._agent_keys:
            missing = sorted(self._agent_keys - actions.keys())
            unknown = sorted(set(actions.keys()) - self._agent_keys, key=str)
            raise ActionError(
                f"actions must have exactly the keys {self.possible_agents}; "
                f"missing {missing}, unknown {unknown}"
            )
        buffer = self._action_buffer
        expected = (self._action_dim,)
        for i, agent in enumerate(self.possible_agents):
            action = actions[agent]
            if type(action) is not np.ndarray:
                action = action_array(self._agent_label(agent), action, expected)
            if action.shape != expected:
                raise ActionError(
                    f"{self._agent_label(agent)}: action has shape {action.shape}, expected {expected}"
                )
            dtype = action.dtype
            if dtype not in _SAFE_DTYPES and (dtype.kind not in _CASTABLE_KINDS or dtype.itemsize > 8):
                raise ActionError(
                    f"{self._agent_label(agent)}: action has dtype {action.dtype}, expected a real number "
                    "type that casts safely to float64"
                )
            buffer[i] = action
        self._check_action_buffer()

    def _validate_action_rows(self, actions: np.ndarray) -> None:
        """`_validate_actions` for the rows of one array (`step_rows`)."""
        if type(actions) is not np.ndarray or actions.shape != self._action_buffer.shape:
            shape = getattr(actions, "shape", None)
            raise ActionError(
                f"actions must be one array of shape {self._action_buffer.shape} (the rows of "
                f"{self.possible_agents}), got {type(actions).__name__} of shape {shape}"
            )
        dtype = actions.dtype
        if dtype not in _SAFE_DTYPES and (dtype.kind not in _CASTABLE_KINDS or dtype.itemsize > 8):
            raise ActionError(
                f"actions have dtype {dtype}, expected a real number type that casts safely to float64"
            )
        np.copyto(self._action_buffer, actions)
        self._check_action_buffer()

    def _check_action_buffer(self) -> None:
        """Refuse a non-finite action (naming its agent), and clip the buffer to the action space."""
        buffer = self._action_buffer
        # One sum finds any NaN/inf (a finite sum can also overflow, hence the second look); a
        # Python sum of the few numbers costs a fifth of numpy's reduction machinery.
        values = buffer.ravel().tolist()
        if not math.isfinite(sum(values)) and not np.isfinite(buffer).all():
            bad = int(np.flatnonzero(~np.isfinite(buffer).all(axis=1))[0])
            raise ActionError(
                f"{self._agent_label(self.possible_agents[bad])}: action has non-finite values "
                f"{buffer[bad].tolist()}, expected finite numbers"
            )
        # Learnt policies (tanh-squashed) stay in range: two comparisons skip two numpy calls.
        if min(values) < self._action_floor or max(values) > self._action_ceiling:
            np.minimum(buffer, self._action_high, out=buffer)
            np.maximum(buffer, self._action_low, out=buffer)


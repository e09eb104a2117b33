"""The ants' open-loop gaits and the measurement of one ant's push on a wall (its gait search)."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from coopskill_envs.robots.ant import ANT_ACTION_DIM, Ant

#: bound on each external push in the tests and the calibration.
ANT_MAX_PUSH = 6.9

#: Number of parameters of :func:`ant_gait`: frequency, then 8 amplitudes, phases and offsets.
ANT_GAIT_SIZE = 1 + 3 * ANT_ACTION_DIM

#: The strongest sustained push found on a fixed 0.4 m wall without flipping, the best of
#: ``search_push_gait(seed=s)`` for s = 0, 1, 2 (6.6, 6.9, 5.9 N): seed 1, a mean force of 6.9 N
#: over its last 2 s. Frequency (Hz), 8 amplitudes, 8 phases (rad), 8 offsets. The ant's motion
#: is chaotic: these are the search's float64 values in full, rounding them changes the push.
ANT_PUSH_GAIT = np.array([
    4.461790868084335, 0.4810747725040042, 1.1580497420820326,
    -0.3837948497762614, 0.1644309670518721, 2.212597857207093,
    0.0038477267622080147, -0.6242982870611633, 0.13436227277561247,
    -0.8819764158995784, -0.8326541355777035, 2.2275788714147287,
    4.7604445196965095, 1.3747886843650017, -0.15328762482294406,
    -2.133917761861909, -1.5662780306774917, -1.3604918288696204,
    -0.37686373569405973, -0.47878630234600733, -0.5256366430058499,
    0.8033010961054903, 2.066915312022104, -1.8171206168892389,
    0.8225200044690623,
])


#: Two ants' push gait on v1's sled (`two_ant_bar_push_v1`), played by both ants at once: the best
#: of ``search_sled_gait(env, ants=(0, 1), seed=0, iterations=15)`` (the sled moved 0.33 m in 8 s),
#: with ``ANT_SLED_GAIT_TURNS`` quarter turns. Full float64 values, as for `ANT_PUSH_GAIT`.
ANT_SLED_GAIT = np.array([
    5.445898015901839, 0.3501605814588831, 0.7075413466456371, -0.913149495780496,
    -0.05457253750780788, 1.9949808384390721, -0.4915170358462243, -0.8988367044257275,
    -0.21795808086161966, -0.78673826342647, -1.338307973945667, 1.8225859276136913,
    4.892338450458106, 1.2503038726385083, 0.036161833810006816, -2.2715498782330803,
    -0.926567120400616, -0.6668018403042705, -0.42194808763148967, -0.27899396794244546,
    -0.5970245472890037, 1.1794293274748922, 2.4830355576145555, -1.3229105683110751,
    0.9519626584947207,
])
ANT_SLED_GAIT_TURNS = 1
#: A lone ant's push gait on the sled, with the other ant inert: the best of
#: ``search_sled_gait(env, ants=(0,), seed=0, iterations=30)``, twice the two ants' search (the sled
#: moved 0.09 m in 8 s), with ``ANT_LONE_SLED_GAIT_TURNS`` quarter turns.
ANT_LONE_SLED_GAIT = np.array([
    4.147463772160368, 0.44450441916504807, 1.0602434635333369, -0.7096067618272979,
    0.12934636619626994, 1.9914414775377014, -0.30740965247134083, -0.778882774820648,
    0.2865449179221287, -0.8894123440564735, -1.3533537432629534, 2.827765995568798,
    5.045449536200438, 1.5190257238937765, -0.14789992447438471, -2.817507783531344,
    -1.8539952737473768, -1.3848690136746602, -0.6884594005811494, -0.2243350555099487,
    -0.949351478498271, 1.020959774583038, 2.559838998174864, -1.59015910775365,
    0.6767198639718298,
])
ANT_LONE_SLED_GAIT_TURNS = 1

#: Two ants' push gait on two_ant_bar_push_v2's gate at the hierarchy's action scale 0.6, played by
#: both ants at once: the better of ``search_sled_gait(env, ants=(0, 1), seed=s, iterations=15,
#: steps=200, scale=0.6)`` for s = 0, 1 (5.07 and 6.10 m in 10 s; seed 1), on the gate with the ants
#: 1.35 m behind its posts (``ant_start_offsets`` ((-1.4, 1.35), (1.4, 1.35))), with
#: ``ANT_GATE_GAIT_TURNS`` quarter turns. The light gate is pushed at the ants' walking pace: the
#: sled gaits at x 0.6 move it 0.6 m in 10 s (``experiments/ant_gate_speeds.py``). Searched again
#: when v2's posts became 0.2 m long (they were 0.5 m; the gait searched on those lost the pair a
#: third of its goals on the new gate).
ANT_GATE_GAIT = np.array([
    3.770363633031672, 0.22474728775938888, 1.4891012536786354, -1.2975967767695542,
    0.5506018896974432, 2.0584943582912514, 0.16162788167998457, -0.5592030993021587,
    0.008378445747364016, 0.08722178789589313, -1.2269143372379114, 2.808496294743822,
    4.742202266741662, 2.056570680327211, -0.36324152108698193, -2.4756359903018197,
    -1.5130409393293174, -1.5869956161160164, -0.43133007683419866, -0.4575855431061447,
    -1.144734013565968, 1.107675760856366, 2.110755953324001, -1.2724836374441437,
    1.5637396682994906,
])
ANT_GATE_GAIT_TURNS = 1


def ant_gait(params: np.ndarray, time: float) -> np.ndarray:
    """Ant action at ``time`` (s): ``clip(A * sin(2 pi f t + phi) + b, -1, 1)`` per joint."""
    f, amp = params[0], params[1:9]
    phase, offset = params[9:17], params[17:25]
    return np.clip(amp * np.sin(2.0 * math.pi * f * time + phase) + offset, -1.0, 1.0)


# ----------------------------------------------------------------------------------------------
# Measuring one ant's push
# ----------------------------------------------------------------------------------------------
def wall_push_scene(wall_height: float, wall_friction: float) -> tuple[mujoco.MjModel, mujoco.MjData, Ant]:
    """One ant facing a fixed wall 1 m ahead (+x), with a sensor of its contact force on the wall."""
    from coopskill_envs.arenas import floor_arena
    from coopskill_envs.tasks.bar import add_contact_sensor

    scene = floor_arena(view_radius=3.0)
    wall = scene.worldbody.add_body(name="bar", pos=[1.1, 0.0, wall_height / 2.0])
    wall.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 2.0, wall_height / 2.0], priority=1,
        friction=[wall_friction, 0.005, 0.0001], contype=1, conaffinity=0x1FF,
    )
    ant = Ant("ant_0", index=0, base_pos=[0.0, 0.0])
    ant.attach(scene)
    add_contact_sensor(scene, "push", "ant_0/torso", history=0)
    model = scene.compile()
    data = mujoco.MjData(model)
    ant.bind(model)
    return model, data, ant


def wall_push_force(
    model: mujoco.MjModel, data: mujoco.MjData, ant: Ant, params: np.ndarray,
    *, duration: float = 4.0, start_x: float = -0.2,
) -> tuple[float, float, bool]:
    """Run one gait against the wall: (mean push over the second half, peak push, flipped)."""
    mujoco.mj_resetData(model, data)
    data.qpos[ant.qpos_index] = model.qpos0[ant.qpos_index]
    data.qpos[ant.qpos_index[0]] = start_x
    steps = round(duration / model.opt.timestep)
    push = np.empty(steps)
    flipped = False
    for k in range(steps):
        data.ctrl[ant.ctrl_index] = ant_gait(params, k * model.opt.timestep)
        mujoco.mj_step(model, data)
        push[k] = data.sensordata[0]
        flipped |= ant.is_flipped(data)
    return float(push[steps // 2:].mean()), float(push.max()), flipped


def search_push_gait(
    *, seed: int, iterations: int = 40, population: int = 32, elite: int = 6,
    wall_height: float = 0.4, wall_friction: float = 0.25,
) -> tuple[np.ndarray, float]:
    """Cross-entropy search for the gait with the largest sustained push on a fixed wall.

    Gaits that flip the ant score nothing. Returns the best gait and its mean push force over the
    last 2 s of a 4 s run, N.
    """
    model, data, ant = wall_push_scene(wall_height, wall_friction)
    rng = np.random.default_rng(seed)
    mean = std = None
    best, best_force = None, -math.inf
    for _ in range(iterations):
        if mean is None:
            candidates = np.column_stack((
                rng.uniform(0.3, 4.0, population), rng.uniform(0, 2, (population, 8)),
                rng.uniform(-math.pi, math.pi, (population, 8)), rng.uniform(-1, 1, (population, 8)),
            ))
        else:
            candidates = mean + std * rng.standard_normal((population, ANT_GAIT_SIZE))
        candidates[:, 0] = np.clip(candidates[:, 0], 0.2, 6.0)
        runs = [wall_push_force(model, data, ant, c) for c in candidates]
        # A gait that flips the ant does not count: the push of a flipped ant is not repeatable.
        forces = np.array([-math.inf if flipped else mean for mean, _, flipped in runs])
        if forces.max() > best_force:
            best_force, best = float(forces.max()), candidates[int(forces.argmax())].copy()
        top = candidates[np.argsort(forces)[-elite:]]
        mean, std = top.mean(axis=0), top.std(axis=0) + 0.05
    return best, best_force

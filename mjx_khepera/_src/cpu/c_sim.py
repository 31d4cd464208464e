"""MuJoCo C on every core: the compiled arena model and persistent workers that step a batch of worlds.

The drive is kinematic (env.step). Walls that stop the robot or push it out ("stop", "slide") check each moved
pose with MuJoCo C's collision detection (mj_kinematics + mj_collision), as MJX's stages do on the GPU. With
MuJoCo's contact solver ("solver"), MJX writes the step's velocity into qvel before EVERY physics step, and
`mujoco.rollout` can set qvel only in a rollout's initial state; so a batch is stepped one physics step per
rollout call (nstep=1), from states built in numpy. The solver's warm start is carried as MJX carries it
(qacc_warmstart = the last qacc): with semi-implicit Euler, qacc = (qvel_after - qvel_before) / timestep, rebuilt
from the states. Obstacles are mocap bodies, set per world through the rollout's control (mjSTATE_MOCAP_POS).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import time
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor
from typing import NamedTuple

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from mjx_khepera._src.config import EnvConfig
from mjx_khepera._src.cpu.cores import MODES, available_cores
from mjx_khepera._src.sim.arena import box_clearance, compile_model
from mjx_khepera._src.sim.env import ROBOT_GEOM, WEDGE_COSINE

_MOCAP = int(mujoco.mjtState.mjSTATE_MOCAP_POS)
_QPOS, _QVEL = slice(1, 4), slice(4, 7)  # in a FULLPHYSICS state: time, qpos (3), qvel (3)


class Stepper(NamedTuple):
    """One physics worker: a rollout object (its own C pool of nthread threads, or none) and its MjData."""

    rollout: mj_rollout.Rollout
    datas: list
    nthread: int


class CpuSim(NamedTuple):
    """The compiled model and persistent workers (resources, not state). The batch is cut into chunks of at
    least min_chunk worlds, at most one per worker; a worker runs its chunk's whole episodes, sensing to physics.

    mode "processes" (default): nthread worker processes, each with its own model and a `Stepper` without a pool:
        no lock is shared, so numpy's per-call overhead runs in parallel too.
    mode "threads": nthread Python threads in this process (numpy and MuJoCo release the GIL in their loops,
        but every numpy call's Python overhead holds it).
    mode "pool": one Python thread runs numpy on the whole batch; MuJoCo steps it on a C pool of nthread threads
        (`mujoco.rollout`'s persistent pool; numpy is then single-threaded).
    """

    model: mujoco.MjModel
    nthread: int
    mode: str
    steppers: list  # threads: one per thread; pool: one with the C pool; processes: none here (one per worker)
    executor: Executor | None
    min_chunk: int


# MJX's Newton line search with ls_iterations=1 ends where C MuJoCo's needs 3 (measured, benchmarks/NOTES.md:
# with 1 or 2, C lets the robot sink 3-5 mm into walls and its paths part from MJX's at the first contact).
# C stops the search early once converged, so the floor costs nothing measurable.
MIN_C_LS_ITERATIONS = 3
# Fewest worlds per worker: a chunk costs a fixed ~0.6 ms of numpy calls per control step. Processes pay it in
# parallel; threads pay it under the one GIL, so fewer, bigger chunks serve them better.
MIN_CHUNK = {"processes": 16, "threads": 64, "pool": 1}
_WORKER: dict = {}  # in a worker process: its model and stepper, built once by _init_worker


def c_model(cfg: EnvConfig, ls_iterations: int | None = None) -> mujoco.MjModel:
    """arena.compile_model(cfg), the model MJX uses, with C's line search floored at MIN_C_LS_ITERATIONS."""
    model = compile_model(cfg)
    if mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS) != 7:
        raise ValueError("the CPU version expects a FULLPHYSICS state of time, 3 qpos and 3 qvel")
    floor = max(cfg.sim.solver_ls_iterations, MIN_C_LS_ITERATIONS)
    model.opt.ls_iterations = floor if ls_iterations is None else ls_iterations
    return model


def make_stepper(model: mujoco.MjModel, nthread: int = 0) -> Stepper:
    """A rollout object with a C pool of nthread threads (0: none, it steps on the calling thread)."""
    return Stepper(mj_rollout.Rollout(nthread=nthread), [mujoco.MjData(model) for _ in range(max(nthread, 1))], nthread)


def make_sim(
    cfg: EnvConfig,
    nthread: int | None = None,
    mode: str = "processes",
    ls_iterations: int | None = None,
    min_chunk: int | None = None,
) -> CpuSim:
    """The C model (`c_model`) and workers on nthread threads or processes (default: every core this process may
    run on). Close it with `close_sim`."""
    if mode not in MODES:
        raise ValueError(f"mode: one of {MODES}, got {mode!r}")
    nthread = max(1, available_cores() if nthread is None else nthread)
    min_chunk = MIN_CHUNK[mode] if min_chunk is None else min_chunk
    model = c_model(cfg, ls_iterations)
    if mode == "pool":
        return CpuSim(model, nthread, mode, [make_stepper(model, nthread if nthread > 1 else 0)], None, min_chunk)
    if mode == "threads":
        steppers = [make_stepper(model) for _ in range(nthread)]
        return CpuSim(model, nthread, mode, steppers, ThreadPoolExecutor(nthread) if nthread > 1 else None, min_chunk)
    # spawn, not fork: this process runs JAX's threads, and a forked copy of them can deadlock. The workers never
    # touch an accelerator: JAX_PLATFORMS=cpu keeps them off it should anything initialise a backend.
    context = multiprocessing.get_context("spawn")
    executor = ProcessPoolExecutor(nthread, mp_context=context, initializer=_init_worker, initargs=(cfg, ls_iterations))
    with _environ(JAX_PLATFORMS="cpu"):
        list(executor.map(_ready, [0.2] * nthread))  # start every worker now, not inside the first timed call
    return CpuSim(model, nthread, mode, [], executor, min_chunk)


@contextlib.contextmanager
def _environ(**values: str):
    """Environment variables set for the processes started inside the block."""
    saved = {key: os.environ.get(key) for key in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                del os.environ[key]
            else:
                os.environ[key] = value


def _init_worker(cfg: EnvConfig, ls_iterations: int | None) -> None:
    model = c_model(cfg, ls_iterations)
    _WORKER.update(model=model, stepper=make_stepper(model))


def _ready(seconds: float) -> int:
    time.sleep(seconds)
    return os.getpid()


def worker_resources() -> tuple[mujoco.MjModel, Stepper]:
    """In a worker process: its model and stepper."""
    return _WORKER["model"], _WORKER["stepper"]


def close_sim(sim: CpuSim) -> None:
    """Stop the workers (the C pools stop with their rollout objects)."""
    if sim.executor is not None:
        sim.executor.shutdown()
    for stepper in sim.steppers:
        stepper.rollout.close()


NEAR_M = 1e-3  # a move whose body clears every box by more than this asks MuJoCo nothing (it has no contact)


def resolve(
    stepper: Stepper, models: list, mocap: np.ndarray, boxes: np.ndarray, qpos: np.ndarray, moved: np.ndarray,
    mode: str, radius: float, wedge_rule: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """env.resolve for a batch with MuJoCo C's collision detection: the poses (B, 3) after kinematic moves from qpos
    to moved against each world's walls (obstacle centres mocap (B, 1, 3 n), the same as boxes (B, 4 + n, 4)),
    and which moves were blocked; wedge_rule (B,) bool per world (env.resolve). Only the worlds whose body
    (radius) comes near a box ask MuJoCo, one C call each (`near_contacts`); what follows from the contacts is
    numpy over all of them at once."""
    out, blocked = moved.copy(), np.zeros(moved.shape[0], bool)
    index = np.flatnonzero(box_clearance(moved[:, :2], boxes) < radius + NEAR_M)  # the others touch nothing
    if index.size == 0:
        return out, blocked
    touching, push = near_contacts(stepper, models[0], mocap[index], moved[index])
    hit = touching.any(-1)
    if mode == "stop":
        out[index[hit], :2], blocked[index[hit]] = qpos[index[hit], :2], True
        return out, blocked
    mean_push = push.sum(1) / np.maximum(touching.sum(-1), 1)[:, None]  # Webots averages the pushes
    stuck = np.asarray(wedge_rule, bool)[index] & wedged_each(touching, push)
    slid = np.where(stuck[:, None], qpos[index, :2], moved[index, :2] + mean_push)
    out[index, :2] = np.where(hit[:, None], slid, moved[index, :2])
    return out, blocked


def near_contacts(stepper: Stepper, model: mujoco.MjModel, mocap: np.ndarray, poses: np.ndarray):
    """MuJoCo C's contacts of the robot at each pose (K, 3) (obstacle centres mocap (K, 1, 3 n)), padded to the
    most any pose has: (penetrating (K, C) bool, push (K, C, 2) m out of each along its normal, zero where not
    penetrating), as env.contacts gives them for one pose."""
    data, robot = stepper.datas[0], model.geom(ROBOT_GEOM).id
    found = []
    for pose, centres in zip(poses, mocap):
        data.qpos[:] = pose
        data.mocap_pos[:] = centres[0].reshape(-1, 3)
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        contact = data.contact  # arrays over the data.ncon contacts: no Python object per contact
        found.append((contact.dist.copy(), contact.geom[:, 0].copy(), contact.frame[:, :2].copy()))
    width = max(1, max(len(dist) for dist, _, _ in found))
    dist, side, normal = (
        np.full((len(found), width), np.inf),
        np.ones((len(found), width)),
        np.zeros((len(found), width, 2)),
    )
    for k, (d, g, n) in enumerate(found):
        dist[k, : len(d)], side[k, : len(d)], normal[k, : len(d)] = d, np.where(g == robot, -1.0, 1.0), n
    touching = dist < 0.0  # the normal points from geom 1 to geom 2
    return touching, (side * -np.where(touching, dist, 0.0))[..., None] * normal


def wedged_each(touching: np.ndarray, push: np.ndarray) -> np.ndarray:
    """env.wedged for each of K poses at once: touching (K, C), push (K, C, 2) -> (K,) bool."""
    unit = push / np.maximum(np.linalg.norm(push, axis=-1, keepdims=True), 1e-12)
    cosine = unit @ np.swapaxes(unit, -1, -2)
    return np.any((cosine < WEDGE_COSINE) & touching[:, :, None] & touching[:, None, :], axis=(1, 2))


def physics_step(stepper: Stepper, models: list, mocap: np.ndarray, qpos, qvel, warmstart, timestep: float):
    """One mj_step of every world from (qpos, qvel), (B, 3) each, with obstacle centres mocap (B, 1, 3 n) and
    warm start (B, 3); `models` is the rollout's per-world list (B references to the one MjModel).
    Returns (qpos, qvel, qacc) after the step."""
    size = qpos.shape[0]
    state0 = np.zeros((size, 7))
    state0[:, _QPOS], state0[:, _QVEL] = qpos, qvel
    out = np.empty((size, 1, 7))
    chunk = max(1, size // (max(stepper.nthread, 1) * 4))
    stepper.rollout.rollout(
        models, stepper.datas, state0, mocap, control_spec=_MOCAP, skip_checks=True, nstep=1,
        initial_warmstart=np.ascontiguousarray(warmstart), state=out, chunk_size=chunk,
    )  # fmt: skip
    qpos_after, qvel_after = out[:, 0, _QPOS], out[:, 0, _QVEL]
    return qpos_after, qvel_after, (qvel_after - qvel) / timestep

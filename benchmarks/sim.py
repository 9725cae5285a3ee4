"""Simulation speed: real-time factor of physics + impedance control, RGB-D render time, and
the cost of the executor's joint-speed override (a ratio against the same run without it).

Prints one JSON object. ``real_time_factor`` is simulated seconds per second of this process's CPU
time (robust to other load on the machine); ``real_time_factor_wall`` uses wall-clock time.
"""

from __future__ import annotations

import json
import time

import numpy as np
import pybullet as p

from core.robot.control import CartesianImpedance, GravityCompensation
from core.robot.execute import execute_trajectory, min_jerk
from core.robot.scenes import make_scene
from core.robot.world import World


def _timed(fn) -> tuple[float, float]:
    c, w = time.process_time(), time.perf_counter()
    fn()
    return time.process_time() - c, time.perf_counter() - w


def main() -> None:
    out: dict[str, float | str] = {"scene": "tabletop"}
    with World() as world:
        world.load_scene(make_scene("tabletop"))
        imp = CartesianImpedance()
        imp.hold_current(world)
        world.controller = imp
        n = 3000
        delta = np.array([0.1, 0.15, -0.1])

        def track(x0: np.ndarray, d: np.ndarray) -> None:
            for k in range(n):
                b, db = min_jerk(np.array(k / n))
                imp.target_position = x0 + d * b
                imp.target_twist = np.r_[d * db / (n * 1e-3), 0.0, 0.0, 0.0]
                world.step(1)

        runs = []
        for i in range(3):  # best of three: other processes on the machine only slow us down
            imp.hold_current(world)
            x0 = imp.target_position.copy()
            runs.append(_timed(lambda x0=x0, s=(-1) ** i: track(x0, s * delta)))
        cpu = min(r[0] for r in runs)
        wall = min(r[1] for r in runs)
        out["real_time_factor"] = round(n * 1e-3 / cpu, 2)
        out["real_time_factor_wall"] = round(n * 1e-3 / wall, 2)
        out["control_step_us"] = round(cpu / n * 1e6, 1)  # physics + controller, per 1 ms step

        arm = world.arm

        def control_only() -> None:  # read + model + law, without applying (PyBullet would
            for k in range(2000):   # accumulate torque commands issued between two steps)
                arm.read()
                kin = arm.model.kinematics(arm.q, arm.dq, mass=k % imp.refresh == 0)
                imp.torques(kin, arm.q, arm.dq)

        cpu_c = min(_timed(control_only)[0] for _ in range(3))
        out["controller_us"] = round(cpu_c / 2000 * 1e6, 1)
        out["physics_step_us"] = round(out["control_step_us"] - out["controller_us"], 1)

        world.controller = GravityCompensation()
        cpu, _ = _timed(lambda: world.step(2000))
        out["real_time_factor_gravity_comp"] = round(2.0 / cpu, 2)

        pos, quat = world.arm.tcp_pose()
        t = np.linspace(0.0, 10.0, 1001)
        b, _ = min_jerk(t / t[-1])
        traj = pos + b[:, None] * np.array([0.12, 0.25, -0.20])
        res = execute_trajectory(world, t, traj, np.tile(quat, (len(t), 1)), np.full(len(t), 0.08))
        out["tracking_error_max_mm"] = round(res.tracking_error_max * 1e3, 3)
        out["tracking_error_final_mm"] = round(res.tracking_error_final * 1e3, 4)
        out["tracking_result"] = res.reason

        view = p.computeViewMatrix([1.1, 0.0, 0.8], [0.45, 0.0, 0.05], [0, 0, 1])
        proj = p.computeProjectionMatrixFOV(55, 640 / 480, 0.05, 3.0)

        def render() -> None:
            p.getCameraImage(640, 480, view, proj, renderer=p.ER_TINY_RENDERER,
                             physicsClientId=world.client)

        render()
        times = [_timed(render)[1] for _ in range(3)]
        out["render_ms"] = round(1e3 * min(times), 1)
    with World() as world:
        world.load_scene(make_scene("pick_pour"))
        imp = CartesianImpedance()
        imp.hold_current(world)
        world.controller = imp
        for b in world.particles["potted_meat_can"] + list(world.bodies.values()):
            p.changeDynamics(b, -1, activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING,
                             physicsClientId=world.client)
        cpu, _ = _timed(lambda: world.step(2000))
        out["real_time_factor_pour_scene_awake"] = round(2.0 / cpu, 2)
    out["override_cost_ratio"] = _override_cost()
    print(json.dumps(out))


def _override_cost(reps: int = 5) -> float:
    """CPU time of a 6 s execution with the joint-speed override over the same without it
    (best of ``reps`` each, interleaved)."""
    best = {False: np.inf, True: np.inf}
    for _ in range(reps):
        for override in (False, True):
            with World() as world:
                pos, quat = world.arm.tcp_pose()
                t = np.linspace(0.0, 6.0, 601)
                b, _ = min_jerk(t / t[-1])
                traj = pos + b[:, None] * np.array([0.0, 0.15, -0.10])
                args = (t, traj, np.tile(quat, (len(t), 1)), np.full(len(t), 0.08))
                cpu, _ = _timed(lambda w=world, a=args, o=override:
                                execute_trajectory(w, *a, override=o))
                best[override] = min(best[override], cpu)
    return round(best[True] / best[False], 3)


if __name__ == "__main__":
    main()

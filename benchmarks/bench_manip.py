"""Object-centred success of the grip expert per motion and hand, and the cost of a control tick.

Usage: ``python benchmarks/bench_manip.py [--quick] [--stiff] [--hands human,robot] [--scale 1.0]``.
Prints, per hand and motion, the expert's success, progress, failure and metrics
(:mod:`teleop.manip.success`), the physics rate and contact settings, and the wall time of one
control tick (expert + step) beside the bare ``mujoco.mj_step`` calls of that tick. ``--quick`` runs
three motions per hand; ``--stiff`` uses the tuned servos
(:func:`teleop.manip.actuation.tune_servos`); ``--scale`` is the hands' size factor.
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from him.motions import MOTIONS
from teleop.manip import GripExpert, ManipulationTask
from teleop.manip import contact as C
from teleop.manip.objects import LOCKED_OBJECTS


def run(
    hand: str, motion: int, stiff: bool = False, scale: float = 1.0
) -> tuple[object, float, float, float]:
    task = ManipulationTask(hand, motion, stiff_servos=stiff, hand_scale=scale)
    expert = GripExpert(task)
    tick, act = [], []
    while task.t < task.episode_s - 1e-9:
        c0 = time.perf_counter()
        ctrl = expert.act()
        c1 = time.perf_counter()
        task.step(ctrl)
        c2 = time.perf_counter()
        act.append(c1 - c0)
        tick.append(c2 - c0)
    report = task.success()
    # bare physics of one tick, from the same final state
    m, d = task.model, mujoco.MjData(task.model)
    d.qpos[:], d.qvel[:], d.ctrl[:] = task.data.qpos, task.data.qvel, task.data.ctrl
    n = 200
    c0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(m, d, task.substeps)
    bare = (time.perf_counter() - c0) / n
    return report, float(np.median(tick)), float(np.median(act)), bare


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="three motions per hand")
    ap.add_argument("--hands", default="human,robot")
    ap.add_argument("--stiff", action="store_true", help="the tuned servos (ManipulationTask stiff_servos)")
    ap.add_argument("--scale", type=float, default=1.0, help="hand_scale of the tasks (0.85-1.15)")
    args = ap.parse_args()
    motions = [0, 3, 8] if args.quick else [m.id for m in MOTIONS]
    print(f"servos: {'tuned (stiff_servos=True)' if args.stiff else 'as in the hand MJCF'}; "
          f"hand_scale {args.scale:g}")  # fmt: skip
    print(f"physics {C.PHYSICS_HZ:g} Hz, control 100 Hz; cone elliptic, impratio {C.IMPRATIO:g}, friction "
          f"{C.FRICTION}, solref {C.SOLREF}, solimp {C.SOLIMP}, condim {C.CONDIM_ROLLING} for "
          f"{', '.join(C.ROLLING_OBJECTS)} else {C.CONDIM_HELD}")  # fmt: skip
    print(f"start holds: weld (free objects), fixture lock ({', '.join(LOCKED_OBJECTS)}); released from "
          f"the grasp once the grip is established, at the latest {C.GRIP_DEADLINE:g} s later")  # fmt: skip
    print(f"{'hand':6s} {'motion':15s} {'ok':5s} {'progress':>8s} {'failure':11s} {'tick ms':>7s} "
          f"{'expert ms':>9s} {'mj_step ms':>10s}  metrics")  # fmt: skip
    wins: dict[str, int] = {}
    for hand in args.hands.split(","):
        wins[hand] = 0
        for mid in motions:
            r, tick, act, bare = run(hand, mid, args.stiff, args.scale)
            wins[hand] += int(r.success)  # type: ignore[attr-defined]
            metrics = " ".join(f"{k}={v:.3g}" for k, v in r.metrics.items())  # type: ignore[attr-defined]
            print(f"{hand:6s} {MOTIONS[mid].name:15s} {r.success!s:5s} {r.progress:8.2f} "  # type: ignore[attr-defined]
                  f"{r.failure or '-':11s} {1e3 * tick:7.3f} {1e3 * act:9.3f} {1e3 * bare:10.3f}  {metrics}")  # type: ignore[attr-defined]  # fmt: skip
    print("successes: " + ", ".join(f"{h} {n}/{len(motions)}" for h, n in wins.items()))


if __name__ == "__main__":
    main()

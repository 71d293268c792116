"""Fingertip IK on the human-like hand: speed beside plain mink, and tracking of the ten primitives.

Usage: ``python benchmarks/bench_ik.py [--quick] [--hand-length 0.19]``

(a) median solve-and-integrate time per control step, five fingertips: :class:`teleop.sim.ik.FingertipIK`
    with its fast backend and with its mink backend, beside a plain ``mink.solve_ik`` +
    ``Configuration.integrate_inplace`` loop with the same tasks and limits, interleaved on the same
    targets in the same run; the ratios are the fast backend's speed-up and the controller's overhead
    over plain mink, and the largest difference of the fast backend's q from the mink backend's.
(b) kinematic tracking: one IK step per 100 Hz tick, fingertip RMS error per primitive.
(c) actuated tracking: the IK joint targets drive the position actuators, physics steps at the model
    time step (5 substeps per 10 ms), fingertip RMS error against the targets per primitive.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without install

import mink
import numpy as np

from him.motions import MOTION_NAMES
from teleop.primitives import make_primitive, sample
from teleop.sim.hand import HandModel
from teleop.sim.ik import FingertipIK

RATE_HZ = 100.0


def bench_speed(hand: HandModel, n_steps: int) -> tuple[float, float, float, float]:
    """Median seconds per step of (FingertipIK.step fast, FingertipIK.step mink, plain mink loop) on the
    same dynamic_tripod targets, and the largest |q_fast − q_mink| over the steps (rad)."""
    fast = FingertipIK(hand.model, dt=1 / RATE_HZ)
    ik = FingertipIK(hand.model, dt=1 / RATE_HZ, backend="mink")
    _, targets, _ = sample(make_primitive("dynamic_tripod", hand), RATE_HZ)
    cfg = mink.Configuration(hand.model, ik.rest_q)
    tasks = [
        mink.RelativeFrameTask(
            s, "site", "hand_root", "body", position_cost=1.0, orientation_cost=0.0, lm_damping=1.0
        )
        for s in ik.tip_sites
    ]
    posture = mink.PostureTask(hand.model, cost=ik.posture_cost)
    posture.set_target(ik.rest_q)
    all_tasks = [*tasks, posture]
    ours, theirs, plain, dq = [], [], [], 0.0
    for k in range(n_steps):
        x = targets[k % len(targets)]
        if k % len(targets) == 0:
            fast.reset()
            ik.reset()
            cfg.update(ik.rest_q)
        t = time.perf_counter()
        a = fast.step(x)
        t0 = time.perf_counter()
        b = ik.step(x)
        t1 = time.perf_counter()
        for task, p in zip(tasks, x, strict=True):
            task.set_target(mink.SE3.from_translation(p))
        v = mink.solve_ik(cfg, all_tasks, 1 / RATE_HZ, "daqp", limits=ik.limits)
        cfg.integrate_inplace(v, 1 / RATE_HZ)
        t2 = time.perf_counter()
        ours.append(t0 - t)
        theirs.append(t1 - t0)
        plain.append(t2 - t1)
        dq = max(dq, float(np.abs(a.q - b.q).max()))
    return float(np.median(ours)), float(np.median(theirs)), float(np.median(plain)), dq


def track(hand: HandModel, name: str, physics: bool) -> float:
    """Fingertip RMS error in metres over the primitive (all five tips, all ticks)."""
    prim = make_primitive(name, hand)
    _, targets, _ = sample(prim, RATE_HZ)
    ik = FingertipIK(hand.model, dt=1 / RATE_HZ)
    hand.reset()
    substeps = round(1 / RATE_HZ / hand.model.opt.timestep)
    sq = []
    for x in targets:
        res = ik.step(x)
        if physics:
            hand.set_ctrl(res.q[hand.qpos_adr])
            hand.step(substeps)
            err = np.linalg.norm(hand.tip_positions_palm() - x, axis=1)
        else:
            err = res.error
        sq.append(err**2)
    return float(np.sqrt(np.mean(sq)))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer timing steps, physics on three primitives")
    ap.add_argument("--hand-length", type=float, default=0.19, help="hand length in metres (0.17–0.21)")
    args = ap.parse_args(argv)
    hand = HandModel(args.hand_length, scene=False)

    n = 300 if args.quick else 3000
    fast, ours, plain, dq = bench_speed(hand, n)
    print(f"(a) median time per control step, 5 fingertips, {n} steps (hand {args.hand_length} m)")
    print(f"    FingertipIK.step, fast  {fast * 1e3:.3f} ms")
    print(f"    FingertipIK.step, mink  {ours * 1e3:.3f} ms")
    print(f"    plain mink solve+integ  {plain * 1e3:.3f} ms")
    print(f"    mink / fast backend     {ours / fast:.1f}x faster  (target >= 20x)")
    print(f"    mink backend / plain    {ours / plain:.2f}x  (target <= 1.2x)")
    print(f"    fast backend's q vs mink backend's, largest difference {dq:.1e} rad")

    print(f"(b) kinematic tracking at {RATE_HZ:.0f} Hz, fingertip RMS error (target <= 2 mm)")
    worst = 0.0
    for name in MOTION_NAMES:
        e = track(hand, name, physics=False)
        worst = max(worst, e)
        print(f"    {name:15s} {e * 1e3:6.3f} mm")
    print(f"    worst           {worst * 1e3:6.3f} mm  {'OK' if worst <= 2e-3 else 'MISSED'}")

    names = ("pinch", "twiddle", "full_roll") if args.quick else MOTION_NAMES
    print(f"(c) actuated tracking (position actuators, {hand.model.opt.timestep * 1e3:.0f} ms physics), RMS")
    for name in names:
        print(f"    {name:15s} {track(hand, name, physics=True) * 1e3:6.3f} mm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

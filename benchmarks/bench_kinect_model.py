"""Kinect v1 sensor model: accuracy against Nguyen et al.'s σz and the disparity grid, and its speed
beside MuJoCo's raw depth render.

Usage: ``python benchmarks/bench_kinect_model.py [--quick]``

1. Flat fronto-parallel plane at 0.5, 1, 2 and 3 m: standard deviation of the readings over the central
   pixels and many frames vs σz(z, 0) (ratio, must be within ±25 %), and the spacing of the distinct
   depth levels vs z²/(8 f b) (ratio, within ±10 %).
2. Frames per second of MuJoCo's 640 × 480 depth render of a small scene (desk, capsule "fingers",
   camera 0.75 m away with the Kinect's field of view), of render + model on the full frame, and of
   render + model on the 200 × 200 crop around the hand, for each backend of the model (numpy, and
   numba when installed); the model's added time as a fraction of the render (target ≤ 30 %). Medians
   of ``time.perf_counter``, and of the model's CPU time (``time.thread_time``: what the model costs
   when other processes share the cores, which stretch the wall-clock times). The plane check runs on
   the default backend (``HIM_DEPTH_BACKEND``).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import time

import numpy as np

from him.depth.camera import KINECT_V1, crop_around
from him.depth.noise import KINECT_V1_PARAMS, KinectDepthSimulator, depth_step, sigma_z

SCENE = """
<mujoco>
  <visual><global offwidth="640" offheight="480"/></visual>
  <worldbody>
    <light pos="0 0 2"/>
    <geom name="desk" type="plane" size="0.6 0.4 0.01" pos="0 0 0"/>
    <geom type="capsule" fromto="-0.05 0 0.04 0.03 0 0.04" size="0.02"/>
    <geom type="capsule" fromto="0.03 0.03 0.04 0.09 0.04 0.05" size="0.008"/>
    <geom type="capsule" fromto="0.03 0.01 0.04 0.10 0.012 0.05" size="0.008"/>
    <geom type="capsule" fromto="0.03 -0.01 0.04 0.095 -0.012 0.05" size="0.008"/>
    <geom type="capsule" fromto="0.03 -0.03 0.04 0.08 -0.04 0.045" size="0.007"/>
    <geom type="capsule" fromto="-0.02 0.03 0.04 0.03 0.07 0.04" size="0.009"/>
    <camera name="kinect" pos="0 0 0.75" fovy="{fovy}"/>
  </worldbody>
</mujoco>
"""


def plane_check(n_frames: int) -> bool:
    """Plane std and level spacing at four distances; True if all ratios are within tolerance."""
    size = 60
    cam = KINECT_V1.cropped((240 - size // 2, 320 - size // 2), (size, size))
    sim = KinectDepthSimulator(cam)
    ok = True
    print(f"plane check ({n_frames} frames of the central {size}×{size} px, 40×40 px evaluated)")
    print("   z [m]   std [mm]  σz [mm]  ratio   level step [mm]  z²/(8fb) [mm]  ratio")
    for i, z0 in enumerate((0.5, 1.0, 2.0, 3.0)):
        rng = np.random.default_rng(100 + i)
        frames = np.stack([sim.measure_m(np.full(cam.shape, z0, np.float32), rng) for _ in range(n_frames)])
        c = frames[:, 10:-10, 10:-10].astype(np.float64)
        std = c.std()
        ratio_s = std / float(sigma_z(z0))
        # Spacing of the distinct depth levels the readings take within ±2 σ of the plane.
        levels = np.unique(c[np.abs(c - z0) < 2 * float(sigma_z(z0))])
        step = float(np.median(np.diff(levels))) if levels.size > 1 else float("nan")
        expect = float(depth_step(z0, cam.fx, KINECT_V1_PARAMS))
        ratio_q = step / expect
        ok &= abs(ratio_s - 1) <= 0.25 and abs(ratio_q - 1) <= 0.10
        print(
            f"   {z0:4.1f}    {std * 1e3:7.3f}  {float(sigma_z(z0)) * 1e3:7.3f}  {ratio_s:5.3f}"
            f"   {step * 1e3:10.3f}       {expect * 1e3:10.3f}    {ratio_q:5.3f}"
        )
    print(
        "   (levels measured before the uint16 output's 1 mm rounding, which hides the 0.72 mm step at 0.5 m)"
    )
    return ok


def speed_check(n: int) -> None:
    """Render fps alone, with the model on the full frame, with the model on the 200 × 200 crop."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    import mujoco

    model = mujoco.MjModel.from_xml_string(SCENE.format(fovy=KINECT_V1.fovy_deg))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    renderer = mujoco.Renderer(model, 480, 640)
    renderer.enable_depth_rendering()
    far = float(model.vis.map.zfar * model.stat.extent)
    crop_cam = KINECT_V1.cropped((140, 220), (200, 200))
    backends = ["numpy"] + (["numba"] if importlib.util.find_spec("numba") else [])
    sims = {
        b: (KinectDepthSimulator(KINECT_V1, backend=b), KinectDepthSimulator(crop_cam, backend=b))
        for b in backends
    }
    rng = np.random.default_rng(0)

    def render() -> np.ndarray:
        renderer.update_scene(data, camera="kinect")
        return renderer.render()

    # Interleaved, so that load from other processes on the machine hits everything alike.
    t_render: list[float] = []
    t_model = {(b, part): [] for b in backends for part in ("full", "crop")}
    cpu_model = {(b, part): [] for b in backends for part in ("full", "crop")}
    valid = 0.0
    for _ in range(n + 3):
        t0 = time.perf_counter()
        depth = render()
        t_render.append(time.perf_counter() - t0)
        crop, _ = crop_around(depth, (320, 240), 200)
        for b, (sim_full, sim_crop) in sims.items():
            c1, t1 = time.thread_time(), time.perf_counter()
            full = sim_full(depth, rng, far=far)
            c2, t2 = time.thread_time(), time.perf_counter()
            sim_crop(crop, rng, far=far)
            c3, t3 = time.thread_time(), time.perf_counter()
            t_model[b, "full"].append(t2 - t1)
            t_model[b, "crop"].append(t3 - t2)
            cpu_model[b, "full"].append(c2 - c1)
            cpu_model[b, "crop"].append(c3 - c2)
        valid = float(np.mean(full > 0))
    r = float(np.median(t_render[3:])) * 1e3  # warm-up frames (and the first compile) are not counted
    print(f"speed ({n} frames, medians; {valid:.0%} of the full frame has a reading)")
    print(f"   render 640×480 depth                  {r:6.2f} ms  {1e3 / r:6.1f} fps")
    for b in backends:
        f, c = (float(np.median(t_model[b, part][3:])) * 1e3 for part in ("full", "crop"))
        for label, t in (("full frame)", f), ("200×200)   ", c)):
            print(
                f"   [{b:5s}] render + model ({label}  {r + t:6.2f} ms  {1e3 / (r + t):6.1f} fps"
                f"  (model {t:.2f} ms)"
            )
        print(
            f"   [{b:5s}] added by the model: full frame +{f / r:.0%}, crop +{c / r:.0%} of the render"
            f" (ratio {(r + f) / r:.2f}, {(r + c) / r:.2f}; target ≤ +30 %)"
        )
        fc, cc = (float(np.median(cpu_model[b, part][3:])) * 1e3 for part in ("full", "crop"))
        print(f"   [{b:5s}] model CPU time: full frame {fc:.2f} ms, crop {cc:.2f} ms")
    renderer.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer frames (for CI)")
    args = parser.parse_args()
    ok = plane_check(20 if args.quick else 200)
    print(f"   sensor-model check: {'PASS' if ok else 'FAIL'} (std ±25 %, step ±10 %)")
    speed_check(30 if args.quick else 200)


if __name__ == "__main__":
    main()

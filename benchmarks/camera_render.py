"""What the depth camera's renderer settings cost: image size and image kinds.

The camera arm scenario (``arm_depth_camera.yaml`` by default) is built at
each image size; on each, the robot is moved to a new configuration before
every frame (so that SceneGraph's poses change and nothing is served from a
cache) and the RgbdSensor's images are rendered as the DepthRangeSensor
needs them:

- ``depth+label``: the depth image and the label image (two render passes;
  what the shipped pipeline renders: the label image tells the person's
  parts apart);
- ``depth``: the depth image alone (what a pipeline without labels, with the
  self-filter and per-cluster association, would render);
- ``label``: the label image alone.

The kinds and the sizes run interleaved, round by round, so that the
machine's load affects all alike. The baseline is the shipped setting,
``depth+label`` at 320x240: every other setting prints its median
milliseconds per frame and its ratio to the baseline's of the same rounds.
The colour image is never rendered by the pipeline (its port is not
evaluated) and is not measured.

Prints one JSON object.

    python benchmarks/camera_render.py [--scenario arm_depth_camera] [--frames 20]
        [--rounds 5] [--sizes 160x120,320x240,640x480]
"""

import argparse
import json
import os
import platform
import statistics
import time

import numpy as np

from msea_drake.config import with_values
from msea_drake.scenes.arm.diagram import build_arm_diagram
from msea_drake.scenes.arm.scenario import load_arm_scenario
from msea_drake.summary_json import drake_version

KINDS = ("depth+label", "depth", "label")
BASELINE = ("depth+label", "320x240")


def _size(text: str) -> tuple[int, int]:
    width, height = text.lower().split("x")
    return int(width), int(height)


class _Camera:
    """One built diagram at one image size, and a render of one kind."""

    def __init__(self, scenario, size: str):
        width, height = _size(size)
        scenario = with_values(
            scenario, {"sensor.camera.width_px": width, "sensor.camera.height_px": height}
        )
        built = build_arm_diagram(scenario, "MSEA")
        self._diagram = built.diagram
        self._context = built.diagram.CreateDefaultContext()
        self._rgbd = built.diagram.GetSubsystemByName("depth_camera")
        self._rgbd_context = self._rgbd.GetMyContextFromRoot(self._context)
        plant = built.scene.arm.plant
        self._plant = plant
        self._plant_context = plant.GetMyMutableContextFromRoot(self._context)
        self._robot = built.scene.arm.robot_model
        self._home = plant.GetPositions(self._plant_context, self._robot).copy()
        self._frame = 0

    def render_s(self, kind: str) -> float:
        """Wall time (s) of one frame of ``kind``, after a new robot pose."""
        self._frame += 1
        # A sweep of the first two joints: the robot moves in the image.
        q = self._home.copy()
        q[0] += 0.3 * np.sin(0.37 * self._frame)
        q[1] += 0.2 * np.sin(0.23 * self._frame)
        self._plant.SetPositions(self._plant_context, self._robot, q)
        start = time.perf_counter()
        if kind in ("depth+label", "depth"):
            self._rgbd.depth_image_32F_output_port().Eval(self._rgbd_context)
        if kind in ("depth+label", "label"):
            self._rgbd.label_image_output_port().Eval(self._rgbd_context)
        return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="arm_depth_camera")
    parser.add_argument("--frames", type=int, default=20, help="frames per kind, size and round")
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds (>= 3)")
    parser.add_argument("--sizes", default="160x120,320x240,640x480")
    args = parser.parse_args()
    scenario = load_arm_scenario(args.scenario)
    sizes = args.sizes.split(",")
    if BASELINE[1] not in sizes:
        sizes.append(BASELINE[1])
    cameras = {size: _Camera(scenario, size) for size in sizes}
    # The first render of each pass sets VTK up (~0.25 s): not a frame's cost.
    for camera in cameras.values():
        for kind in KINDS:
            camera.render_s(kind)
    per_round = {(kind, size): [] for kind in KINDS for size in sizes}
    for _ in range(max(args.rounds, 3)):
        for size, camera in cameras.items():
            for kind in KINDS:
                times = [camera.render_s(kind) for _ in range(args.frames)]
                per_round[(kind, size)].append(statistics.median(times))
    baseline = per_round[BASELINE]
    settings = []
    for (kind, size), medians in per_round.items():
        ratios = [m / b for m, b in zip(medians, baseline, strict=True)]
        settings.append(
            {
                "images": kind,
                "size": size,
                "ms_per_frame": 1e3 * statistics.median(medians),
                "ratio_vs_baseline": statistics.median(ratios),
                # At the shipped 30.3 Hz (T_s = 33 ms): the share of a
                # real-time second spent rendering.
                "share_of_real_time_at_30hz": statistics.median(medians) / 0.033,
            }
        )
    print(
        json.dumps(
            {
                "scenario": args.scenario,
                "baseline": {"images": BASELINE[0], "size": BASELINE[1]},
                "frames_per_round": args.frames,
                "rounds": max(args.rounds, 3),
                "settings": settings,
                "load_average_1min": os.getloadavg()[0],
                "python": platform.python_version(),
                "drake": drake_version(),
            }
        )
    )


if __name__ == "__main__":
    main()

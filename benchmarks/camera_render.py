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

``deprojection`` times the two ways the person's pixels become world
points (``sensor.camera.deprojection``) on the same frames of the shipped
size: numpy on the person's pixels only, and Drake's C++
``DepthImageToPointCloud`` on the whole image (of which the person's
points are taken), interleaved.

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
from msea_drake.controllers.registry import MSEA
from msea_drake.core.depth_geometry import deproject
from msea_drake.scenes.arm.diagram import build_arm_diagram
from msea_drake.scenes.arm.scenario import load_arm_scenario
from msea_drake.summary_json import drake_version
from msea_drake.systems.depth_range_sensor import DrakeDeprojection, camera_info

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
        built = build_arm_diagram(scenario, MSEA)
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
        sensor = built.stack.sensor
        self.camera = scenario.sensor.camera
        self.X_WC = sensor.X_WC
        self.person_labels = [label for part in sensor.part_labels for label in part]

    def person_pixels(self):
        """(rows, cols, depths) of the person's pixels in a frame at a new pose."""
        self.render_s("depth+label")
        depth = self._rgbd.depth_image_32F_output_port().Eval(self._rgbd_context).data[:, :, 0]
        labels = self._rgbd.label_image_output_port().Eval(self._rgbd_context).data[:, :, 0]
        person = np.isin(labels, self.person_labels) & np.isfinite(depth)
        rows, cols = np.nonzero(person)
        return rows, cols, depth[rows, cols].astype(float)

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


def _deprojection(camera: _Camera, frames: int, rounds: int) -> dict:
    """Milliseconds per frame of the numpy and the Drake deprojection, interleaved."""
    info = camera_info(camera.camera)
    focal = (info.focal_x(), info.focal_y())
    center = (info.center_x(), info.center_y())
    R_WC = camera.X_WC.rotation().matrix()
    p_WC = camera.X_WC.translation()
    drake = DrakeDeprojection(info, camera.X_WC)
    recorded = [camera.person_pixels() for _ in range(frames)]
    times = {"numpy": [], "drake": []}
    for _ in range(rounds):
        for name in times:
            start = time.perf_counter()
            for rows, cols, depth in recorded:
                if name == "numpy":
                    deproject(rows, cols, depth, focal, center) @ R_WC.T + p_WC
                else:
                    drake.points_W(rows, cols, depth)
            times[name].append((time.perf_counter() - start) / len(recorded))
    numpy_s = statistics.median(times["numpy"])
    drake_s = statistics.median(times["drake"])
    return {
        "size": f"{info.width()}x{info.height()}",
        "person_pixels_median": int(statistics.median(len(r[0]) for r in recorded)),
        "numpy_ms_per_frame": 1e3 * numpy_s,
        "drake_ms_per_frame": 1e3 * drake_s,
        "drake_over_numpy": drake_s / numpy_s,
    }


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
    deprojection = _deprojection(cameras[BASELINE[1]], args.frames, max(args.rounds, 3))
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
                "deprojection": deprojection,
                "load_average_1min": os.getloadavg()[0],
                "python": platform.python_version(),
                "drake": drake_version(),
            }
        )
    )


if __name__ == "__main__":
    main()

"""A simulated exteroceptive range sensor: the robot-obstacle gap d_S.

The paper's robot "is equipped with an exteroceptive sensor that measures the
distance to an obstacle d_S" (Section II) that enters the safety metric
through eq. (7) (dbar = min(d_S, d_P)) and the estimator of eq. (11).

``RangeSensor`` reads the gap from SceneGraph as the signed distance between
the robot's and the obstacle's collision geometries (in the 1-DOF scene,
exactly x_O - x_R: positive when apart, minus the penetration in contact) and
adds Gaussian noise. Samples can be dropped with a given probability, and gaps
beyond the sensor's maximum range are not measured; either way the ``valid``
output is 0 and ``range_m`` is NaN, as a real sensor reports no number, and
downstream estimators must skip such samples.

All randomness lives in the Context: the noise and the dropout draws come from
two Drake ``RandomSource`` systems (Gaussian and uniform) sampled every sensor
period, so ``diagram.SetRandomContext(context, RandomGenerator(seed))`` makes
a run reproducible and two Contexts of one Diagram independent.

Timing: the outputs are computed from the current geometry and the random
samples currently held, so a consumer that samples every T_s on the same
grid as the random sources (offset 0) gets a fresh, independent sample each
tick, taken at its own tick time, with no added delay.
"""

import math
from typing import Protocol

import numpy as np
from pydrake.common import RandomDistribution
from pydrake.common.value import AbstractValue
from pydrake.geometry import GeometryId, QueryObject, SceneGraph
from pydrake.systems.framework import (
    BasicVector,
    Context,
    DiagramBuilder,
    EventStatus,
    InputPort,
    LeafSystem,
    OutputPort,
    ValueProducer,
)
from pydrake.systems.primitives import RandomSource

from msea_drake.core.validation import (
    require_in_range,
    require_non_negative,
    require_positive,
)

#: Layout of one obstacle's row of the ``closest_pairs`` output: the signed
#: gap (m), the unit normal u from the robot towards the obstacle, the
#: robot's and the obstacle's witness points in world (m), the index of the
#: robot geometry the robot's point lies on (into ``robot_geometry_ids``),
#: and that point in the geometry's own frame (m).
CLOSEST_PAIR_FIELDS = (
    "gap_m",
    "normal_x",
    "normal_y",
    "normal_z",
    "robot_point_x_m",
    "robot_point_y_m",
    "robot_point_z_m",
    "obstacle_point_x_m",
    "obstacle_point_y_m",
    "obstacle_point_z_m",
    "robot_geometry_index",
    "robot_point_in_geometry_x_m",
    "robot_point_in_geometry_y_m",
    "robot_point_in_geometry_z_m",
)
#: Floats per obstacle in ``closest_pairs``.
CLOSEST_PAIR_SIZE = len(CLOSEST_PAIR_FIELDS)


# Built once: constructing an EventStatus costs a pybind call.
_SUCCEEDED = EventStatus.Succeeded()


def _pair_closest_points(query_object, robot_id, obstacle_id):
    """The pair's SignedDistancePair, or None where Drake's narrow phase fails.

    FCL's GJK/EPA can throw for two capsules within ~1e-14 m of touching
    (measured in a 200-sample arm campaign: "The origin is outside of the
    polytope by 4.2e-15 ... This should already have been identified as
    separating"). A sensor must not end the simulation: that pair then has
    no reading, and an obstacle without any reads as a missing sample (the
    estimator's fail-safe).
    """
    try:
        return query_object.ComputeSignedDistancePairClosestPoints(robot_id, obstacle_id)
    except RuntimeError:
        return None


def _closest_of(query_object, pairs: tuple):
    """(SignedDistancePair, its position in ``pairs``): the first of least distance.

    The pair is None when no pair of the obstacle could be queried
    (:func:`_pair_closest_points`).
    """
    best = None
    best_position = 0
    for position, (_, robot_id, obstacle_id) in enumerate(pairs):
        pair = _pair_closest_points(query_object, robot_id, obstacle_id)
        if pair is not None and (best is None or pair.distance < best.distance):
            best, best_position = pair, position
    return best, best_position


def _pair_row(query_object, best, robot_index: int, robot_id=None, poses=None) -> list:
    """One obstacle's ``CLOSEST_PAIR_FIELDS`` from its closest pair (robot = A).

    ``robot_id`` is A's GeometryId when the caller knows it (it asked for
    the pair robot first), saving the attribute read; ``poses`` maps the
    robot geometry's index (an int hashes faster than a GeometryId) to the
    rows of its [R | p] in world, filled as the rows are made, so one call
    per tick that makes several rows on the same robot geometry reads its
    pose once (the same floats).
    """
    if best is None:
        # No reading (the narrow phase failed): NaN everywhere, a missing
        # sample downstream; a NaN geometry index selects the TCP.
        return [math.nan] * CLOSEST_PAIR_SIZE
    # The normal nhat_BA_W points from the obstacle to the robot. Plain
    # floats, unrolled: this runs once per obstacle and tick.
    distance = best.distance
    nx, ny, nz = best.nhat_BA_W.tolist()
    x, y, z = best.p_ACa.tolist()
    if robot_id is None:
        robot_id = best.id_A
    # X_WA p_ACa in plain floats: RigidTransform @ ndarray costs ~3x more
    # through pybind's overload resolution (measured).
    if poses is None:
        X_WA = query_object.GetPoseInWorld(robot_id).GetAsMatrix34().tolist()
    else:
        X_WA = poses.get(robot_index)
        if X_WA is None:
            X_WA = query_object.GetPoseInWorld(robot_id).GetAsMatrix34().tolist()
            poses[robot_index] = X_WA
    r0, r1, r2 = X_WA
    px = r0[0] * x + r0[1] * y + r0[2] * z + r0[3]
    py = r1[0] * x + r1[1] * y + r1[2] * z + r1[3]
    pz = r2[0] * x + r2[1] * y + r2[2] * z + r2[3]
    # Drake's SignedDistancePair guarantees p_WCa - p_WCb = distance
    # nhat_BA_W, which saves the obstacle's pose and a transform; at distance
    # 0 the normal may be NaN, then Cb is mapped.
    ox = px - distance * nx
    oy = py - distance * ny
    oz = pz - distance * nz
    if not math.isfinite(ox + oy + oz):
        ox, oy, oz = _transform_point(query_object.GetPoseInWorld(best.id_B), best.p_BCb.tolist())
    return [distance, -nx, -ny, -nz, px, py, pz, ox, oy, oz, float(robot_index), x, y, z]


def _transform_point(X_WA, p_A: list) -> list:
    """X_WA p_A (m) as a list of floats."""
    return [
        row[0] * p_A[0] + row[1] * p_A[1] + row[2] * p_A[2] + row[3]
        for row in X_WA.GetAsMatrix34().tolist()
    ]


def _geometry_tuple(name: str, ids) -> tuple:
    if isinstance(ids, GeometryId):
        return (ids,)
    ids = tuple(ids)
    if not ids or not all(isinstance(one, GeometryId) for one in ids):
        raise ValueError(f"{name} = {ids!r} is not allowed: it must be GeometryIds (at least one)")
    return ids


class RangeSensor(LeafSystem):
    """Noisy, dropping range sensor from the robot to each of N obstacles.

    For obstacle i the range is the smallest signed distance between any of
    the robot's geometries and any of the obstacle's geometries; the closest
    pair also gives the unit contact normal u_i (from the robot towards the
    obstacle) and the two witness points. Noise and dropouts apply to the
    range only; the geometry outputs are the noise-free closest pair (the
    arm's projection needs the point and the direction, not a range).

    Input ports:
        geometry_query: SceneGraph's QueryObject (abstract).
        noise: Standard normal samples n (dimensionless, size N), held per
            period.
        dropout_uniform: Uniform samples in [0, 1) (size N), held per period.

    Output ports:
        range_m: d_S,i = signed distance + sigma n_i (m, size N), NaN where
            invalid.
        valid: 1.0 for a measurement, 0.0 where the sample is dropped
            (u < p) or the true gap exceeds ``max_range_m`` (size N).
        contact_normal_W: u_i, unit vector in world from the robot's witness
            point towards the obstacle's (size 3 N).
        robot_witness_W: the robot's closest point to obstacle i, in world
            (m, size 3 N).
        obstacle_witness_W: obstacle i's closest point to the robot, in world
            (m, size 3 N).
        closest_pairs: N rows of ``CLOSEST_PAIR_FIELDS``: the above plus the
            robot geometry the robot's point lies on and the point in that
            geometry's frame (size 14 N).
    """

    def __init__(
        self,
        robot_geometry_ids,
        obstacle_geometry_ids,
        noise_std_m: float = 0.0,
        dropout_probability: float = 0.0,
        max_range_m: float = math.inf,
        association_period_s: float | None = None,
        exact_within_m: float = 0.0,
        broadphase_distance_m: float | None = None,
    ) -> None:
        """Builds the sensor.

        Args:
            robot_geometry_ids: The robot's geometries (proximity role): one
                GeometryId or a sequence of them.
            obstacle_geometry_ids: Per obstacle, its geometries: one
                GeometryId (one obstacle), or a sequence whose items are a
                GeometryId or a sequence of GeometryIds (one per obstacle).
            noise_std_m: sigma (m), >= 0.
            dropout_probability: p in [0, 1].
            max_range_m: Largest measurable true gap (m), > 0 (inf: none).
            association_period_s: None: the geometry outputs search every
                robot/obstacle geometry pair at each evaluation. A period
                T (s) > 0: every T (from t = 0) a full search associates
                each obstacle with its closest pair, kept in the state, and
                in between the geometry outputs track that pair only (one
                query per obstacle instead of one per pair) while it is
                farther than ``exact_within_m``. The ranges are always the
                full search's. Only matters with several pairs per obstacle.
            exact_within_m: with an association period, the gap (m) >= 0
                below which the geometry outputs search every pair anyway.
                The default 0 does so in contact (gap < 0), where the axis
                is the contact normal. (0.05 m measured almost no saving on
                the arm: MSEA spends most of a run within 5 cm of the hand.)
            broadphase_distance_m: None: the full search queries every pair
                itself. A distance D (m) > 0 (needs an association period):
                the full search is one SceneGraph query of every unfiltered
                pair within D (``ComputeSignedDistancePairwiseClosestPoints``,
                SceneGraph's broadphase in C++; the scene's collision filters
                keep robot-robot, obstacle-obstacle and table pairs out of it),
                and the closest of them is re-queried for its row. An
                obstacle with no pair within D keeps its associated pair
                (its gap then exceeds D: a range beyond d_P, so eq. (7)'s
                dbar = d_P as with the exact gap), and once every N periods
                (N obstacles, in turn) it is searched pair by pair so that
                its association follows the robot. Choose D above
                d_P plus the travel of one estimator window.

        Raises:
            ValueError: If a parameter is out of range.
        """
        super().__init__()
        self._robot_geometry_ids = _geometry_tuple("robot_geometry_ids", robot_geometry_ids)
        if isinstance(obstacle_geometry_ids, GeometryId):
            obstacle_geometry_ids = [obstacle_geometry_ids]
        self._obstacle_geometry_ids = tuple(
            _geometry_tuple(f"obstacle_geometry_ids[{i}]", ids)
            for i, ids in enumerate(obstacle_geometry_ids)
        )
        if not self._obstacle_geometry_ids:
            raise ValueError(
                "obstacle_geometry_ids = () is not allowed: give at least one obstacle"
            )
        self._pairs = tuple(
            tuple(
                (index, robot, obstacle)
                for index, robot in enumerate(self._robot_geometry_ids)
                for obstacle in ids
            )
            for ids in self._obstacle_geometry_ids
        )
        count = len(self._obstacle_geometry_ids)
        self._noise_std_m = require_non_negative("noise_std_m", noise_std_m)
        self._dropout_probability = require_in_range(
            "dropout_probability", dropout_probability, 0.0, 1.0
        )
        max_range_m = float(max_range_m)
        if max_range_m != math.inf:
            require_positive("max_range_m", max_range_m)
        self._max_range_m = max_range_m
        self._query_port = self.DeclareAbstractInputPort(
            "geometry_query", AbstractValue.Make(QueryObject())
        )
        self._noise_port = self.DeclareVectorInputPort("noise", count)
        self._dropout_port = self.DeclareVectorInputPort("dropout_uniform", count)
        self._associated = association_period_s is not None and any(
            len(pairs) > 1 for pairs in self._pairs
        )
        if association_period_s is not None:
            require_positive("association_period_s", association_period_s)
        self._exact_within_m = require_non_negative("exact_within_m", exact_within_m)
        self._association_index = None
        self._broadphase_distance_m = None
        if broadphase_distance_m is not None:
            self._broadphase_distance_m = require_positive(
                "broadphase_distance_m", broadphase_distance_m
            )
            if association_period_s is None:
                raise ValueError(
                    f"broadphase_distance_m = {broadphase_distance_m!r} is not allowed: it "
                    "needs an association_period_s (far obstacles keep their associated pair)"
                )
            self._association_period_s = float(association_period_s)
        # (robot, obstacle) geometry pair, either order -> (obstacle, position).
        self._pair_positions = {}
        for obstacle_index, pairs in enumerate(self._pairs):
            for position, (_, robot_id, obstacle_id) in enumerate(pairs):
                self._pair_positions[(robot_id, obstacle_id)] = (obstacle_index, position)
                self._pair_positions[(obstacle_id, robot_id)] = (obstacle_index, position)
        if self._associated:
            # Per obstacle the position of its associated pair (-1: none
            # yet, search), updated every period from a full search.
            self._association_index = self.DeclareDiscreteState(BasicVector(np.full(count, -1.0)))
        self._held_rows = None
        if self._broadphase_distance_m is not None and self._associated:
            # The full search's rows and, per obstacle, 1.0 where it had no
            # pair within D: between searches such an obstacle's geometry
            # row is held (no query per tick for the far parts of a person).
            self._held_rows = self.DeclareDiscreteState(
                BasicVector(np.zeros((CLOSEST_PAIR_SIZE + 1) * count))
            )
        # The closest pairs (noise-free) of a full search, with each one's
        # position in the obstacle's pair list; the measurements use them.
        search_prerequisites = {self._query_port.ticket()}
        if self._broadphase_distance_m is not None and self._associated:
            search_prerequisites |= {
                self.discrete_state_ticket(self._association_index),
                self.time_ticket(),
            }
        self._search_cache = self.DeclareCacheEntry(
            description="closest pairs (CLOSEST_PAIR_FIELDS) x N, full search",
            value_producer=ValueProducer(
                allocate=lambda: AbstractValue.Make((np.zeros(CLOSEST_PAIR_SIZE * count), ())),
                calc=self._calc_search
                if self._broadphase_distance_m is None or not self._associated
                else self._calc_broadphase_search,
            ),
            prerequisites_of_calc=search_prerequisites,
        )
        if self._associated:
            self.DeclareInitializationDiscreteUpdateEvent(self._associate)
            self.DeclarePeriodicDiscreteUpdateEvent(association_period_s, 0.0, self._associate)
            self._geometry_cache = self.DeclareCacheEntry(
                description="closest pairs (CLOSEST_PAIR_FIELDS) x N, associated pairs",
                value_producer=ValueProducer(
                    allocate=lambda: AbstractValue.Make(np.zeros(CLOSEST_PAIR_SIZE * count)),
                    calc=self._calc_tracked,
                ),
                prerequisites_of_calc={
                    self._query_port.ticket(),
                    self.discrete_state_ticket(self._association_index),
                    *(
                        ()
                        if self._held_rows is None
                        else (self.discrete_state_ticket(self._held_rows),)
                    ),
                },
            )
            geometry_ticket = self._geometry_cache.ticket()
        else:
            geometry_ticket = self._search_cache.ticket()
        self._measurement_cache = self.DeclareCacheEntry(
            description="range measurement [range_m x N, valid x N]",
            value_producer=ValueProducer(
                allocate=lambda: AbstractValue.Make(np.zeros(2 * count)),
                calc=self._calc_measurement_value,
            ),
            prerequisites_of_calc={self.all_input_ports_ticket()},
        )
        self._range_port = self.DeclareVectorOutputPort(
            "range_m",
            count,
            lambda context, output: output.SetFromVector(
                self._measurement_cache.Eval(context)[:count]
            ),
            prerequisites_of_calc={self._measurement_cache.ticket()},
        )
        self._valid_port = self.DeclareVectorOutputPort(
            "valid",
            count,
            lambda context, output: output.SetFromVector(
                self._measurement_cache.Eval(context)[count:]
            ),
            prerequisites_of_calc={self._measurement_cache.ticket()},
        )
        for name, offset in (
            ("contact_normal_W", 1),
            ("robot_witness_W", 4),
            ("obstacle_witness_W", 7),
        ):
            self.DeclareVectorOutputPort(
                name,
                3 * count,
                lambda context, output, o=offset: output.SetFromVector(
                    self._geometry_rows(context)
                    .reshape(count, CLOSEST_PAIR_SIZE)[:, o : o + 3]
                    .ravel()
                ),
                prerequisites_of_calc={geometry_ticket},
            )
        # Everything above in one vector: a consumer that needs several of
        # them (the arm's projection, every tick) pays one port read.
        self.DeclareVectorOutputPort(
            "closest_pairs",
            CLOSEST_PAIR_SIZE * count,
            lambda context, output: output.set_value(self._geometry_rows(context)),
            prerequisites_of_calc={geometry_ticket},
        )

    @property
    def num_obstacles(self) -> int:
        """N, the number of range channels."""
        return len(self._obstacle_geometry_ids)

    @property
    def robot_geometry_ids(self) -> tuple:
        """The robot's geometries, in the order ``robot_geometry_index`` counts."""
        return self._robot_geometry_ids

    @property
    def noise_std_m(self) -> float:
        """sigma (m)."""
        return self._noise_std_m

    @property
    def dropout_probability(self) -> float:
        """p (dimensionless)."""
        return self._dropout_probability

    @property
    def max_range_m(self) -> float:
        """Largest measurable gap (m)."""
        return self._max_range_m

    def get_geometry_query_input_port(self) -> InputPort:
        """QueryObject input (abstract)."""
        return self._query_port

    def get_noise_input_port(self) -> InputPort:
        """Standard normal noise sample input (dimensionless)."""
        return self._noise_port

    def get_dropout_input_port(self) -> InputPort:
        """Uniform [0, 1) sample input deciding dropouts."""
        return self._dropout_port

    def get_range_output_port(self) -> OutputPort:
        """Measured range d_S (m), NaN when invalid."""
        return self._range_port

    def get_valid_output_port(self) -> OutputPort:
        """1.0 for a valid measurement, else 0.0."""
        return self._valid_port

    def true_gap_m(self, context: Context, index: int = 0) -> float:
        """The noise-free signed distance (m) to obstacle ``index``."""
        return float(self._search_cache.Eval(context)[0][CLOSEST_PAIR_SIZE * index])

    def _geometry_rows(self, context: Context) -> np.ndarray:
        """The geometry outputs' rows: the associated pairs', or the full search's."""
        if self._associated:
            return self._geometry_cache.Eval(context)
        return self._search_cache.Eval(context)[0]

    def _calc_search(self, context: Context, value) -> None:
        query_object = self._query_port.Eval(context)
        rows = []
        positions = []
        poses = {}
        for pairs in self._pairs:
            best, position = _closest_of(query_object, pairs)
            index, robot_id = pairs[position][:2]
            rows.extend(_pair_row(query_object, best, index, robot_id, poses))
            positions.append(position)
        value.set_value((np.array(rows), tuple(positions)))

    def _calc_broadphase_search(self, context: Context, value) -> None:
        query_object = self._query_port.Eval(context)
        count = len(self._pairs)
        # The closest pair within D of each obstacle: (distance, position).
        nearest = [None] * count
        try:
            candidates = query_object.ComputeSignedDistancePairwiseClosestPoints(
                self._broadphase_distance_m
            )
            searched = True
        except RuntimeError:
            # The narrow phase failed (see _pair_closest_points): every
            # obstacle is searched pair by pair this time.
            candidates, searched = (), False
        for pair in candidates:
            found = self._pair_positions.get((pair.id_A, pair.id_B))
            if found is None:  # not robot x obstacle (the scene's filters keep them out)
                continue
            obstacle_index, position = found
            best = nearest[obstacle_index]
            # The first of least distance, as the pair-by-pair search.
            if best is None or (pair.distance, position) < best:
                nearest[obstacle_index] = (pair.distance, position)
        association = context.get_discrete_state(self._association_index).get_value().tolist()
        # The period's index (the small offset: t = k T exactly, in floats).
        turn = math.floor(context.get_time() / self._association_period_s + 1e-6) % count
        rows = []
        positions = []
        poses = {}
        for obstacle_index, pairs in enumerate(self._pairs):
            position = -1
            if nearest[obstacle_index] is not None:
                position = nearest[obstacle_index][1]
            elif (
                searched
                and obstacle_index != turn
                and 0 <= association[obstacle_index] < len(pairs)
            ):
                position = int(association[obstacle_index])
            best = None
            if position >= 0:
                # Robot first, the same call as the pair-by-pair search.
                index, robot_id, obstacle_id = pairs[position]
                best = _pair_closest_points(query_object, robot_id, obstacle_id)
            if best is None:
                best, position = _closest_of(query_object, pairs)
                index, robot_id = pairs[position][:2]
            rows.extend(_pair_row(query_object, best, index, robot_id, poses))
            positions.append(position)
        far = tuple(1.0 if found is None and searched else 0.0 for found in nearest)
        value.set_value((np.array(rows), tuple(positions), far))

    def _calc_tracked(self, context: Context, value) -> None:
        query_object = self._query_port.Eval(context)
        association = context.get_discrete_state(self._association_index).get_value().tolist()
        held = None
        if self._held_rows is not None:
            held = context.get_discrete_state(self._held_rows).get_value().tolist()
            far = held[CLOSEST_PAIR_SIZE * len(self._pairs) :]
        rows = []
        poses = {}
        for obstacle_index, pairs in enumerate(self._pairs):
            position = association[obstacle_index]
            if held is not None and far[obstacle_index] > 0.5:
                # Beyond D at the last search: that search's row (at most
                # one sensor period old; the robot point is in its geometry's
                # frame, so the projection still uses the current pose).
                start = CLOSEST_PAIR_SIZE * obstacle_index
                rows.extend(held[start : start + CLOSEST_PAIR_SIZE])
                continue
            best = None
            if 0 <= position < len(pairs):
                index, robot_id, obstacle_id = pairs[int(position)]
                best = _pair_closest_points(query_object, robot_id, obstacle_id)
            # In contact (or within exact_within_m) the axis is the contact
            # normal: no lag there, search every pair (also for a NaN gap).
            if best is None or not (best.distance >= self._exact_within_m):
                best, found = _closest_of(query_object, pairs)
                index, robot_id = pairs[found][:2]
            rows.extend(_pair_row(query_object, best, index, robot_id, poses))
        value.set_value(np.array(rows))

    def _associate(self, context: Context, discrete_state):
        search = self._search_cache.Eval(context)
        discrete_state.set_value(self._association_index, np.array(search[1], dtype=float))
        if self._held_rows is not None:
            discrete_state.set_value(self._held_rows, np.concatenate((search[0], search[2])))
        return _SUCCEEDED

    def _calc_measurement_value(self, context: Context, value) -> None:
        geometry = self._search_cache.Eval(context)[0]
        noise = self._noise_port.Eval(context)
        uniform = self._dropout_port.Eval(context)
        count = self.num_obstacles
        measurement = np.empty(2 * count)
        for i in range(count):
            gap_m = float(geometry[CLOSEST_PAIR_SIZE * i])
            # A NaN draw (never expected from RandomSource) counts as dropped,
            # the safe side for the consumer.
            dropped = not (uniform[i] >= self._dropout_probability) or not math.isfinite(noise[i])
            out_of_range = not (gap_m <= self._max_range_m)
            if dropped or out_of_range:
                measurement[i], measurement[count + i] = math.nan, 0.0
            else:
                measurement[i] = gap_m + self._noise_std_m * float(noise[i])
                measurement[count + i] = 1.0
        value.set_value(measurement)


class RangeSensorScene(Protocol):
    """What ``add_range_sensor`` needs from a scene (any ``Scene``).

    A scene may also have ``sensor_broadphase_distance_m`` (m or None).
    """

    scene_graph: SceneGraph
    robot_geometry_ids: tuple
    obstacles: tuple


def add_range_sensor(
    builder: DiagramBuilder,
    scene: RangeSensorScene,
    sigma_m: float,
    sample_period_s: float,
    dropout_probability: float = 0.0,
    max_range_m: float = math.inf,
    *,
    name: str = "range_sensor",
    association_period_s: float | None = None,
    broadphase_distance_m: float | None = None,
) -> RangeSensor:
    """Adds a RangeSensor with its two random sources and wires them.

    Args:
        builder: The builder holding ``scene``.
        scene: Provides the SceneGraph, the robot's geometries and the
            obstacles' (``robot_geometry_ids``, ``obstacles[i].geometry_ids``).
        sigma_m: Noise standard deviation (m), >= 0.
        sample_period_s: Sensor period T_s (s), > 0: a new noise and dropout
            draw every T_s.
        dropout_probability: Probability p in [0, 1] that a sample is dropped.
        max_range_m: Largest measurable gap (m), > 0 (inf: unlimited).
        name: Name of the sensor system (sources get suffixes).
        association_period_s: see :class:`RangeSensor` (None: search every
            pair at every evaluation).
        broadphase_distance_m: see :class:`RangeSensor`; None: the scene's
            ``sensor_broadphase_distance_m`` if it has one (the arm scene),
            else every pair is queried one by one.

    Returns:
        The sensor; seed a run with
        ``diagram.SetRandomContext(context, RandomGenerator(seed))``.
    """
    sample_period_s = require_positive("sample_period_s", sample_period_s)
    if broadphase_distance_m is None:
        broadphase_distance_m = getattr(scene, "sensor_broadphase_distance_m", None)
    if association_period_s is None:
        broadphase_distance_m = None  # the broadphase needs the association
    sensor = builder.AddNamedSystem(
        name,
        RangeSensor(
            scene.robot_geometry_ids,
            [obstacle.geometry_ids for obstacle in scene.obstacles],
            noise_std_m=sigma_m,
            dropout_probability=dropout_probability,
            max_range_m=max_range_m,
            association_period_s=association_period_s,
            broadphase_distance_m=broadphase_distance_m,
        ),
    )
    noise_source = builder.AddNamedSystem(
        f"{name}_noise",
        RandomSource(RandomDistribution.kGaussian, sensor.num_obstacles, sample_period_s),
    )
    dropout_source = builder.AddNamedSystem(
        f"{name}_dropout",
        RandomSource(RandomDistribution.kUniform, sensor.num_obstacles, sample_period_s),
    )
    builder.Connect(
        scene.scene_graph.get_query_output_port(),
        sensor.get_geometry_query_input_port(),
    )
    builder.Connect(noise_source.get_output_port(), sensor.get_noise_input_port())
    builder.Connect(dropout_source.get_output_port(), sensor.get_dropout_input_port())
    return sensor

"""Where a diagram's time goes: every Python callback, its calls and CPU time a tick.

``instrumented()`` is a context manager: the Python LeafSystems built inside
it have every callback the Simulator can call wrapped with a counter and an
exclusive thread-CPU timer (a callback's time excludes the callbacks it
triggers, e.g. an output port that evaluates a cache entry). Wrapped are the
calcs of vector and abstract output ports, of cache entries (``ValueProducer``)
and the handlers of discrete-update and publish events. ``split_per_tick``
turns the counts into a JSON-ready table per system: for each callback its
calls per control tick (1.0 = once a tick; more means it runs again within a
tick: a cache miss, a port read by several consumers, a publish event) and
its CPU microseconds per tick, and ``rest_us_per_tick``: the time outside
every Python callback (the plant, SceneGraph, the C++ systems, the Simulator
and Drake's own port and cache bookkeeping). Inside a callback three kinds of
nested calls are booked apart, under the system that makes them: its input
ports' evaluation (``input:<port>``: upstream work, C++ systems included),
the pure-Python laws of ``msea_drake.core`` (``core:<name>``) and the Drake
calls of the arm's model and the sensor's queries (``drake:<name>``); what
is left is the callback's glue (port reads, state writes, the arithmetic
around them). The modules of the systems must be imported before the block.

Only the benchmarks use it (no timed asserts anywhere). A wrapper costs
about a microsecond of CPU time a call (two clock reads, each a system call),
measured per run by ``CallbackSplit.calibrate`` and taken out of the frame
that paid it (``instrumentation_us_per_tick``); the instrumented run is still
slower than the timed ones (the cold caches), so its figures are for the
split, not for the ratios.
"""

import contextlib
import functools
import importlib
import sys
import time

from pydrake.systems import framework

_CLOCK = time.thread_time

# LeafSystem methods that take a callback: (name, index of the callback among
# the positional arguments, its keyword).
_OUTPUT_PORTS = (
    ("DeclareVectorOutputPort", 2, "calc"),
    ("DeclareAbstractOutputPort", 2, "calc"),
)
_EVENTS = (
    ("DeclarePeriodicDiscreteUpdateEvent", 2, "update"),
    ("DeclareInitializationDiscreteUpdateEvent", 0, "update"),
    ("DeclarePeriodicPublishEvent", 2, "publish"),
    ("DeclareInitializationPublishEvent", 0, "publish"),
    ("DeclareForcedPublishEvent", 0, "publish"),
    ("DeclarePerStepPublishEvent", 0, "publish"),
    ("DeclarePerStepDiscreteUpdateEvent", 0, "update"),
)


# Pure-Python core functions as the systems' modules imported them.
_CORE_FUNCTIONS = (
    ("msea_drake.systems.stage_fsm", "safety_metric"),
    ("msea_drake.systems.stage_fsm", "critical_safety_metric"),
    ("msea_drake.systems.stage_fsm", "step_fsm"),
    # Inside eq. (7): d_R (eqs. 8-9) and d_O (eq. 10).
    ("msea_drake.core.metric", "braking_distance_m"),
    ("msea_drake.core.metric", "obstacle_bubble_m"),
    ("msea_drake.systems.perception", "push_to_window"),
    ("msea_drake.systems.perception", "estimate_at_time"),
    ("msea_drake.systems.arm_task_controller", "project_axes"),
)
# Modules whose controller classes' ``step`` is the law of a tick.
_CORE_CONTROLLER_MODULES = (
    "msea_drake.core.controllers",
    "msea_drake.core.ssm",
    "msea_drake.core.pfl",
)
# Drake methods the systems call per tick (C++ work behind one pybind call).
_DRAKE_METHODS = (
    (
        "pydrake.multibody.plant",
        "MultibodyPlant",
        (
            "SetPositionsAndVelocities",
            "CalcMassMatrix",
            "CalcGravityGeneralizedForces",
            "CalcBiasTerm",
            "CalcJacobianSpatialVelocity",
            "CalcJacobianTranslationalVelocity",
        ),
    ),
    ("pydrake.multibody.tree", "Frame", ("CalcPoseInWorld",)),
    (
        "pydrake.geometry",
        "QueryObject",
        (
            "ComputeSignedDistancePairClosestPoints",
            "ComputeSignedDistancePairwiseClosestPoints",
            "GetPoseInWorld",
        ),
    ),
)


class CallbackSplit:
    """Counts and exclusive CPU time of every wrapped callback.

    Attributes:
        records: per (system, label) [system, label, calls, exclusive CPU s,
            wrapped calls made from it].
        overhead_s: the CPU time a wrapped call adds to its caller's frame
            (the wrapper and its clock reads, measured by :meth:`calibrate`).
    """

    def __init__(self):
        self.records = {}
        # Per active frame: [CPU s of its nested frames, its system, their count].
        self._stack = []
        self.top_level_calls = 0
        self.overhead_s = 0.0

    def _record(self, system, label: str) -> list:
        key = (id(system), label)
        record = self.records.get(key)
        if record is None:
            record = self.records[key] = [system, label, 0, 0.0, 0]
        return record

    def _timed(self, record, system, callback, args, kwargs):
        stack = self._stack
        frame = [0.0, system, 0]
        stack.append(frame)
        start = _CLOCK()
        try:
            return callback(*args, **kwargs)
        finally:
            elapsed = _CLOCK() - start
            stack.pop()
            record[2] += 1
            record[3] += elapsed - frame[0]
            record[4] += frame[2]
            if stack:
                stack[-1][0] += elapsed
                stack[-1][2] += 1
            else:
                self.top_level_calls += 1

    def wrap(self, system, label: str, callback):
        """``callback`` counted and timed under (system, label)."""
        record = self._record(system, label)

        @functools.wraps(callback)
        def timed(*args, **kwargs):
            return self._timed(record, system, callback, args, kwargs)

        return timed

    def wrap_nested(self, label: str, function):
        """``function`` counted and timed under the system whose callback calls it."""

        @functools.wraps(function)
        def timed(*args, **kwargs):
            stack = self._stack
            if not stack:
                return function(*args, **kwargs)
            system = stack[-1][1]
            return self._timed(self._record(system, label), system, function, args, kwargs)

        return timed

    def calibrate(self, calls: int = 20_000) -> float:
        """Measures ``overhead_s``: a frame's CPU time with ``calls`` wrapped
        no-op calls minus the same with plain calls, per call (s). The
        clock reads dominate it (a system call each), so a warm loop
        measures what the run pays."""

        def noop():
            return None

        probe = [None, "", 0, 0.0, 0]
        child = [None, "", 0, 0.0, 0]

        def wrapped_calls():
            for _ in range(calls):
                self._timed(child, None, noop, (), {})

        def plain_calls():
            for _ in range(calls):
                noop()

        samples = []
        for _ in range(3):
            before = probe[3]
            self._timed(probe, None, wrapped_calls, (), {})
            with_wrapper = probe[3] - before
            before = probe[3]
            self._timed(probe, None, plain_calls, (), {})
            samples.append((with_wrapper - (probe[3] - before)) / calls)
        self.top_level_calls -= 6
        self.overhead_s = max(sorted(samples)[1], 0.0)
        return self.overhead_s

    def reset(self) -> None:
        """Zeroes the counts (e.g. after building and initialising)."""
        for record in self.records.values():
            record[2], record[3], record[4] = 0, 0.0, 0
        self.top_level_calls = 0


def _label(callback, fallback: str) -> str:
    name = getattr(callback, "__name__", "")
    return fallback if not name or name == "<lambda>" else name


def _patched_declare(split, method, index, keyword, kind):
    def declare(self, *args, **kwargs):
        args = list(args)
        if keyword in kwargs:
            callback = kwargs[keyword]
        elif len(args) > index:
            callback = args[index]
        else:
            return method(self, *args, **kwargs)
        label = (
            f"{kind}:{args[0] if args else kwargs.get('name')}"
            if kind == "output"
            else f"{kind}:{_label(callback, kind)}"
        )
        wrapped = split.wrap(self, label, callback)
        if keyword in kwargs:
            kwargs[keyword] = wrapped
        else:
            args[index] = wrapped
        return method(self, *args, **kwargs)

    return declare


def _patched_value_producer(split, original):
    # A ValueProducer does not know its system: the bound method's owner is
    # the system (every calc in this project is a bound method).
    def make(*args, **kwargs):
        calc = kwargs.get("calc", args[1] if len(args) > 1 else None)
        if calc is not None:
            owner = getattr(calc, "__self__", None)
            wrapped = split.wrap(owner, f"cache:{_label(calc, 'calc')}", calc)
            if "calc" in kwargs:
                kwargs["calc"] = wrapped
            else:
                args = (args[0], wrapped, *args[2:])
        return original(*args, **kwargs)

    return make


@contextlib.contextmanager
def instrumented():
    """Yields a CallbackSplit that times the systems built inside the block."""
    split = CallbackSplit()
    split.calibrate()
    leaf = framework.LeafSystem
    saved = []
    for table, kind in ((_OUTPUT_PORTS, "output"), (_EVENTS, "event")):
        for name, index, keyword in table:
            method = leaf.__dict__.get(name)
            if method is None:
                continue
            saved.append((leaf, name, method))
            setattr(leaf, name, _patched_declare(split, method, index, keyword, kind))
    # The systems import ValueProducer by name; swap it where they did.
    producer = framework.ValueProducer
    patched = _patched_value_producer(split, producer)
    for module in list(sys.modules.values()):
        if getattr(module, "__name__", "").startswith("msea_drake") and (
            getattr(module, "ValueProducer", None) is producer
        ):
            saved.append((module, "ValueProducer", producer))
            module.ValueProducer = patched
    # The pure-Python laws (msea_drake.core) and the Drake calls the systems
    # make, booked under the calling system as "core:<name>" and
    # "drake:<name>", so that a callback's own time is its glue: port reads,
    # state writes, the arithmetic around them.
    for module_name, name in _CORE_FUNCTIONS:
        module = sys.modules.get(module_name)
        if module is not None and hasattr(module, name):
            saved.append((module, name, getattr(module, name)))
            setattr(module, name, split.wrap_nested(f"core:{name}", getattr(module, name)))
    for module_name in _CORE_CONTROLLER_MODULES:
        module = sys.modules.get(module_name)
        for owner in vars(module).values() if module is not None else ():
            if isinstance(owner, type) and "step" in owner.__dict__:
                method = owner.__dict__["step"]
                saved.append((owner, "step", method))
                owner.step = split.wrap_nested(f"core:{owner.__name__}.step", method)
    for module_name, class_name, names in _DRAKE_METHODS:
        owner = getattr(importlib.import_module(module_name), class_name)
        for name in names:
            method = owner.__dict__.get(name)
            if method is not None:
                saved.append((owner, name, method))
                setattr(owner, name, split.wrap_nested(f"drake:{name}", method))
    # Input ports: the time a callback waits for its inputs (the upstream
    # systems' calcs, C++ ones included, that Drake runs on a cache miss) is
    # booked under "input:<port>" of the reading system, not as its own.
    port_class = framework.InputPort
    port_eval = port_class.Eval
    port_labels = {}

    def eval_input(port, context):
        entry = port_labels.get(id(port))
        if entry is None:
            system = port.get_system()
            timed = split.wrap(system, f"input:{port.get_name()}", port_eval)
            entry = port_labels[id(port)] = (port, timed)
        return entry[1](port, context)

    saved.append((port_class, "Eval", port_eval))
    port_class.Eval = eval_input
    try:
        yield split
    finally:
        for owner, name, value in reversed(saved):
            setattr(owner, name, value)


def split_per_tick(split: CallbackSplit, ticks: int, total_cpu_s: float) -> dict:
    """The table of one instrumented run (JSON-ready).

    Args:
        split: the run's CallbackSplit.
        ticks: control ticks in the run (duration / T_R).
        total_cpu_s: thread CPU time of the whole AdvanceTo (s).

    Returns:
        {"systems": {name: {"us_per_tick", "glue_us_per_tick",
        "inputs_us_per_tick", "core_us_per_tick", "drake_us_per_tick",
        "callbacks": {label: {"calls_per_tick", "us_per_tick"}}}},
        "python_us_per_tick", "rest_us_per_tick",
        "instrumentation_us_per_tick", "wrapper_overhead_us_per_call",
        "total_us_per_tick", "more_than_once_per_tick": [labels]}, systems
        sorted by time. A system's ``us_per_tick`` is the sum of its parts:
        the glue (its callbacks' own time: port reads, state writes, the
        arithmetic outside the core), the evaluation of its inputs (upstream
        work), the pure-Python core functions it calls and the Drake calls
        it makes. Each frame's time is net of the wrappers of the calls made
        from it (``overhead_s`` each, booked as instrumentation), so python +
        rest + instrumentation = total.
    """
    systems = {}
    kinds = {"input": "inputs", "core": "core", "drake": "drake"}
    overhead_s = split.overhead_s
    instrumentation_s = overhead_s * split.top_level_calls
    for system, label, calls, seconds, nested_calls in split.records.values():
        if calls == 0:
            continue
        # What the wrappers of the calls made from this frame added to it.
        seconds -= overhead_s * nested_calls
        instrumentation_s += overhead_s * nested_calls
        name = system.get_name() if system is not None else "?"
        entry = systems.setdefault(
            name,
            {
                "us_per_tick": 0.0,
                "glue_us_per_tick": 0.0,
                "inputs_us_per_tick": 0.0,
                "core_us_per_tick": 0.0,
                "drake_us_per_tick": 0.0,
                "callbacks": {},
            },
        )
        us = 1e6 * seconds / ticks
        entry["callbacks"][label] = {
            "calls_per_tick": round(calls / ticks, 4),
            "us_per_tick": round(us, 2),
        }
        entry["us_per_tick"] += us
        entry[f"{kinds.get(label.split(':')[0], 'glue')}_us_per_tick"] += us
    python_us = sum(entry["us_per_tick"] for entry in systems.values())
    total_us = 1e6 * total_cpu_s / ticks
    instrumentation_us = 1e6 * instrumentation_s / ticks
    for entry in systems.values():
        for key, value in entry.items():
            if key != "callbacks":
                entry[key] = round(value, 2)
    return {
        "systems": dict(sorted(systems.items(), key=lambda item: -item[1]["us_per_tick"])),
        "python_us_per_tick": round(python_us, 2),
        "rest_us_per_tick": round(total_us - python_us - instrumentation_us, 2),
        # The wrappers' own cost (calls x CallbackSplit.overhead_s), taken
        # out of the frames that paid it.
        "instrumentation_us_per_tick": round(instrumentation_us, 2),
        "wrapper_overhead_us_per_call": round(1e6 * overhead_s, 3),
        "total_us_per_tick": round(total_us, 2),
        # Callbacks the Simulator runs more than once a control tick (a
        # cache miss, a port read by several consumers, a publish event; the
        # loggers' final publish adds one call per run, 1 / ticks).
        "more_than_once_per_tick": sorted(
            f"{name}.{label}"
            for name, entry in systems.items()
            for label, row in entry["callbacks"].items()
            if label.split(":")[0] in ("output", "cache", "event")
            and row["calls_per_tick"] > 1.0 + 2.0 / ticks
        ),
    }


def timed_advance(simulator, duration_s: float) -> float:
    """Thread CPU seconds of ``simulator.AdvanceTo(duration_s)``."""
    start = _CLOCK()
    simulator.AdvanceTo(duration_s)
    return _CLOCK() - start

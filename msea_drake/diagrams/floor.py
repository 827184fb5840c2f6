"""The Python floor: do-nothing LeafSystems with another system's interface.

A speed claim for a Python LeafSystem needs a baseline that differs only in
the part being measured. C++ systems cannot be built from the pip wheel, so
the reference is the floor that Python systems allow: the same diagram with
each of our systems replaced by :class:`FloorSystem`, a Python LeafSystem of
the same input and output ports (names, sizes), the same discrete state
groups (sizes and initial values), the same periodic update (period and
offset) and the same direct-feedthrough pattern, whose bodies only copy:

- the periodic update copies the first vector input into every state group
  (truncated or zero-padded to its size);
- an output with direct feedthrough from inputs evaluates them all and
  copies the first;
- an output without feedthrough whose size matches a state group is that
  group as a state output port (no Python call, like the template's
  ``DeclareStateOutputPort``); any other one copies the first state group.

So the Simulator calls Python as often, with the same port evaluations, and
the difference to the real diagram is the work our systems do.
``benchmarks/paper_speed.py`` and ``benchmarks/arm_speed.py`` use it.
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem, PortDataType


def _copy_into(values: np.ndarray, size: int) -> np.ndarray:
    out = np.zeros(size)
    count = min(size, values.size)
    out[:count] = values[:count]
    return out


class FloorSystem(LeafSystem):
    """A do-nothing Python LeafSystem with the interface of ``template`` (module doc).

    Args:
        template: the LeafSystem to mirror (vector ports only; an abstract
            port is refused).

    Raises:
        ValueError: for a template with an abstract-valued port, or with
            periodic discrete updates of more than one period.
    """

    def __init__(self, template: LeafSystem):
        super().__init__()
        self.set_name(f"floor_{template.get_name()}")
        context = template.CreateDefaultContext()
        self._inputs = []
        for index in range(template.num_input_ports()):
            port = template.get_input_port(index)
            if port.get_data_type() != PortDataType.kVectorValued:
                raise ValueError(
                    f"template input {port.get_name()!r} is not allowed: it must be vector-valued"
                )
            self._inputs.append(self.DeclareVectorInputPort(port.get_name(), port.size()))
        groups = context.num_discrete_state_groups()
        self._group_sizes = []
        self._group_indices = []
        for group in range(groups):
            initial = context.get_discrete_state(group).CopyToVector()
            self._group_indices.append(self.DeclareDiscreteState(BasicVector(initial)))
            self._group_sizes.append(initial.size)
        attribute = template.GetUniquePeriodicDiscreteUpdateAttribute()
        if groups and attribute is None:
            raise ValueError(
                f"template {template.get_name()!r} is not allowed: its discrete updates must "
                "share one period"
            )
        if attribute is not None:
            self.DeclarePeriodicDiscreteUpdateEvent(
                attribute.period_sec(), attribute.offset_sec(), self._copy_update
            )
        for index in range(template.num_output_ports()):
            self._declare_output(template, index)

    def _declare_output(self, template: LeafSystem, index: int) -> None:
        port = template.get_output_port(index)
        if port.get_data_type() != PortDataType.kVectorValued:
            raise ValueError(
                f"template output {port.get_name()!r} is not allowed: it must be vector-valued"
            )
        name, size = port.get_name(), port.size()
        sources = [
            i for i in range(template.num_input_ports()) if template.HasDirectFeedthrough(i, index)
        ]
        if sources:
            ports = [self._inputs[i] for i in sources]

            def copy_input(context, output, ports=ports, size=size):
                # Every input it depends on is evaluated, as the template's
                # calc does; the first one is copied.
                values = [port.Eval(context) for port in ports]
                output.SetFromVector(_copy_into(values[0], size))

            self.DeclareVectorOutputPort(
                name, size, copy_input, prerequisites_of_calc={p.ticket() for p in ports}
            )
            return
        if size in self._group_sizes:
            self.DeclareStateOutputPort(name, self._group_indices[self._group_sizes.index(size)])
            return

        def copy_state(context, output, size=size):
            output.SetFromVector(_copy_into(context.get_discrete_state(0).value(), size))

        self.DeclareVectorOutputPort(
            name, size, copy_state, prerequisites_of_calc={self.xd_ticket()}
        )

    def _copy_update(self, context, discrete_state):
        source = self._inputs[0].Eval(context) if self._inputs else np.zeros(0)
        for group, size in enumerate(self._group_sizes):
            discrete_state.get_mutable_vector(group).SetFromVector(_copy_into(source, size))

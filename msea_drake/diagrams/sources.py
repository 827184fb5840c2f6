"""Stateless C++ sources and maps every scene wires: offsets and sinusoids.

No Python call per step: Drake's ``Sine``, ``Multiplexer`` and
``AffineSystem``. The slider's obstacle path and reference, the arm's TCP
reference and the person's paths are all built from these (a Python source
cost about 12 % of the C++-controlled slider diagram).
"""

import numpy as np
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import AffineSystem, Multiplexer, Sine


def static_affine(D: np.ndarray, y0: np.ndarray) -> AffineSystem:
    """y = D u + y0 as a stateless C++ system (not yet added to a builder).

    Args:
        D: (outputs, inputs).
        y0: (outputs,).
    """
    D = np.atleast_2d(np.asarray(D, dtype=float))
    outputs, inputs = D.shape
    return AffineSystem(
        A=np.zeros((0, 0)),
        B=np.zeros((0, inputs)),
        f0=np.zeros(0),
        C=np.zeros((outputs, 0)),
        D=D,
        y0=np.asarray(y0, dtype=float),
    )


def add_vector_offset(builder: DiagramBuilder, name: str, offset) -> AffineSystem:
    """Adds y = u + offset (stateless, C++).

    Args:
        builder: the builder to add to.
        name: the system's name.
        offset: the constant added to the input (its size sets the port's).

    Returns:
        The system (connect its input port; read its output port).
    """
    offset = np.asarray(offset, dtype=float)
    return builder.AddNamedSystem(name, static_affine(np.eye(offset.size), offset))


def add_sinusoid_state(
    builder: DiagramBuilder, name: str, amplitudes, frequencies, phases, offset=None
) -> LeafSystem:
    """Adds [c + a sin(w t + phi), a w cos(w t + phi)] per entry (C++).

    Args:
        builder: the builder to add to.
        name: the prefix of the systems' names.
        amplitudes: a (n,) (units of the signal).
        frequencies: w (n,) (rad/s).
        phases: phi (n,) (rad).
        offset: c (n,), or None for 0 (no offset system is added then).

    Returns:
        The last system added (the offset, or the multiplexer without one):
        its output port is [position, velocity] (2n).
    """
    amplitudes = np.atleast_1d(np.asarray(amplitudes, dtype=float))
    size = amplitudes.size
    sine = builder.AddNamedSystem(
        f"{name}_sine",
        Sine(
            amplitudes=amplitudes,
            frequencies=np.broadcast_to(np.asarray(frequencies, dtype=float), (size,)).copy(),
            phases=np.broadcast_to(np.asarray(phases, dtype=float), (size,)).copy(),
            is_time_based=True,
        ),
    )
    mux = builder.AddNamedSystem(f"{name}_mux", Multiplexer([size, size]))
    builder.Connect(sine.get_output_port(0), mux.get_input_port(0))
    builder.Connect(sine.get_output_port(1), mux.get_input_port(1))
    if offset is None:
        return mux
    shifted = add_vector_offset(
        builder, name, np.concatenate((np.asarray(offset, dtype=float), np.zeros(size)))
    )
    builder.Connect(mux.get_output_port(), shifted.get_input_port())
    return shifted

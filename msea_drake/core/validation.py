"""Construction-time validation helpers shared by the parameter dataclasses.

Every helper raises ``ValueError`` naming the parameter, its value and the
allowed range, so a bad configuration fails at construction and never becomes
a NaN deep inside a simulation.
"""

import math


def require_finite(name: str, value: float) -> float:
    """Returns ``float(value)`` or raises if it is NaN or infinite."""
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} = {value!r} is not allowed: it must be a finite number")
    return value


def require_positive(name: str, value: float) -> float:
    """Returns ``float(value)`` or raises unless 0 < value < inf."""
    value = require_finite(name, value)
    if value <= 0.0:
        raise ValueError(f"{name} = {value!r} is out of range: it must be > 0")
    return value


def require_non_negative(name: str, value: float) -> float:
    """Returns ``float(value)`` or raises unless 0 <= value < inf."""
    value = require_finite(name, value)
    if value < 0.0:
        raise ValueError(f"{name} = {value!r} is out of range: it must be >= 0")
    return value


def require_in_range(
    name: str,
    value: float,
    low: float,
    high: float,
    *,
    low_inclusive: bool = True,
    high_inclusive: bool = True,
) -> float:
    """Returns ``float(value)`` or raises unless it lies in the given interval."""
    value = require_finite(name, value)
    above_low = value >= low if low_inclusive else value > low
    below_high = value <= high if high_inclusive else value < high
    if not (above_low and below_high):
        left = "[" if low_inclusive else "("
        right = "]" if high_inclusive else ")"
        raise ValueError(
            f"{name} = {value!r} is out of range: it must lie in {left}{low}, {high}{right}"
        )
    return value


def require_int_at_least(name: str, value: int, minimum: int) -> int:
    """Returns ``int(value)`` or raises unless it is an integer >= minimum."""
    is_number = isinstance(value, int | float) and not isinstance(value, bool)
    if not is_number or not math.isfinite(value) or int(value) != value:
        raise ValueError(f"{name} = {value!r} is not allowed: it must be an integer")
    value = int(value)
    if value < minimum:
        raise ValueError(f"{name} = {value!r} is out of range: it must be >= {minimum}")
    return value


def require_choice(name: str, value: str, choices: tuple[str, ...]) -> str:
    """Returns ``value`` or raises unless it is one of ``choices``."""
    if value not in choices:
        raise ValueError(f"{name} = {value!r} is not allowed: it must be one of {choices}")
    return value


def require_vector(name: str, value, size: int | None = None) -> tuple[float, ...]:
    """Returns ``value`` as a tuple of finite floats, or raises.

    Args:
        name: the parameter's name (entries are named ``name[i]``).
        value: any iterable of numbers.
        size: the required length (None: any).
    """
    try:
        values = tuple(float(item) for item in value)
    except (TypeError, ValueError):
        values = None
    if values is None or (size is not None and len(values) != size):
        count = f"{size} numbers" if size is not None else "a list of numbers"
        raise ValueError(f"{name} = {value!r} is not allowed: it must be {count}")
    for index, item in enumerate(values):
        require_finite(f"{name}[{index}]", item)
    return values

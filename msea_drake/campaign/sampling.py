"""Randomised scenarios: distributions per dotted scenario key, seeded per sample.

A *spread* maps dotted scenario keys (``"obstacle.path.amplitude_m"``,
``"msea.safe_energy_J"``, ...) to distributions. It is read from YAML::

    parameters:
      obstacle.path.amplitude_m: {distribution: uniform, low: -1.5, high: -0.5}
      msea.safe_energy_J: {distribution: log_uniform, low: 0.5, high: 2.0}
      sensor.noise_sigma_m: {distribution: normal, mean: 0.005, std: 0.002, low: 0.0}
      obstacle.body_region: {distribution: choice, values: [hand, chest]}
    body_region: {contact_stiffness: false, safe_energy: false}   # optional
    max_attempts: 100                                              # optional
    extends_default: false                                         # optional

Distributions: ``uniform`` (low, high), ``log_uniform`` (0 < low < high),
``normal`` (mean, std > 0, optional low/high truncation, drawn by rejection)
and ``choice`` (values, optional weights). ``extends_default: true`` starts
from the scene's default spread and replaces or adds the keys given.

Sample i of a campaign with seed S draws from its own generator,
``numpy.random.SeedSequence(S, spawn_key=(i,))``: its first child seeds the
parameter draws, its second the scenario's ``seed`` (sensor noise). A sample
therefore depends only on (S, i, spread), not on the number of workers or the
order in which samples are drawn or finish. Keys are drawn in sorted order
(the order in the file does not matter). A drawn ``obstacle.body_region`` is
expanded by :func:`msea_drake.campaign.regions.body_region_values`. A draw
that the Scenario validation refuses (``ValueError``, e.g. E_SAFE >= E_max)
is drawn again from the same generator, up to ``max_attempts`` times; the
refusals are counted per sample.
"""

import dataclasses
import math
from pathlib import Path

import numpy as np

from msea_drake.campaign.regions import BODY_REGION_KEY, body_region_values
from msea_drake.core.validation import require_int_at_least, require_positive

#: Draws per sample before the campaign gives up on the spread.
DEFAULT_MAX_ATTEMPTS = 100
#: Rejection-sampling attempts of one truncated-normal draw.
_NORMAL_MAX_TRIES = 10_000


@dataclasses.dataclass(frozen=True)
class Uniform:
    """Uniform on [low, high]."""

    low: float
    high: float

    def __post_init__(self):
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low <= self.high):
            raise ValueError(f"uniform: low = {self.low!r}, high = {self.high!r}: need low <= high")

    def draw(self, rng: np.random.Generator):
        return float(rng.uniform(self.low, self.high))


@dataclasses.dataclass(frozen=True)
class LogUniform:
    """log(x) uniform on [log low, log high], 0 < low <= high."""

    low: float
    high: float

    def __post_init__(self):
        require_positive("log_uniform.low", self.low)
        if not (math.isfinite(self.high) and self.low <= self.high):
            raise ValueError(
                f"log_uniform: low = {self.low!r}, high = {self.high!r}: need 0 < low <= high"
            )

    def draw(self, rng: np.random.Generator):
        return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))


@dataclasses.dataclass(frozen=True)
class Normal:
    """Normal(mean, std) truncated to [low, high] (drawn by rejection)."""

    mean: float
    std: float
    low: float = -math.inf
    high: float = math.inf

    def __post_init__(self):
        require_positive("normal.std", self.std)
        if not self.low < self.high:
            raise ValueError(f"normal: low = {self.low!r}, high = {self.high!r}: need low < high")
        mass = 0.5 * (
            math.erf((self.high - self.mean) / (self.std * math.sqrt(2.0)))
            - math.erf((self.low - self.mean) / (self.std * math.sqrt(2.0)))
        )
        if mass < 1e-3:
            raise ValueError(
                f"normal: [{self.low}, {self.high}] holds only {mass:.2g} of the probability of "
                f"N({self.mean}, {self.std}^2): it must hold >= 1e-3"
            )

    def draw(self, rng: np.random.Generator):
        for _ in range(_NORMAL_MAX_TRIES):
            value = float(rng.normal(self.mean, self.std))
            if self.low <= value <= self.high:
                return value
        raise RuntimeError("truncated normal: no draw inside the bounds")  # p < 1e-4000


@dataclasses.dataclass(frozen=True)
class Choice:
    """One of ``values`` (uniformly, or with ``weights``)."""

    values: tuple
    weights: tuple | None = None

    def __post_init__(self):
        if not self.values:
            raise ValueError("choice: values must not be empty")
        if self.weights is not None:
            if len(self.weights) != len(self.values) or min(self.weights) < 0.0:
                raise ValueError(
                    f"choice: weights = {self.weights!r} must be as many as the values and >= 0"
                )
            if sum(self.weights) <= 0.0:
                raise ValueError("choice: weights must not all be 0")

    def draw(self, rng: np.random.Generator):
        if self.weights is None:
            index = int(rng.integers(len(self.values)))
        else:
            weights = np.asarray(self.weights, dtype=float)
            index = int(rng.choice(len(self.values), p=weights / weights.sum()))
        return self.values[index]


_DISTRIBUTIONS = {
    "uniform": (Uniform, ("low", "high"), ()),
    "log_uniform": (LogUniform, ("low", "high"), ()),
    "normal": (Normal, ("mean", "std"), ("low", "high")),
    "choice": (Choice, ("values",), ("weights",)),
}


def distribution_from_data(key: str, data) -> object:
    """A distribution from its YAML mapping, e.g. ``{distribution: uniform, low: 0, high: 1}``.

    Raises:
        ValueError: naming ``key`` for an unknown distribution, missing or
            unknown fields, or bad values.
    """
    if not isinstance(data, dict) or "distribution" not in data:
        raise ValueError(
            f"{key}: {data!r} is not a distribution: it must be a mapping with 'distribution' "
            f"one of {sorted(_DISTRIBUTIONS)}"
        )
    kind = data["distribution"]
    if kind not in _DISTRIBUTIONS:
        raise ValueError(
            f"{key}: distribution = {kind!r} is not allowed: it must be one of "
            f"{sorted(_DISTRIBUTIONS)}"
        )
    cls, required, optional = _DISTRIBUTIONS[kind]
    fields = {name: value for name, value in data.items() if name != "distribution"}
    missing = [name for name in required if name not in fields]
    unknown = sorted(set(fields) - set(required) - set(optional))
    if missing or unknown:
        raise ValueError(
            f"{key}: {kind} needs {list(required)} (optional {list(optional)}); "
            f"missing {missing}, unknown {unknown}"
        )
    if kind == "choice":
        fields["values"] = tuple(fields["values"])
        if fields.get("weights") is not None:
            fields["weights"] = tuple(float(weight) for weight in fields["weights"])
    else:
        fields = {name: float(value) for name, value in fields.items()}
    try:
        return cls(**fields)
    except ValueError as error:
        raise ValueError(f"{key}: {error}") from error


def distribution_to_data(distribution) -> dict:
    """The YAML mapping of a distribution (inverse of ``distribution_from_data``)."""
    for kind, (cls, _, _) in _DISTRIBUTIONS.items():
        if isinstance(distribution, cls):
            data = {"distribution": kind}
            for field in dataclasses.fields(distribution):
                value = getattr(distribution, field.name)
                if value is None or (isinstance(value, float) and math.isinf(value)):
                    continue
                data[field.name] = list(value) if isinstance(value, tuple) else value
            return data
    raise TypeError(f"not a campaign distribution: {distribution!r}")


@dataclasses.dataclass(frozen=True)
class Spread:
    """What a campaign varies.

    Attributes:
        parameters: dotted scenario key -> distribution.
        region_contact_stiffness: a drawn body region also sets the contact
            stiffness (see ``regions.body_region_values``).
        region_safe_energy: a drawn body region also sets E_SAFE.
        max_attempts: draws per sample before giving up (>= 1).
    """

    parameters: dict
    region_contact_stiffness: bool = False
    region_safe_energy: bool = False
    max_attempts: int = DEFAULT_MAX_ATTEMPTS

    def __post_init__(self):
        require_int_at_least("max_attempts", self.max_attempts, 1)

    def to_data(self) -> dict:
        """The YAML mapping of this spread."""
        return {
            "parameters": {
                key: distribution_to_data(self.parameters[key]) for key in sorted(self.parameters)
            },
            "body_region": {
                "contact_stiffness": self.region_contact_stiffness,
                "safe_energy": self.region_safe_energy,
            },
            "max_attempts": self.max_attempts,
        }


def spread_from_data(data, default: Spread | None = None) -> Spread:
    """A Spread from a parsed YAML mapping (see the module docstring).

    Args:
        data: the mapping.
        default: the scene's default spread, used with ``extends_default: true``.

    Raises:
        ValueError: on unknown keys or bad distributions.
    """
    if not isinstance(data, dict):
        raise ValueError(f"spread: {data!r} is not a mapping")
    allowed = {"parameters", "body_region", "max_attempts", "extends_default"}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ValueError(f"spread: unknown keys {unknown}; the allowed keys are {sorted(allowed)}")
    parameters = {}
    region = {}
    max_attempts = DEFAULT_MAX_ATTEMPTS
    if data.get("extends_default", False):
        if default is None:
            raise ValueError("spread: extends_default is true but the scene has no default")
        parameters = dict(default.parameters)
        region = {
            "contact_stiffness": default.region_contact_stiffness,
            "safe_energy": default.region_safe_energy,
        }
        max_attempts = default.max_attempts
    raw = data.get("parameters") or {}
    if not isinstance(raw, dict):
        raise ValueError(f"spread.parameters: {raw!r} is not a mapping")
    for key, value in raw.items():
        parameters[str(key)] = distribution_from_data(str(key), value)
    region_data = data.get("body_region") or {}
    unknown = sorted(set(region_data) - {"contact_stiffness", "safe_energy"})
    if unknown:
        raise ValueError(f"spread.body_region: unknown keys {unknown}")
    region.update(region_data)
    return Spread(
        parameters=parameters,
        region_contact_stiffness=bool(region.get("contact_stiffness", False)),
        region_safe_energy=bool(region.get("safe_energy", False)),
        max_attempts=data.get("max_attempts", max_attempts),
    )


def load_spread(path: str | Path, default: Spread | None = None) -> Spread:
    """Reads a spread YAML file (``--vary FILE.yaml``).

    Raises:
        ValueError: one line naming the file, for a missing or unreadable
            file, invalid YAML or a bad spread.
    """
    from pydrake.common.yaml import yaml_load_data

    file = Path(path)
    if not file.is_file():
        what = "is a directory" if file.is_dir() else "no such file"
        raise ValueError(f"--vary {file}: {what}: it must be a spread YAML file")
    try:
        text = file.read_text()
    except (OSError, UnicodeDecodeError) as error:
        raise ValueError(
            f"--vary {file}: {type(error).__name__}: it must be a readable UTF-8 YAML file"
        ) from None
    try:
        data = yaml_load_data(text)
    except Exception as error:  # the YAML parser's own error types vary
        lines = str(error).strip().splitlines() or [type(error).__name__]
        raise ValueError(f"--vary {file}: not valid YAML: {lines[0]}") from None
    try:
        return spread_from_data(data or {}, default)
    except ValueError as error:
        raise ValueError(f"{file}: {error}") from error


@dataclasses.dataclass(frozen=True)
class Sample:
    """One drawn, validated scenario.

    Attributes:
        index: the sample's index i in the campaign.
        seed: the scenario's sensor-noise seed (from (S, i)).
        values: the dotted values applied to the base scenario (drawn ones
            and those a body region implies), without ``seed``.
        drawn_keys: the keys drawn from the spread (the parameter columns).
        scenario: the validated Scenario.
        refused_draws: draws the validation refused before this one.
        refusal: the message of the last refusal, or None.
    """

    index: int
    seed: int
    values: dict
    drawn_keys: tuple
    scenario: object
    refused_draws: int = 0
    refusal: str | None = None


def sample_seed_sequences(campaign_seed: int, index: int):
    """(draw, simulation) SeedSequences of sample ``index`` of campaign ``campaign_seed``."""
    root = np.random.SeedSequence(int(campaign_seed), spawn_key=(int(index),))
    return tuple(root.spawn(2))


def draw_values(spread: Spread, rng: np.random.Generator) -> dict:
    """One draw of every key (in sorted key order), body region expanded."""
    values = {key: spread.parameters[key].draw(rng) for key in sorted(spread.parameters)}
    region = values.get(BODY_REGION_KEY)
    if region is not None:
        values.update(
            body_region_values(
                region,
                contact_stiffness=spread.region_contact_stiffness,
                safe_energy=spread.region_safe_energy,
            )
        )
    return values


def draw_sample(base, spread: Spread, campaign_seed: int, index: int) -> Sample:
    """Sample ``index`` of a campaign: drawn values applied to ``base`` and validated.

    Args:
        base: the base Scenario (duration and every key not drawn).
        spread: what to vary.
        campaign_seed: S, an integer >= 0.
        index: i >= 0.

    Returns:
        The sample.

    Raises:
        ValueError: if ``spread.max_attempts`` draws in a row are refused.
    """
    require_int_at_least("campaign seed", campaign_seed, 0)
    require_int_at_least("sample index", index, 0)
    draw_sequence, simulation_sequence = sample_seed_sequences(campaign_seed, index)
    rng = np.random.default_rng(draw_sequence)
    # Drake's RandomGenerator takes a 32-bit seed; the scenario wants >= 0.
    seed = int(simulation_sequence.generate_state(1, dtype=np.uint32)[0])
    refusal = None
    for attempt in range(spread.max_attempts):
        values = draw_values(spread, rng)
        try:
            scenario = base.with_values({**values, "seed": seed})
        except ValueError as error:
            refusal = str(error)
            continue
        return Sample(
            index=index,
            seed=seed,
            values=values,
            drawn_keys=tuple(sorted(spread.parameters)),
            scenario=scenario,
            refused_draws=attempt,
            refusal=refusal,
        )
    raise ValueError(
        f"sample {index}: all {spread.max_attempts} draws were refused by the scenario "
        f"validation; the last refusal: {refusal}"
    )


def draw_samples(base, spread: Spread, count: int, campaign_seed: int) -> list[Sample]:
    """Samples 0 .. count-1 of a campaign (see ``draw_sample``)."""
    require_int_at_least("samples", count, 0)
    return [draw_sample(base, spread, campaign_seed, index) for index in range(count)]

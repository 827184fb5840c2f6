"""What a campaign varies: distributions per dotted scenario key (pure Python and numpy).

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
    cases:                                                         # optional
      clamp: {scenario: arm_clamp.yaml, weight: 1, parameters: {...}}
    case_draw: random                                              # or cycle

Distributions: ``uniform`` (low, high), ``log_uniform`` (0 < low < high),
``normal`` (mean, std > 0, optional low/high truncation, drawn by rejection)
and ``choice`` (values, optional weights). ``extends_default: true`` starts
from the scene's default spread and replaces or adds the keys given.

A spread with ``cases`` names, per case, its own base scenario (a file, or a
scene's packaged scenario name) and the keys drawn only for it (``parameters``
of the case, added to the shared top-level ``parameters``; a key may not be
in both). ``case_draw: random`` (default) draws the case from the cases'
weights; ``case_draw: cycle`` gives sample i the case i mod n in the listed
order.

Each scene's campaign hooks declare their default spread with
:func:`spread_from_data`; ``msea_drake.campaign.sampling`` reads spread files
and draws the samples from a spread.
"""

import dataclasses
import math

import numpy as np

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


#: How a spread with cases picks each sample's case.
CASE_DRAWS = ("random", "cycle")


@dataclasses.dataclass(frozen=True)
class CaseSpread:
    """One case of a spread: its base scenario and the keys drawn only for it.

    Attributes:
        scenario: the base scenario, a YAML path or a scene's packaged name
            (e.g. ``arm_clamp.yaml``), read by the scene's ``load_scenario``.
        parameters: dotted scenario key -> distribution, drawn only in this
            case (on top of the spread's shared ``parameters``).
        weight: its relative probability with ``case_draw: random`` (>= 0).
    """

    scenario: str
    parameters: dict = dataclasses.field(default_factory=dict)
    weight: float = 1.0

    def __post_init__(self):
        if not isinstance(self.scenario, str) or not self.scenario:
            raise ValueError(
                f"scenario = {self.scenario!r} is not allowed: it must be a scenario file or name"
            )
        if not (math.isfinite(self.weight) and self.weight >= 0.0):
            raise ValueError(f"weight = {self.weight!r} is out of range: it must be >= 0")

    def to_data(self) -> dict:
        """The YAML mapping of this case."""
        return {
            "scenario": self.scenario,
            "weight": self.weight,
            "parameters": {
                key: distribution_to_data(self.parameters[key]) for key in sorted(self.parameters)
            },
        }


@dataclasses.dataclass(frozen=True)
class Spread:
    """What a campaign varies.

    Attributes:
        parameters: dotted scenario key -> distribution.
        region_contact_stiffness: a drawn body region also sets the contact
            stiffness (see ``regions.body_region_values``).
        region_safe_energy: a drawn body region also sets E_SAFE.
        max_attempts: draws per sample before giving up (>= 1).
        cases: case name -> CaseSpread, in draw order; empty: one base
            scenario for every sample.
        case_draw: "random" (by the cases' weights) or "cycle" (sample i
            gets case i mod n).
    """

    parameters: dict
    region_contact_stiffness: bool = False
    region_safe_energy: bool = False
    max_attempts: int = DEFAULT_MAX_ATTEMPTS
    cases: dict = dataclasses.field(default_factory=dict)
    case_draw: str = "random"

    def __post_init__(self):
        require_int_at_least("max_attempts", self.max_attempts, 1)
        if self.case_draw not in CASE_DRAWS:
            raise ValueError(
                f"case_draw = {self.case_draw!r} is not allowed: it must be one of {CASE_DRAWS}"
            )
        for name, case in self.cases.items():
            shared = sorted(set(case.parameters) & set(self.parameters))
            if shared:
                raise ValueError(
                    f"cases.{name}.parameters: {shared} are also shared parameters: a key is "
                    "drawn either for every case or per case, not both"
                )
        if self.cases and self.case_draw == "random":
            if sum(case.weight for case in self.cases.values()) <= 0.0:
                raise ValueError("cases: the weights must not all be 0")

    def case_for(self, index: int, rng: np.random.Generator) -> str | None:
        """The case of sample ``index`` (None without cases); random: one draw from ``rng``."""
        if not self.cases:
            return None
        names = list(self.cases)
        if self.case_draw == "cycle":
            return names[index % len(names)]
        return Choice(tuple(names), tuple(self.cases[name].weight for name in names)).draw(rng)

    def parameters_for(self, case: str | None) -> dict:
        """The distributions drawn for a sample of ``case``: shared plus the case's."""
        if case is None:
            return dict(self.parameters)
        return {**self.parameters, **self.cases[case].parameters}

    def to_data(self) -> dict:
        """The YAML mapping of this spread."""
        data = {
            "parameters": {
                key: distribution_to_data(self.parameters[key]) for key in sorted(self.parameters)
            },
            "body_region": {
                "contact_stiffness": self.region_contact_stiffness,
                "safe_energy": self.region_safe_energy,
            },
            "max_attempts": self.max_attempts,
        }
        if self.cases:
            data["cases"] = {name: case.to_data() for name, case in self.cases.items()}
            data["case_draw"] = self.case_draw
        return data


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
    allowed = {"parameters", "body_region", "max_attempts", "extends_default", "cases", "case_draw"}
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
    cases = _cases_from_data(data.get("cases") or {})
    return Spread(
        parameters=parameters,
        region_contact_stiffness=bool(region.get("contact_stiffness", False)),
        region_safe_energy=bool(region.get("safe_energy", False)),
        max_attempts=data.get("max_attempts", max_attempts),
        cases=cases,
        case_draw=data.get("case_draw", "random"),
    )


def _cases_from_data(raw) -> dict:
    """case name -> CaseSpread from the ``cases`` mapping of a spread."""
    if not isinstance(raw, dict):
        raise ValueError(f"spread.cases: {raw!r} is not a mapping of case name -> case")
    cases = {}
    for name, entry in raw.items():
        where = f"spread.cases.{name}"
        if not isinstance(entry, dict) or "scenario" not in entry:
            raise ValueError(f"{where}: {entry!r} must be a mapping with a 'scenario'")
        unknown = sorted(set(entry) - {"scenario", "parameters", "weight"})
        if unknown:
            raise ValueError(
                f"{where}: unknown keys {unknown}; the allowed keys are "
                "['parameters', 'scenario', 'weight']"
            )
        parameters = entry.get("parameters") or {}
        if not isinstance(parameters, dict):
            raise ValueError(f"{where}.parameters: {parameters!r} is not a mapping")
        try:
            cases[str(name)] = CaseSpread(
                scenario=entry["scenario"],
                parameters={
                    str(key): distribution_from_data(f"{where}.{key}", value)
                    for key, value in parameters.items()
                },
                weight=float(entry.get("weight", 1.0)),
            )
        except ValueError as error:
            raise ValueError(f"{where}: {error}") from error
    return cases

"""Randomised scenarios: samples drawn from a spread, seeded per sample.

The spread (what a campaign varies: a distribution per dotted scenario key,
its YAML form and its cases) is ``msea_drake.core.spread``; this module reads
spread files (``--vary FILE.yaml``) and draws the samples.

Sample i of a campaign with seed S draws from its own generator,
``numpy.random.SeedSequence(S, spawn_key=(i,))``: its first child seeds the
parameter draws, its second the scenario's ``seed`` (sensor noise). A sample
therefore depends only on (S, i, spread), not on the number of workers or the
order in which samples are drawn or finish. Keys are drawn in sorted order
(the order in the file does not matter). A drawn ``obstacle.body_region`` is
expanded by :func:`msea_drake.campaign.regions.body_region_values`. A draw
that the Scenario validation refuses (``ValueError``, e.g. E_SAFE >= E_max)
is drawn again from the same generator, up to ``max_attempts`` times; the
refusals are counted per sample. So is a draw that the scene's pre-run
checks refuse (``check_sample``: on the arm, an unreachable reference, a
collision at home, sensing that cannot see the task), when the campaign
passes them: such a draw is a scenario that the scene's job would refuse
(``msea-drake arm --scenario`` exits 2), and a run of it, an arm that cannot
follow its reference, says nothing about the controller.

A spread with ``cases`` draws a *case* per sample first (``case_draw:
random``: from the first generator with the cases' weights; ``cycle``: sample
i gets case i mod n, so every case has its share of a small campaign). The
case is drawn once per sample; a refused draw redraws its parameters, not its
case. Such a spread needs one base scenario per case (``draw_sample(bases,
...)`` with a mapping case -> scenario, see ``load_case_bases``).
"""

import dataclasses
from pathlib import Path

import numpy as np

from msea_drake.campaign.regions import BODY_REGION_KEY, body_region_values
from msea_drake.core.spread import Spread, spread_from_data
from msea_drake.core.validation import require_int_at_least


def load_case_bases(spread: Spread, load_scenario, duration_s: float | None = None) -> dict:
    """case name -> its validated base scenario (``duration_s`` applied when given).

    Args:
        spread: a spread with cases.
        load_scenario: the scene's ``load_scenario(path or name)``.
        duration_s: simulated seconds per run for every case; None keeps
            each case scenario's own.

    Raises:
        ValueError: naming the case whose scenario cannot be read.
    """
    bases = {}
    for name, case in spread.cases.items():
        try:
            base = load_scenario(case.scenario)
        except ValueError as error:  # ScenarioError is a ValueError
            raise ValueError(f"spread.cases.{name}.scenario: {error}") from error
        bases[name] = base if duration_s is None else base.with_values({"duration_s": duration_s})
    return bases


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
        spread = spread_from_data(data or {}, default)
    except ValueError as error:
        raise ValueError(f"{file}: {error}") from error
    # A case's scenario is a path relative to the spread file when that file
    # exists there, else a name the scene resolves (its packaged scenarios).
    cases = {}
    for name, case in spread.cases.items():
        beside = file.parent / case.scenario
        scenario = str(beside.resolve()) if beside.is_file() else case.scenario
        cases[name] = dataclasses.replace(case, scenario=scenario)
    return dataclasses.replace(spread, cases=cases) if cases else spread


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
        refused_draws: draws the validation (or the scene's checks) refused
            before this one.
        refusal: the message of the last refusal, or None.
        case: the spread's case of this sample (None without cases).
    """

    index: int
    seed: int
    values: dict
    drawn_keys: tuple
    scenario: object
    refused_draws: int = 0
    refusal: str | None = None
    case: str | None = None


def sample_seed_sequences(campaign_seed: int, index: int):
    """(draw, simulation) SeedSequences of sample ``index`` of campaign ``campaign_seed``."""
    root = np.random.SeedSequence(int(campaign_seed), spawn_key=(int(index),))
    return tuple(root.spawn(2))


def draw_values(spread: Spread, rng: np.random.Generator, case: str | None = None) -> dict:
    """One draw of every key of ``case`` (in sorted key order), body region expanded."""
    parameters = spread.parameters_for(case)
    return with_body_region(spread, {key: parameters[key].draw(rng) for key in sorted(parameters)})


def with_body_region(spread: Spread, values: dict) -> dict:
    """``values`` with what a drawn body region implies (``body_region_values``)."""
    values = dict(values)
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


def draw_sample(base, spread: Spread, campaign_seed: int, index: int, check_sample=None) -> Sample:
    """Sample ``index`` of a campaign: drawn values applied to ``base`` and validated.

    Args:
        base: the base Scenario (duration and every key not drawn); for a
            spread with cases, a mapping case name -> base Scenario.
        spread: what to vary.
        campaign_seed: S, an integer >= 0.
        index: i >= 0.
        check_sample: ``check_sample(scenario)``, raising ``ValueError``
            for a draw the scene's job would refuse (``CampaignSpec
            .check_sample``); None: the validation alone.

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
    case = spread.case_for(index, rng)
    if case is not None:
        if not isinstance(base, dict) or case not in base:
            raise ValueError(
                f"sample {index}: the spread's case {case!r} needs its base scenario: base must "
                f"map every case ({', '.join(spread.cases)}) to a scenario (load_case_bases)"
            )
        base = base[case]
    refusal = None
    for attempt in range(spread.max_attempts):
        values = draw_values(spread, rng, case)
        try:
            scenario = base.with_values({**values, "seed": seed})
            if check_sample is not None:
                check_sample(scenario)
        except ValueError as error:
            refusal = str(error)
            continue
        return Sample(
            index=index,
            seed=seed,
            values=values,
            drawn_keys=tuple(sorted(spread.parameters_for(case))),
            scenario=scenario,
            refused_draws=attempt,
            refusal=refusal,
            case=case,
        )
    raise ValueError(
        f"sample {index}"
        + (f" (case {case})" if case else "")
        + f": all {spread.max_attempts} draws were refused by the scenario "
        f"validation or the scene's checks; the last refusal: {refusal}"
    )


def draw_samples(
    base, spread: Spread, count: int, campaign_seed: int, check_sample=None
) -> list[Sample]:
    """Samples 0 .. count-1 of a campaign (see ``draw_sample``)."""
    require_int_at_least("samples", count, 0)
    return [draw_sample(base, spread, campaign_seed, index, check_sample) for index in range(count)]

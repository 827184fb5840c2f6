"""``msea-drake falsify``: the worst case found by a search, not by luck.

A campaign draws scenarios at random and reports the worst draw it met. A
falsification search (S-TaLiRo and Breach do this for cyber-physical
systems) looks for the scenario that comes closest to breaking a claim, and
writes it out so that it can be rerun. Here the search space is the
campaign's: the spread's ranges (the scene's default, ``--spread NAME`` or
``--vary FILE``) are the bounds, so one file describes both. optuna proposes
scenarios with ask/tell (TPE by default; CMA-ES through ``cmaes``; random as
the baseline), each trial runs IC and MSEA on the proposed scenario (in this
process or as Dask tasks on the campaign's workers), and the objective is
maximised. The study lives in ``DIR/study.journal`` (optuna's
``JournalStorage`` with a file backend: no database server, safe for several
processes), so ``--resume`` continues it to a larger budget and recomputes
nothing already evaluated.

Objectives (maximised), from the two runs' metrics (the campaign's
``run_sample``):

- ``peak_over_ic``: F_MSEA / F_IC, the peak contact forces. A ratio of tiny
  forces misleads (a graze of 0.17 N against 0.25 N reads 1.5), so it counts
  only where IC's peak is at least ``PEAK_FLOOR_N`` (2 N; else 0), and the
  excess F_MSEA - F_IC in newtons is reported beside it;
- ``peak_over_limit``: MSEA's peak over the ISO/TS 15066 transient limit of
  the body region it hit (the slider's obstacle region; on the arm the
  largest peak / limit over its contacts); 0 without a region;
- ``stage3_energy_over_safe``: MSEA's largest energy along u in Stage III
  over the scenario's E_SAFE;
- ``robot_stage3_energy_over_safe`` (arm): the same for the robot's share
  of it (the push books, docs/interpretation.md "A person who pushes"), the
  push case's claim: a person who pushes adds energy along u that is theirs,
  so on the push case the whole energy is the wrong measure;
- ``rmse_over_ic``: MSEA's free-motion tracking RMSE over IC's.
- ``keep_out_peak_N``: MSEA's largest contact force (N) on a keep-out body
  region (``msea.keep_out_regions``; the claim is 0 N).
- ``stage2_time_s``: MSEA's total time in Stage II (s).
- ``near_energy_over_ic`` (arm): MSEA's Stage I energy toward the person
  within 10 cm over the largest energy IC's spring holds (the catch-up
  claim's pairing), 0 where IC's is below ``NEAR_ENERGY_FLOOR_J``. On a
  scene whose runs do not carry it, the objective is refused (exit 2).

Output ``DIR/falsify.json``: the objective and its formula, the evaluations,
the sampler, the seed, ``worst`` (worst first: value, parameters, the
scenario file ``worst_K.yaml`` that ``msea-drake paper|arm --scenario``
reruns to the same value, and the case) and ``random_baseline`` (the worst
value plain random draws from the same space found at the same budget, run
by the command in its own study, seeded S + 1: TPE's first draws are random
draws of seed S), plus ``convergence.png`` (the best value
against evaluations, search and random).

Several objectives (``--objective a,b`` or the flag repeated) make the study
multi-objective (TPE or random; CMA-ES searches one objective and is
refused): ``falsify.json`` then holds ``objectives`` and their ``formulas``,
``pareto`` (the Pareto set of the completed trials, each with its values per
objective and its ``pareto_K.yaml``), ``worst_by_objective`` (each
objective's worst trial, ``worst_<name>.yaml``) and the random baseline's
worst value per objective; ``convergence.png`` has one panel per objective.

A spread with cases (the arm's ``hard_cases``) is searched one case at a
time: ``--case NAME`` takes that case's base scenario and its parameters
with the shared ones; without it (or with a case the spread does not have)
the command is refused with the cases listed. ``falsify.json`` and its worst
entries carry the case.
"""

import dataclasses
import hashlib
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from msea_drake.campaign.sample_process import call_in_sample_process
from msea_drake.campaign.sampling import sample_seed_sequences, with_body_region
from msea_drake.controllers.registry import IC, MSEA
from msea_drake.core.spread import Choice, LogUniform, Normal, Spread, Uniform

#: IC's peak (N) below which ``peak_over_ic`` counts 0 (module doc).
PEAK_FLOOR_N = 2.0
#: The least IC energy (J) a near-energy ratio counts against (a spring that
#: holds less reads a ratio of noise, as a grazing force does).
NEAR_ENERGY_FLOOR_J = 0.01
#: How many of the worst trials are written out.
WORST_COUNT = 5
SAMPLERS = ("tpe", "cmaes", "random")
_STUDY = "falsify"
_RANDOM_STUDY = "random_baseline"


@dataclasses.dataclass(frozen=True)
class Objective:
    """One objective: its formula (docs) and how it is computed from two runs."""

    name: str
    formula: str
    value: object  # (metrics by controller, scenario) -> (value, extras)
    #: The scenes whose runs carry what it reads (None: every scene).
    scenes: tuple[str, ...] | None = None


def _peak_over_ic(metrics: dict, scenario) -> tuple[float, dict]:
    msea = float(metrics[MSEA]["peak_interaction_force_N"] or 0.0)
    ic = float(metrics[IC]["peak_interaction_force_N"] or 0.0)
    value = msea / ic if ic >= PEAK_FLOOR_N else 0.0
    return value, {"excess_N": msea - ic, "msea_peak_N": msea, "ic_peak_N": ic}


def _peak_over_limit(metrics: dict, scenario) -> tuple[float, dict]:
    msea = metrics[MSEA]
    contacts = msea.get("contacts")
    if contacts:
        ratios = [
            contact["peak_force_N"] / contact["applicable_force_limit_N"]
            for contact in contacts
            if contact.get("applicable_force_limit_N")
        ]
        return (max(ratios) if ratios else 0.0), {"contacts": len(contacts)}
    limit = getattr(scenario, "transient_force_limit_N", None)
    peak = float(msea["peak_interaction_force_N"] or 0.0)
    if not limit:
        return 0.0, {"msea_peak_N": peak, "limit_N": None}
    return peak / limit, {"msea_peak_N": peak, "limit_N": limit}


def _stage3_energy_over_safe(metrics: dict, scenario) -> tuple[float, dict]:
    energy = metrics[MSEA].get("max_energy_stage3_J")
    safe = scenario.msea.safe_energy_J
    return (0.0 if energy is None else float(energy) / safe), {"safe_energy_J": safe}


def _robot_stage3_energy_over_safe(metrics: dict, scenario) -> tuple[float, dict]:
    energy = metrics[MSEA].get("robot_energy_stage3_J")
    whole = metrics[MSEA].get("max_energy_stage3_J")
    safe = scenario.msea.safe_energy_J
    return (0.0 if energy is None else float(energy) / safe), {
        "safe_energy_J": safe,
        "stage3_energy_J": whole,
        "person_injected_work_J": metrics[MSEA].get("person_injected_work_J"),
    }


def _rmse_over_ic(metrics: dict, scenario) -> tuple[float, dict]:
    msea = metrics[MSEA].get("tracking_rmse_free_m")
    ic = metrics[IC].get("tracking_rmse_free_m")
    if not msea or not ic:
        return 0.0, {}
    return float(msea) / float(ic), {"msea_rmse_m": msea, "ic_rmse_m": ic}


def _keep_out_peak_N(metrics: dict, scenario) -> tuple[float, dict]:
    keep_out = set(scenario.msea.keep_out_regions)
    peaks = [
        float(contact["peak_force_N"])
        for contact in metrics[MSEA].get("contacts") or ()
        if contact.get("body_region") in keep_out
    ]
    # The slider has no body regions: its contacts never reach a keep-out part.
    return (max(peaks) if peaks else 0.0), {"keep_out_contacts": len(peaks)}


def _stage2_time_s(metrics: dict, scenario) -> tuple[float, dict]:
    stage_time = metrics[MSEA].get("stage_time_s") or {}
    return float(stage_time.get("II") or 0.0), {
        "stage_switches": metrics[MSEA].get("stage_switches")
    }


def _near_energy_over_ic(metrics: dict, scenario) -> tuple[float, dict]:
    # The arm claim's pairing (msea_drake.scenes.arm.cases): MSEA's energy
    # toward the person in Stage I within 10 cm against the largest energy
    # along u IC's spring holds in its run.
    msea = float(metrics[MSEA].get("stage1_near_energy_toward_J") or 0.0)
    ic = float(metrics[IC].get("max_energy_J") or 0.0)
    value = msea / ic if ic >= NEAR_ENERGY_FLOOR_J else 0.0
    return value, {"msea_near_energy_toward_J": msea, "ic_max_energy_J": ic}


OBJECTIVES = {
    objective.name: objective
    for objective in (
        Objective(
            "peak_over_ic",
            f"F_MSEA / F_IC where F_IC >= {PEAK_FLOOR_N} N, else 0 (excess_N = F_MSEA - F_IC)",
            _peak_over_ic,
        ),
        Objective(
            "peak_over_limit",
            "MSEA's peak / the ISO/TS 15066 transient limit of the region hit",
            _peak_over_limit,
        ),
        Objective(
            "stage3_energy_over_safe",
            "MSEA's max energy along u in Stage III / E_SAFE",
            _stage3_energy_over_safe,
        ),
        Objective(
            "robot_stage3_energy_over_safe",
            "the robot's share of MSEA's max energy along u in Stage III (the push books)"
            " / E_SAFE (arm)",
            _robot_stage3_energy_over_safe,
            scenes=("arm",),
        ),
        Objective("rmse_over_ic", "MSEA's free-motion TCP RMSE / IC's", _rmse_over_ic),
        Objective(
            "stage2_time_s",
            "MSEA's total time in Stage II (s) over the run",
            _stage2_time_s,
        ),
        Objective(
            "near_energy_over_ic",
            "MSEA's Stage I energy toward the person within 10 cm / the largest energy IC's"
            f" spring holds, where that is >= {NEAR_ENERGY_FLOOR_J} J, else 0 (arm)",
            _near_energy_over_ic,
            scenes=("arm",),
        ),
        Objective(
            "keep_out_peak_N",
            "MSEA's largest contact force (N) on a keep-out body region (msea.keep_out_regions)",
            _keep_out_peak_N,
        ),
    )
}


def optuna_distributions(spread: Spread, case: str | None = None) -> dict:
    """The spread's parameters (of ``case``) as optuna distributions (the search bounds).

    Uniform and log-uniform keep their bounds; a normal its truncation, or
    mean +- 4 std where it has none; a choice is categorical.

    Args:
        spread: the spread.
        case: for a spread with cases, the case searched (its parameters and
            the shared ones); None for a spread without.

    Raises:
        ValueError: a spread with cases and no case, or a case it does not
            have, or a case for a spread without cases.
    """
    import optuna

    if spread.cases and case not in spread.cases:
        raise ValueError(
            f"--case {case!r} is not allowed: a spread with cases is searched one case at a "
            f"time, one of {', '.join(spread.cases)}"
        )
    if not spread.cases and case is not None:
        raise ValueError(f"--case {case!r} is not allowed: the spread has no cases")
    distributions = {}
    for key, distribution in sorted(spread.parameters_for(case).items()):
        if isinstance(distribution, Uniform):
            distributions[key] = optuna.distributions.FloatDistribution(
                distribution.low, distribution.high
            )
        elif isinstance(distribution, LogUniform):
            distributions[key] = optuna.distributions.FloatDistribution(
                distribution.low, distribution.high, log=True
            )
        elif isinstance(distribution, Normal):
            low = max(distribution.low, distribution.mean - 4.0 * distribution.std)
            high = min(distribution.high, distribution.mean + 4.0 * distribution.std)
            distributions[key] = optuna.distributions.FloatDistribution(low, high)
        elif isinstance(distribution, Choice):
            distributions[key] = optuna.distributions.CategoricalDistribution(
                [_choice_label(value) for value in distribution.values]
            )
        else:
            raise ValueError(f"{key}: {distribution!r} has no search bounds")
    return distributions


#: The types optuna stores as a categorical choice as they are.
_PLAIN_CHOICE_TYPES = (type(None), bool, int, float, str)


def _choice_label(value):
    """A choice as optuna stores it: itself if plain, else its JSON text.

    optuna's storages keep only None, bool, int, float and str choices (it
    warns once per choice otherwise); a vector choice such as a reference
    amplitude [0.22, 0.1, -0.03] is searched as the text "[0.22, 0.1, -0.03]".
    """
    return value if isinstance(value, _PLAIN_CHOICE_TYPES) else json.dumps(value)


def _choice_values(spread: Spread, params: dict) -> dict:
    """``params`` with each choice's label turned back into its value."""
    choices = {}
    for parameters in (spread.parameters, *(case.parameters for case in spread.cases.values())):
        for key, distribution in parameters.items():
            if isinstance(distribution, Choice):
                choices.setdefault(key, {}).update(
                    {_choice_label(value): value for value in distribution.values}
                )
    return {
        key: choices[key].get(value, value) if key in choices and isinstance(value, str) else value
        for key, value in params.items()
    }


def trial_scenario(base, spread: Spread, params: dict, seed: int, number: int):
    """The scenario of a trial: its parameters (body region expanded) on ``base``.

    The sensor seed is the campaign's for sample ``number`` of seed ``seed``,
    so trial k and campaign sample k share it. A vector choice arrives as
    its label (``_choice_label``) and is turned back into its value.
    """
    values = with_body_region(spread, _choice_values(spread, params))
    _, simulation = sample_seed_sequences(seed, number)
    scenario_seed = int(simulation.generate_state(1, dtype=np.uint32)[0])
    return base.with_values({**values, "seed": scenario_seed})


def objective_names(objective) -> tuple[str, ...]:
    """The objectives of ``--objective``: a name, names joined by commas, or a list of those."""
    items = [objective] if isinstance(objective, str) else list(objective)
    return tuple(name.strip() for item in items for name in str(item).split(",") if name.strip())


def evaluate(run_sample, scenario, objective) -> dict:
    """IC's and MSEA's runs of ``scenario`` and the objective(s): a record.

    One objective: ``value`` and its ``extras``; several (a tuple): ``values``
    in their order and ``extras`` per objective, from the same two runs.
    """
    start = time.perf_counter()
    metrics = {name: run_sample(scenario, name) for name in (IC, MSEA)}
    finite = all(record.get("all_finite", True) for record in metrics.values())
    names = objective_names(objective)
    values, extras = [], {}
    for name in names:
        value, extra = OBJECTIVES[name].value(metrics, scenario)
        values.append(float(value) if math.isfinite(value) and finite else 0.0)
        extras[name] = {key: _plain(item) for key, item in extra.items()}
    record = {"all_finite": finite, "wall_time_s": time.perf_counter() - start}
    if len(names) == 1:
        return {"value": values[0], "extras": extras[names[0]], **record}
    return {"values": values, "extras": extras, **record}


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    return value


def _sampler(name: str, seed: int):
    import optuna

    if name == "tpe":
        return optuna.samplers.TPESampler(seed=seed)
    if name == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    return optuna.samplers.RandomSampler(seed=seed)


def _fingerprint(scene: str, objective, spread: Spread, base, case: str | None = None) -> str:
    from msea_drake.config import scenario_to_yaml

    # One objective keeps the text its studies were written with.
    names = objective_names(objective)
    key = names[0] if len(names) == 1 else list(names)
    identity = {"scene": scene, "objective": key, "spread": spread.to_data()}
    if case is not None:
        identity["case"] = case
    text = json.dumps(identity, sort_keys=True) + scenario_to_yaml(base)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def open_study(
    out_dir: Path, name: str, sampler, fingerprint: str, resume: bool, num_objectives: int = 1
):
    """The study ``name`` in ``out_dir/study.journal`` (module doc).

    Raises:
        ValueError: a study already there without ``resume``, or one of
            another scene, objective, spread or base (left as it was).
    """
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    path = out_dir / "study.journal"
    storage = JournalStorage(JournalFileBackend(str(path)))
    names = [summary.study_name for summary in optuna.get_all_study_summaries(storage)]
    if name in names:
        if not resume:
            raise ValueError(
                f"{path} already holds a study: pass --resume to continue it, or another --out"
            )
        study = optuna.load_study(study_name=name, storage=storage, sampler=sampler)
        theirs = study.user_attrs.get("fingerprint")
        if theirs != fingerprint:
            raise ValueError(
                f"--resume: {path} holds a study of another scene, objective, spread or "
                "scenario; it is left as it was (use another --out)"
            )
        return study
    if num_objectives == 1:
        study = optuna.create_study(
            study_name=name, storage=storage, sampler=sampler, direction="maximize"
        )
    else:
        study = optuna.create_study(
            study_name=name,
            storage=storage,
            sampler=sampler,
            directions=["maximize"] * num_objectives,
        )
    study.set_user_attr("fingerprint", fingerprint)
    return study


def _completed(study) -> list:
    """The evaluated trials: complete, and not refused (``search``)."""
    import optuna

    return [
        trial
        for trial in study.trials
        if trial.state == optuna.trial.TrialState.COMPLETE and "refusal" not in trial.user_attrs
    ]


def _refused(study) -> int:
    """How many of the study's trials were refused before running (``search``)."""
    return sum("refusal" in trial.user_attrs for trial in study.trials)


def search(
    study,
    *,
    base,
    spread: Spread,
    objective: str,
    budget: int,
    seed: int,
    run_sample,
    client=None,
    progress=None,
    label: str = "search",
    case: str | None = None,
    check_sample=None,
) -> None:
    """Asks and tells until ``budget`` trials of ``study`` are complete.

    A trial whose scenario the validation refuses, or ``check_sample`` (the
    scene's pre-run checks: ``CampaignSpec.check_sample``), runs nothing: it
    is told the value 0 (every objective's least, so the sampler learns to
    leave the region), its reason in the trial's ``refusal``, and it does not
    count towards the budget or the results. One that raises in the
    simulation counts as value 0 with its error.
    """

    distributions = optuna_distributions(spread, case)
    multi = len(objective_names(objective)) > 1
    batch = 1 if client is None else max(1, len(client.scheduler_info()["workers"]))
    while (done := len(_completed(study))) < budget:
        trials, runs = [], []
        for _ in range(min(batch, budget - done)):
            trial = study.ask(distributions)
            try:
                scenario = trial_scenario(base, spread, trial.params, seed, trial.number)
                if check_sample is not None:
                    check_sample(scenario)
            except ValueError as error:
                # Told as harmless (0, every objective's least value) rather
                # than failed: TPE ignores failed trials, so near the edge of
                # the arm's reach, where the worst cases are, it kept asking
                # for refused scenarios (316 refusals to 18 evaluations).
                trial.set_user_attr("refusal", str(error))
                study.tell(trial, [0.0] * len(objective_names(objective)) if multi else 0.0)
                continue
            trials.append(trial)
            runs.append(scenario)
        if client is None:
            records = [_safe_evaluate(run_sample, scenario, objective) for scenario in runs]
        else:
            futures = client.map(
                call_in_sample_process,
                [_safe_evaluate] * len(runs),
                [run_sample] * len(runs),
                runs,
                [objective] * len(runs),
                pure=False,
            )
            records = client.gather(futures)
        for trial, record in zip(trials, records, strict=True):
            for key, value in record.items():
                if key not in ("value", "values"):
                    trial.set_user_attr(key, value)
            study.tell(trial, record["values"] if multi else record["value"])
        if progress is not None:
            if multi:
                front = [t for t in study.best_trials if "refusal" not in t.user_attrs]
                shown = f"Pareto set of {len(front)}"
            else:
                best = max((trial.value for trial in _completed(study)), default=float("nan"))
                shown = f"best {best:.4g}"
            progress.write(f"\r{label}: {len(_completed(study))}/{budget} evaluations, {shown}")
            progress.flush()
    if progress is not None:
        progress.write("\n")


def _safe_evaluate(run_sample, scenario, objective) -> dict:
    try:
        return evaluate(run_sample, scenario, objective)
    except Exception as error:  # a run that fails is a finding, not the end
        names = objective_names(objective)
        values = {"value": 0.0} if len(names) == 1 else {"values": [0.0] * len(names)}
        return {**values, "error": f"{type(error).__name__}: {error}", "all_finite": False}


def best_curve(study, index: int | None = None) -> list:
    """The best value after each complete trial, in trial order.

    Args:
        study: the study.
        index: None for a single-objective study; else which objective.
    """
    best, curve = -math.inf, []
    for trial in sorted(_completed(study), key=lambda item: item.number):
        best = max(best, trial.value if index is None else trial.values[index])
        curve.append(best)
    return curve


def _trial_entry(trial, path: Path, base, spread: Spread, seed: int, case) -> dict:
    """Writes a trial's scenario to ``path``; its entry of ``falsify.json`` (but its value)."""
    from msea_drake.config import scenario_to_yaml

    path.write_text(
        scenario_to_yaml(trial_scenario(base, spread, trial.params, seed, trial.number))
    )
    return {
        "params": {key: _plain(value) for key, value in trial.params.items()},
        "scenario_file": path.name,
        "case": case,
        "trial": trial.number,
        **{key: trial.user_attrs[key] for key in ("extras", "error") if key in trial.user_attrs},
    }


def write_results(
    out_dir: Path,
    study,
    random_study,
    *,
    base,
    spread,
    objective,
    sampler,
    seed,
    scene,
    case: str | None = None,
) -> dict:
    """``falsify.json``, ``worst_K.yaml`` and ``convergence.png`` (module doc)."""
    if len(objective_names(objective)) > 1:
        return _write_pareto_results(
            out_dir,
            study,
            random_study,
            base=base,
            spread=spread,
            objectives=objective_names(objective),
            sampler=sampler,
            seed=seed,
            scene=scene,
            case=case,
        )

    ranked = sorted(_completed(study), key=lambda trial: (-trial.value, trial.number))
    worst = [
        {
            "value": trial.value,
            **_trial_entry(trial, out_dir / f"worst_{rank}.yaml", base, spread, seed, case),
        }
        for rank, trial in enumerate(ranked[:WORST_COUNT], start=1)
    ]
    random_values = [trial.value for trial in _completed(random_study)] if random_study else []
    result = {
        "scene": scene,
        "case": case,
        "objective": objective,
        "formula": OBJECTIVES[objective].formula,
        "evaluations": len(_completed(study)),
        "refused": _refused(study),
        "sampler": sampler,
        "seed": seed,
        "worst": worst,
        "random_baseline": {
            "worst_value": max(random_values) if random_values else None,
            "evaluations": len(random_values),
            "how": "RandomSampler, seed S + 1, same space (study.journal: random_baseline)",
        },
    }
    (out_dir / "falsify.json").write_text(json.dumps(result, indent=2) + "\n")
    _convergence_figure(out_dir / "convergence.png", study, random_study, objective, sampler)
    return result


def _write_pareto_results(
    out_dir: Path, study, random_study, *, base, spread, objectives, sampler, seed, scene, case
) -> dict:
    """Several objectives: the Pareto set (``pareto_K.yaml``) and each one's worst."""

    def entry(trial, path):
        return {
            "values": dict(zip(objectives, trial.values, strict=True)),
            **_trial_entry(trial, path, base, spread, seed, case),
        }

    front = sorted(
        (trial for trial in study.best_trials if "refusal" not in trial.user_attrs),
        key=lambda trial: (-trial.values[0], trial.number),
    )
    pareto = [entry(trial, out_dir / f"pareto_{rank}.yaml") for rank, trial in enumerate(front, 1)]
    completed = _completed(study)
    worst = {}
    for index, name in enumerate(objectives):
        trial = max(completed, key=lambda item: (item.values[index], -item.number))
        worst[name] = entry(trial, out_dir / f"worst_{name}.yaml")
    random_trials = _completed(random_study) if random_study else []
    result = {
        "scene": scene,
        "case": case,
        "objectives": list(objectives),
        "formulas": {name: OBJECTIVES[name].formula for name in objectives},
        "evaluations": len(completed),
        "refused": _refused(study),
        "sampler": sampler,
        "seed": seed,
        "pareto": pareto,
        "worst_by_objective": worst,
        "random_baseline": {
            "worst_values": {
                name: max((trial.values[index] for trial in random_trials), default=None)
                for index, name in enumerate(objectives)
            },
            "evaluations": len(random_trials),
            "how": "RandomSampler, seed S + 1, same space (study.journal: random_baseline)",
        },
    }
    (out_dir / "falsify.json").write_text(json.dumps(result, indent=2) + "\n")
    _convergence_figure(out_dir / "convergence.png", study, random_study, objectives, sampler)
    return result


def _convergence_figure(path: Path, study, random_study, objective, sampler: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = objective_names(objective)
    figure, panels = plt.subplots(len(names), 1, figsize=(6.0, 3.6 * len(names)), squeeze=False)
    for index, (name, axes) in enumerate(zip(names, panels[:, 0], strict=True)):
        which = None if len(names) == 1 else index
        curve = best_curve(study, which)
        axes.plot(range(1, len(curve) + 1), curve, label=f"search ({sampler})", color="#009E73")
        if random_study is not None:
            random_curve = best_curve(random_study, which)
            axes.plot(
                range(1, len(random_curve) + 1),
                random_curve,
                label="random draws",
                color="#999999",
                linestyle="--",
            )
        axes.set_xlabel("evaluations")
        axes.set_ylabel(f"best {name}")
        axes.set_title("Falsification: the worst value found so far")
        axes.legend()
        axes.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def run_falsify(
    *,
    scene_spec,
    base,
    spread: Spread,
    objective,
    budget: int,
    seed: int,
    out_dir: Path,
    sampler: str = "tpe",
    resume: bool = False,
    random_baseline: bool = True,
    client=None,
    progress=sys.stderr,
    case: str | None = None,
) -> dict:
    """Runs the search and its random baseline, writes the results (module doc).

    Raises:
        ValueError: bad input (objective, budget, sampler, a study to resume
            that is not this one), before anything runs.
    """
    names = objective_names(objective)
    if not names or len(set(names)) != len(names):
        raise ValueError(
            f"--objective {objective!r} is not allowed: it must name one objective or several"
            " different ones"
        )
    for name in names:
        if name not in OBJECTIVES:
            raise ValueError(
                f"--objective {name!r} is not allowed: it must be one of {', '.join(OBJECTIVES)}"
            )
        scenes = OBJECTIVES[name].scenes
        if scenes is not None and scene_spec.name not in scenes:
            raise ValueError(
                f"--objective {name!r} is not allowed on --scene {scene_spec.name}: its runs do"
                f" not carry what it reads (it is for {', '.join(scenes)})"
            )
    if len(names) > 1 and sampler == "cmaes":
        raise ValueError(
            "--sampler cmaes is not allowed with several objectives: CMA-ES searches one;"
            " use tpe (multi-objective) or random"
        )
    objective = names[0] if len(names) == 1 else names
    if not isinstance(budget, int) or budget < 1:
        raise ValueError(f"--budget = {budget!r} is out of range: it must be >= 1")
    if sampler not in SAMPLERS:
        raise ValueError(f"--sampler {sampler!r} is not allowed: it must be one of {SAMPLERS}")
    optuna_distributions(spread, case)  # refuses a spread (or case) it cannot search
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fingerprint = _fingerprint(scene_spec.name, objective, spread, base, case)
    study = open_study(
        out_dir, _STUDY, _sampler(sampler, seed), fingerprint, resume, num_objectives=len(names)
    )
    common = dict(
        base=base,
        spread=spread,
        objective=objective,
        budget=budget,
        seed=seed,
        run_sample=scene_spec.run_sample,
        client=client,
        progress=progress,
        case=case,
        check_sample=getattr(scene_spec, "check_sample", None),
    )
    search(study, label=f"search ({sampler})", **common)
    random_study = None
    if random_baseline:
        random_study = open_study(
            # Its own seed: TPE starts with random draws of seed S, which
            # would otherwise be this baseline's, draw for draw.
            out_dir,
            _RANDOM_STUDY,
            _sampler("random", seed + 1),
            fingerprint,
            resume=True,
            num_objectives=len(names),
        )
        search(random_study, label="random baseline", **common)
    return write_results(
        out_dir,
        study,
        random_study,
        base=base,
        spread=spread,
        objective=objective,
        sampler=sampler,
        seed=seed,
        scene=scene_spec.name,
        case=case,
    )

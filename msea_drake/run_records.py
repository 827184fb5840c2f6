"""What a campaign records of one run besides its metrics (no job is run here).

Below the scenes, so each scene's campaign hooks and the campaign engine
share it (docs/layout.md):

- the invariant checks, if ``msea_drake.invariants`` is installed:
  ``msea_drake.invariants`` (``check_run(scenario, log)`` and
  ``check_pair(msea_summary, ic_summary)``, each returning Violations with
  ``name``, ``time_s``, ``value``, ``limit`` and ``message``) may be absent;
  the campaign then records no violations and says so in ``summary.json``
  (``"invariants_checked": false``). A check that raises is recorded as a
  violation named ``"invariant_check_error"`` rather than failing the sample;
- :func:`job_reproduce_command`: the ``msea-drake`` line that re-runs one
  sample's controller (the ``reproduce`` column of ``violations.csv``).
"""

import importlib
import shlex
import traceback
from pathlib import Path

_MODULE = "msea_drake.invariants"


def _invariants():
    try:
        return importlib.import_module(_MODULE)
    except ModuleNotFoundError as error:
        if error.name != _MODULE:
            raise
        return None


def invariants_available() -> bool:
    """True if ``msea_drake.invariants`` can be imported."""
    return _invariants() is not None


def violation_to_dict(violation) -> dict:
    """A JSON-ready dict of a Violation (or of a dict with the same keys)."""
    get = violation.get if isinstance(violation, dict) else lambda key: getattr(violation, key)

    def number(key):
        value = get(key)
        return None if value is None else float(value)

    return {
        "name": str(get("name")),
        "time_s": number("time_s"),
        "value": number("value"),
        "limit": number("limit"),
        "message": str(get("message")),
    }


def _error_violation(check: str) -> dict:
    return {
        "name": "invariant_check_error",
        "time_s": None,
        "value": None,
        "limit": None,
        "message": f"{check} raised: {traceback.format_exc(limit=3)}",
    }


def check_run_violations(scenario, log) -> list[dict]:
    """``invariants.check_run(scenario, log)`` as dicts ([] without the module)."""
    module = _invariants()
    if module is None:
        return []
    try:
        return [violation_to_dict(item) for item in module.check_run(scenario, log)]
    except Exception:
        return [_error_violation("check_run")]


def check_pair_violations(msea_metrics: dict, ic_metrics: dict) -> list[dict]:
    """``invariants.check_pair(msea, ic)`` as dicts ([] without the module)."""
    module = _invariants()
    if module is None:
        return []
    try:
        return [violation_to_dict(item) for item in module.check_pair(msea_metrics, ic_metrics)]
    except Exception:
        return [_error_violation("check_pair")]


def job_reproduce_command(
    job: str, scenario_path: Path, scenario, controller: str, out_dir: Path
) -> str:
    """The ``msea-drake JOB`` line that re-runs one sample's controller.

    Args:
        job: the msea-drake subcommand ("paper", "arm"), which must take
            --scenario, --seed, --duration, --controllers, --no-replay, --out.
        scenario_path: the sample's scenario YAML.
        scenario: the sample's scenario (its seed and duration).
        controller: the controller to re-run.
        out_dir: where the re-run writes.
    """
    return shlex.join(
        [
            "msea-drake",
            job,
            "--scenario",
            str(scenario_path),
            "--seed",
            str(scenario.seed),
            "--duration",
            repr(scenario.duration_s),
            "--controllers",
            controller,
            "--no-replay",
            "--out",
            str(out_dir),
        ]
    )

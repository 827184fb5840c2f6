"""msea_drake: multi-stage energy-aware impedance control on Drake.

Implements Artemov, Kolyubin and Stramigioli, "Multi-Stage Energy-Aware Motion
Control with Exteroception-Defined Dynamic Safety Metric": an
exteroception-based safety metric (eq. 7), a three-stage FSM and energy/power
limited impedance control with an energy tank, as pure-Python core math
(``msea_drake.core``) and Drake LeafSystems (``msea_drake.systems``).

The main entry points are available from the package itself::

    import msea_drake
    from msea_drake.controllers.registry import MSEA

    scenario = msea_drake.load_scenario().with_values({"duration_s": 2.0})
    built = msea_drake.build_slider_diagram(scenario, MSEA)
    log = msea_drake.simulate(built)
    metrics = msea_drake.run_metrics(log, scenario.robot.control_period_s)

They are imported lazily (PEP 562), so ``import msea_drake`` stays cheap and
``msea_drake.core`` can be used without loading pydrake.
"""

import importlib

__version__ = "0.1.0"

#: Public name -> module that defines it.
_LAZY_ATTRIBUTES = {
    "Scenario": "msea_drake.scenes.slider.scenario",
    "load_scenario": "msea_drake.scenes.slider.scenario",
    "scenario_from_yaml": "msea_drake.scenes.slider.scenario",
    "CONTROLLER_NAMES": "msea_drake.scenes.slider.scenario",
    "build_slider_diagram": "msea_drake.scenes.slider.diagram",
    "simulate": "msea_drake.scenes.slider.diagram",
    "RunLog": "msea_drake.scenes.slider.diagram",
    "run_metrics": "msea_drake.metrics",
    "run_paper": "msea_drake.scenes.slider.job",
    "comparison_table": "msea_drake.report",
    "results_table_markdown": "msea_drake.report",
    "write_figures": "msea_drake.report",
    "LiveViewer": "msea_drake.scenes.slider.viewer",
}

__all__ = ["__version__", *_LAZY_ATTRIBUTES]


def __getattr__(name: str):
    """Imports a public entry point on first use (PEP 562)."""
    module_name = _LAZY_ATTRIBUTES.get(name)
    if module_name is None:
        raise AttributeError(f"module 'msea_drake' has no attribute {name!r}")
    value = getattr(importlib.import_module(module_name), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))

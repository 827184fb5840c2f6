"""msea_drake: multi-stage energy-aware impedance control on Drake.

Implements Artemov, Kolyubin and Stramigioli, "Multi-Stage Energy-Aware Motion
Control with Exteroception-Defined Dynamic Safety Metric": an
exteroception-based safety metric (eq. 7), a three-stage FSM and energy/power
limited impedance control with an energy tank, as pure-Python core math
(``msea_drake.core``) and Drake LeafSystems (``msea_drake.systems``).
"""

__version__ = "0.1.0"

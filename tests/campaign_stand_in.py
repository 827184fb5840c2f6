"""A stand-in campaign scene for tests on a real Dask cluster (imported by the workers).

``run_sample`` sleeps a little (so a worker can be killed mid-campaign) and
appends one line per run to the file named by ``$CAMPAIGN_RUN_LOG``, which
counts how often each run was computed.
"""

import os
import time


def run_sample(scenario, controller_name):
    """Metrics from the scenario; one line in $CAMPAIGN_RUN_LOG per run."""
    time.sleep(0.1)
    log = os.environ.get("CAMPAIGN_RUN_LOG")
    if log:
        with open(log, "a") as handle:
            handle.write(f"{scenario.seed} {controller_name}\n")
    energy = scenario.msea.safe_energy_J
    return {
        "peak_interaction_force_N": {"IC": 3.0, "MSEA": 1.0}[controller_name] * energy,
        "tracking_rmse_free_m": 0.1 * energy,
        "violations": [],
    }

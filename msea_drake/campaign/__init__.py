"""Safety campaigns: many randomised scenarios, on one machine or a Dask cluster.

``msea-drake campaign`` (``msea_drake.campaign.cli``) draws N scenarios from
a spread (``msea_drake.core.spread``; the draws: ``sampling``), runs every
controller on each through the scene's ``run_sample`` (``scenes``: "slider"
now, others register themselves) on a Dask cluster or serially (``engine``)
and writes results.parquet, summary.json, pareto.png and violations.csv
(``summary``). See docs/campaigns.md.
"""

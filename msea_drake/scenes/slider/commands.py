"""``msea-drake paper``: the slider scene's job subcommand, run on parsed options.

The scene's row (``msea_drake.scenes.registry.SLIDER``) declares the
subcommand's options; the command line loads the scenario and calls
``run_paper_command``.
"""


def run_paper_command(args, scenario) -> int:
    """Runs the paper job (``run_paper``) with the parsed options; returns the exit code.

    Args:
        args: the parsed options (``out``, ``controllers``, ``no_replay``,
            ``no_figures``, ``meshcat``, ``host``: the host the live
            Meshcat listens on, localhost unless asked otherwise).
        scenario: the loaded Scenario (``--scenario``, ``--seed``,
            ``--duration`` applied).

    Returns:
        0. With ``--meshcat`` the live viewer stays open until Ctrl-C.
    """
    from msea_drake.scenes.slider.job import run_paper

    meshcat = None
    if args.meshcat:
        from msea_drake.diagrams.meshcat_server import start_meshcat

        meshcat = start_meshcat(args.host)
        print(f"Meshcat (live): {meshcat.web_url()}", flush=True)
    run_paper(
        scenario,
        args.out,
        controllers=args.controllers,
        replay=not args.no_replay,
        figures=not args.no_figures,
        meshcat=meshcat,
    )
    if meshcat is not None:
        import time

        print(f"Meshcat still serving at {meshcat.web_url()} (Ctrl-C to quit)", flush=True)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    return 0

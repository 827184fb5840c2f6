"""The scenes: one folder each, with everything that scene is made of.

- ``slider/``: the paper's 1-DOF slider (its Section V scenario is "paper").
- ``arm/``: an arm from its model file next to a person (default our Panda
  and a hand and forearm).

Each folder holds ``scenario.py`` (its YAML sections), ``world.py`` (plant,
models, contact), ``diagram.py`` (the stack wired to it, loggers, the run),
``job.py`` (what ``msea-drake paper`` / ``msea-drake arm`` write, with the
scene's metrics), ``commands.py`` (that job run on the parsed options),
``viewer.py`` (``msea-drake view``) and ``campaign.py`` (its registration for
``msea-drake campaign``). ``registry.py`` has one ``SceneSpec`` row per scene
(``SCENES``); the command line generates its subcommands from the rows, and
the campaign engine finds each scene's hooks through them.
"""

"""People as data: a person is a list of parts (docs/people.md).

``msea_drake.humans.person`` (pure Python): :class:`PersonConfig`, the one
description of the person (the hand's path, the parts, the hold stiffness,
the table contact) that the arm scenario's ``scene:`` section derives from;
``msea_drake.humans.parts`` (pure Python): :class:`HumanPart`, a shape, a
mass (default the ISO/TS 15066 region's effective mass), a body region and a
motion; ``msea_drake.humans.regions``: every region of the one body-region
table, those without a permitted contact included.
"""

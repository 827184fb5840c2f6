"""The LCM channels and time limits of the two processes, without Drake.

Apart from ``msea_drake.hardware.messages`` (which imports Drake's Panda
systems) so that the command line can show these defaults in its help
without loading Drake on every ``msea-drake`` command.
"""

#: drake-franka-driver's channels.
STATUS_CHANNEL = "PANDA_STATUS"
COMMAND_CHANNEL = "PANDA_COMMAND"
#: The perception channel of this project.
PERCEPTION_CHANNEL = "MSEA_PERCEPTION"
#: drake-franka-driver drops a command older than this (its --expire_sec).
DEFAULT_EXPIRE_S = 0.1
#: robot-sim in real time: a command answering a status older than this (s,
#: robot time) is not applied (5 control periods at 1 kHz; a torque from a
#: state that old is open loop: msea_drake.hardware.robot_sim).
DEFAULT_MAX_COMMAND_AGE_S = 0.005

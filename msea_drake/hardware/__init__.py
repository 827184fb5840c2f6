"""The arm's controller and world as two processes over LCM (docs/hardware.md).

``robot_sim`` runs the arm station (``msea_drake.scenes.arm.station``) and
``control`` the controller Diagram on its ports
(``msea_drake.scenes.arm.controller_diagram``); ``messages`` carries the
port contract as Drake's Panda LCM messages and a perception message, and
checks what arrives; ``brake`` is the robot side's safe action.
"""

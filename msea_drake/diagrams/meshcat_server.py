"""The one place the project starts a Meshcat server: on localhost by default.

Drake's ``Meshcat()`` listens on host ``"*"``, every network interface, while
it prints a ``localhost`` URL: anyone who can reach the machine could open the
live scene and use its sliders and buttons. ``start_meshcat`` listens on
``localhost`` unless the caller names another host on purpose (the command
line's ``--host``, whose help is ``HOST_HELP``).

Importing this module imports no Drake module (the scene table names
``HOST_HELP`` without building anything).
"""

#: The host every Meshcat of the project listens on unless told otherwise.
LOCALHOST = "localhost"

#: The ``--host`` help of every command that starts a Meshcat.
HOST_HELP = (
    "Meshcat host to listen on (default: localhost, this machine only); '*' or 0.0.0.0 "
    "listens on every interface: anyone who can reach this machine can open the scene "
    "and use its controls"
)


def start_meshcat(host: str = LOCALHOST, port: int | None = None, *, quiet: bool = False):
    """Starts a Meshcat server listening on ``host``.

    Args:
        host: the host to listen on (``"localhost"``: this machine only;
            ``"*"`` or ``"0.0.0.0"``: every interface, reachable from the
            network).
        port: the TCP port (None: Drake's first free port in 7000-7099; 0: any
            free port).
        quiet: silence Drake's "Meshcat listening at ..." log line (for a
            server that only records a replay).

    Returns:
        The ``pydrake.geometry.Meshcat``.
    """
    from pydrake.geometry import Meshcat, MeshcatParams

    params = MeshcatParams(host=host, port=port)
    if not quiet:
        return Meshcat(params)
    import logging

    # pydrake forwards Drake's C++ log to the Python logger "drake" and keeps
    # the C++ level in sync with it.
    drake_logger = logging.getLogger("drake")
    previous_level = drake_logger.level
    drake_logger.setLevel(logging.WARNING)
    try:
        return Meshcat(params)
    finally:
        drake_logger.setLevel(previous_level)

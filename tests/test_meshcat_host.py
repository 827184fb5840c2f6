"""Every Meshcat the project starts listens on localhost unless asked otherwise.

Drake's own default host is ``"*"`` (every interface). The address a server
really listens on is read from the kernel: ``/proc/net/tcp`` and
``/proc/net/tcp6``, the sockets in LISTEN state on ``meshcat.port()`` that
belong to this process (its ``/proc/self/fd`` links).
"""

import ipaddress
import os
import sys
from pathlib import Path

import pytest

from msea_drake import cli
from msea_drake.diagrams.meshcat_server import start_meshcat

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="reads /proc/net/tcp (Linux)"
)

_LISTEN = "0A"
_LOOPBACK = {"127.0.0.1", "::1"}
_EVERY_INTERFACE = {"0.0.0.0", "::"}


def _own_socket_inodes() -> set:
    inodes = set()
    for fd in Path("/proc/self/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[len("socket:[") : -1])
    return inodes


def _address(hex_address: str) -> str:
    """``/proc/net/tcp*``'s hex address (32-bit words printed in host byte order) as text."""
    raw = bytes.fromhex(hex_address)
    if sys.byteorder == "little":
        raw = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))
    return str(ipaddress.ip_address(raw))


def listening_addresses(port: int) -> set:
    """The local addresses this process's sockets listen on at TCP ``port``."""
    own = _own_socket_inodes()
    addresses = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not Path(table).exists():
            continue
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            local, state, inode = fields[1], fields[3], fields[9]
            hex_address, hex_port = local.split(":")
            if state == _LISTEN and int(hex_port, 16) == port and inode in own:
                addresses.add(_address(hex_address))
    return addresses


def test_helper_listens_on_localhost_by_default():
    meshcat = start_meshcat(port=0, quiet=True)
    addresses = listening_addresses(meshcat.port())
    assert addresses, f"no listening socket found on port {meshcat.port()}"
    assert addresses <= _LOOPBACK, addresses
    assert "localhost" in meshcat.web_url()


def test_explicit_every_interface_host_listens_on_all():
    # The check above can fail: host "*" (Drake's own default) is seen as such.
    meshcat = start_meshcat(host="*", port=0, quiet=True)
    addresses = listening_addresses(meshcat.port())
    assert addresses, f"no listening socket found on port {meshcat.port()}"
    assert addresses & _EVERY_INTERFACE, addresses
    assert not addresses & _LOOPBACK, addresses


def _paper_meshcat_addresses(monkeypatch, tmp_path, *options) -> set:
    """``msea-drake paper --meshcat`` up to the job: the live Meshcat's listening addresses.

    The job itself is replaced by a stand-in that reads the addresses of the
    Meshcat it is handed and then stops the command as Ctrl-C would.
    """
    import msea_drake.scenes.slider.job as job

    seen = {}

    def fake_run_paper(scenario, out, *, meshcat=None, **_):
        seen["addresses"] = listening_addresses(meshcat.port())
        raise KeyboardInterrupt

    monkeypatch.setattr(job, "run_paper", fake_run_paper)
    code = cli.main(["paper", "--meshcat", "--out", str(tmp_path), *options])
    assert code == 130, "the stand-in job stops the command as Ctrl-C"
    return seen["addresses"]


def test_paper_meshcat_listens_on_localhost(monkeypatch, tmp_path):
    addresses = _paper_meshcat_addresses(monkeypatch, tmp_path)
    assert addresses and addresses <= _LOOPBACK, addresses


def test_paper_host_option_exposes_on_purpose(monkeypatch, tmp_path):
    addresses = _paper_meshcat_addresses(monkeypatch, tmp_path, "--host", "0.0.0.0")
    assert addresses == {"0.0.0.0"}, addresses


def test_host_options_say_what_every_interface_exposes():
    parser = cli.build_parser()
    for command in ("paper", "view"):
        (action,) = [
            a
            for a in parser._subparsers._group_actions[0].choices[command]._actions
            if "--host" in a.option_strings
        ]
        assert action.default == "localhost"
        assert "'*' or 0.0.0.0" in action.help and "anyone who can reach" in action.help

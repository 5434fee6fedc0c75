"""Paths and a virtual-bus pair for the client's tests."""
import itertools
import os
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
CLIENT_DIR = os.path.join(ROOT, "host_sim", "client")
FIXTURE_EDS = os.path.join(ROOT, "tests", "client", "fixtures", "motion-objects.eds")
CONTROLLER_EDS = os.path.join(ROOT, "host_sim", "controller", "ftsmc-controller.eds")
DRIVE_EDS = os.path.join(ROOT, "host_sim", "drive_sim", "ftsmc-drive.eds")
sys.path.insert(0, CLIENT_DIR)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import can  # noqa: E402

_channels = itertools.count()


def channel():
    """A virtual-bus channel name of its own (python-can's virtual interface is in-process)."""
    return "ftsmc-client-test-%d-%d" % (os.getpid(), next(_channels))


def virtual_bus(ch):
    return can.Bus(interface="virtual", channel=ch, receive_own_messages=False)

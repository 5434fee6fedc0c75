"""The motion semantics the client relies on (docs/motion.md), in one place.

The enum values are the firmware's (firmware/include/ftsmc/motion/*.hpp);
tests/client/test_motion_constants.py parses the headers and docs/motion.md
and fails when one of these differs. The object names are the EDS slugs
(eds.py) of the objects docs/motion.md proposes for node 127.
"""
import math
import struct

# motion::Command (the controlword, 0x2000 sub 1)
COMMAND = {"none": 0, "move": 1, "hold": 2, "stop": 3, "fault_reset": 4, "waypoints_start": 5}

# motion::MotionState (the statusword, 0x2001 sub 1)
STATE = {"idle": 0, "holding": 1, "moving": 2, "arrived": 3, "deadline_missed": 4,
         "faulted": 5, "stopped": 6, "following": 7}
STATE_NAME = {v: k for k, v in STATE.items()}

# motion::CommandRefusal, motion::MoveRefusal, motion::WaypointRefusal
COMMAND_REFUSAL = {0: "none", 1: "unknown command", 2: "non-finite value", 3: "not allowed in this state",
                   4: "move refused by admission", 5: "configuration while moving",
                   6: "fault not resettable"}
MOVE_REFUSAL = {0: "none", 1: "limits invalid", 2: "target not finite", 3: "target outside the joint limits",
                4: "duration out of range", 5: "move parameters invalid", 6: "start state invalid",
                7: "torque limit exceeded", 8: "motion too fast"}
WAYPOINT_REFUSAL = {0: "none", 1: "non-finite", 2: "queue full", 3: "out of time order", 4: "too close",
                    5: "outside the joint limits", 6: "time too large", 7: "malformed frame"}

WAYPOINT_CAPACITY = 16        # kWaypointCapacity
MIN_WAYPOINT_SPACING_S = 0.005  # kMinWaypointSpacing_s

# The waypoint RPDO (RPDO5 of the controller, COB-ID 0x200 + node, the
# objects 0x2002 sub 1..3, 8 bytes, little-endian): t UNSIGNED32 in
# microseconds since the waypoints start, q1 and q2 INTEGER16 in 2^-13 rad
# (+-4 rad). The controller refuses t above 1000 s (WaypointRefusal 6).
WAYPOINT_T_UNIT_S = 1e-6
WAYPOINT_Q_UNIT_RAD = 2.0 ** -13
WAYPOINT_MAX_T_S = 1000.0

# 0x1010 / 0x1011 signatures: "save" and "load" as UNSIGNED32 (CiA 301).
STORE_SIGNATURE = int.from_bytes(b"save", "little")
RESTORE_SIGNATURE = int.from_bytes(b"load", "little")

# The EDS names of the objects the commands use.
CONTROLWORD = "command.controlword"
TARGET = ("command.target-q1-rad", "command.target-q2-rad")
DURATION = "command.duration-s"
STATUSWORD = "motion-status.statusword"
LAST_COMMAND_REFUSAL = "motion-status.last-command-refusal"
LAST_MOVE_REFUSAL = "motion-status.last-move-refusal"
LAST_MOVE_DETAIL = "motion-status.last-move-refusal-detail"
TIME_LEFT = "motion-status.time-left-to-tf-s"
ERROR_AT_TF = ("motion-status.error-at-tf-q1-rad", "motion-status.error-at-tf-q2-rad")
FAULT_CODE = "motion-status.fault-code"
FAULT_NODE = "motion-status.fault-node"
CHECK_PENDING = "motion-status.admission-check-pending"
WAYPOINT_RPDO = "rpdo5-communication-parameter-waypoints.cob-id-used-by-rpdo"
QUEUE = ("waypoint-queue.queued", "waypoint-queue.overflow-count", "waypoint-queue.underflow-count",
         "waypoint-queue.underflow-now", "waypoint-queue.last-waypoint-refusal", "waypoint-queue.refused-count")
CONFIG_RECORDS = ("law-parameters", "limits")
CONFIG_SOURCE = ("configuration-source.source", "configuration-source.detail")
STORE = "store-parameters.save-all-parameters"
RESTORE = "restore-default-parameters.restore-all-default-parameters"


def pack_waypoint(t_s, q_rad):
    """The 8 bytes of one waypoint; ValueError if it does not fit the encoding."""
    vals = [t_s, q_rad[0], q_rad[1]]
    if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in vals):
        raise ValueError("waypoint values must be finite: %r" % (vals,))
    t_us = round(t_s / WAYPOINT_T_UNIT_S)
    q = [round(v / WAYPOINT_Q_UNIT_RAD) for v in q_rad]
    if not 0 <= t_us <= round(WAYPOINT_MAX_T_S / WAYPOINT_T_UNIT_S):
        raise ValueError("waypoint time %r s is outside 0..%.0f s" % (t_s, WAYPOINT_MAX_T_S))
    if not all(-32768 <= v <= 32767 for v in q):
        raise ValueError("waypoint position %r rad is outside +-4 rad" % (q_rad,))
    return struct.pack("<Ihh", t_us, q[0], q[1])


def unpack_waypoint(data):
    t_us, q1, q2 = struct.unpack("<Ihh", bytes(data))
    return t_us * WAYPOINT_T_UNIT_S, (q1 * WAYPOINT_Q_UNIT_RAD, q2 * WAYPOINT_Q_UNIT_RAD)

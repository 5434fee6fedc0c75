"""The client's motion constants (host_sim/client/ftsmc_client/motion.py)
against their sources: the enums of firmware/include/ftsmc/motion/*.hpp,
parsed here, and docs/motion.md's waypoint encoding, signatures and abort
codes; the names the client uses against the motion fixture EDS."""
import glob
import re
import unittest

from client_common import FIXTURE_EDS, ROOT

from ftsmc_client import ABORT_SENTENCES, Eds, motion

HEADERS = "".join(open(p).read() for p in sorted(glob.glob(ROOT + "/firmware/include/ftsmc/motion/*.hpp")))
DOCS = open(ROOT + "/docs/motion.md").read()


def enum(name):
    """{snake_case_name: value} of `enum class name` in the motion headers (kFaultReset -> fault_reset)."""
    m = re.search(r"enum class %s\s*:\s*\w+\s*\{(.*?)\};" % name, HEADERS, re.S)
    assert m, name
    out = {}
    for k, v in re.findall(r"^\s*k(\w+)\s*=\s*(\d+)\s*,", m.group(1), re.M):
        out[re.sub(r"(?<!^)(?=[A-Z])", "_", k).lower()] = int(v)
    return out


class FirmwareEnums(unittest.TestCase):
    # Catches: a controlword or state value that drifted from the firmware's
    # enum (e.g. arrived = 4), or a state the client does not know.
    def test_commands_and_states_are_the_firmware_enums(self):
        self.assertEqual(motion.COMMAND, enum("Command"))
        self.assertEqual(motion.STATE, enum("MotionState"))

    # Catches: a refusal code the client would print with another meaning's text.
    def test_the_refusal_tables_have_the_firmware_codes(self):
        for table, name in ((motion.COMMAND_REFUSAL, "CommandRefusal"), (motion.MOVE_REFUSAL, "MoveRefusal"),
                            (motion.WAYPOINT_REFUSAL, "WaypointRefusal")):
            fw = enum(name)
            self.assertEqual(sorted(table), sorted(fw.values()), name)
            for k, v in fw.items():  # each sentence shares a word with the enumerator's name
                words = set(k.split("_")) - {"k", "the", "a"}
                self.assertTrue(words & set(re.findall(r"[a-z]+", table[v])), (name, k, table[v]))

    def test_the_queue_capacity_and_spacing_are_the_firmware_constants(self):
        cap = int(re.search(r"kWaypointCapacity\s*=\s*(\d+);", HEADERS).group(1))
        spacing = float(re.search(r"kMinWaypointSpacing_s\s*=\s*([\d.]+)f;", HEADERS).group(1))
        self.assertEqual((motion.WAYPOINT_CAPACITY, motion.MIN_WAYPOINT_SPACING_S), (cap, spacing))


class DocsConstants(unittest.TestCase):
    # Catches: the waypoint's time or position unit, or field types, other than the docs'.
    def test_the_waypoint_encoding_is_the_docs_one(self):
        m = re.search(r"t UNSIGNED32 in us, q1 and q2 INTEGER16 in 2\^-(\d+) rad", DOCS)
        self.assertTrue(m)
        self.assertEqual(motion.WAYPOINT_Q_UNIT_RAD, 2.0 ** -int(m.group(1)))
        self.assertEqual(motion.WAYPOINT_T_UNIT_S, 1e-6)
        self.assertEqual(motion.pack_waypoint(1.5, (-1.0, 0.5)), bytes.fromhex("60e31600" "00e0" "0010"))
        self.assertIn("q within +-4 rad", DOCS)
        with self.assertRaises(ValueError):
            motion.pack_waypoint(0.1, (4.0, 0.0))  # 32768 counts: outside INTEGER16

    def test_the_store_and_restore_signatures_are_the_docs_ones(self):
        self.assertIn('write "save" (0x%08X)' % motion.STORE_SIGNATURE, DOCS)
        self.assertIn('write "load" (0x%08X)' % motion.RESTORE_SIGNATURE, DOCS)

    # Catches: an abort code of the docs that the client would print as unknown.
    def test_every_abort_code_of_the_docs_has_a_sentence(self):
        codes = {int(c, 16) for c in re.findall(r"\b0x0[568]0[0-9A-F]{5}\b", DOCS)}
        self.assertGreaterEqual(len(codes), 8)
        self.assertEqual(codes - set(ABORT_SENTENCES), set())


class Names(unittest.TestCase):
    # Catches: a name the commands use that no object of the fixture has.
    def test_every_object_name_the_client_uses_is_in_the_motion_fixture(self):
        eds = Eds.load(FIXTURE_EDS)
        names = [v for k, v in vars(motion).items() if k.isupper() and isinstance(v, str)]
        names += [n for k, v in vars(motion).items() if k.isupper() and isinstance(v, tuple) for n in v
                  if k != "CONFIG_RECORDS"]
        self.assertGreaterEqual(len(names), 20)
        for n in names:
            eds.find(n)
        for r in motion.CONFIG_RECORDS:
            self.assertTrue(eds.record(r), r)


if __name__ == "__main__":
    unittest.main()

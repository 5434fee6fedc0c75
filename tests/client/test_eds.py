"""The EDS parser (host_sim/client/ftsmc_client/eds.py) on the committed EDS
files and on the motion fixture (tests/client/fixtures/motion-objects.eds,
written by hand from docs/motion.md's table until the controller's own
object dictionary generates it)."""
import math
import re
import struct
import unittest

from client_common import CONTROLLER_EDS, DRIVE_EDS, FIXTURE_EDS, ROOT

from ftsmc_client import eds as E


def variable_sections(path):
    """[XXXX] sections of ObjectType 0x7 and every [XXXXsubN], counted from the text."""
    parts = re.split(r"^\[([^\]]+)\]\s*$", open(path).read(), flags=re.M)
    n = 0
    for name, body in zip(parts[1::2], parts[2::2]):
        m = re.fullmatch(r"[0-9A-Fa-f]{4}(sub[0-9A-Fa-f]+)?", name)
        if m and (m.group(1) or re.search(r"^ObjectType=0x0*7\s*$", body, re.M)):
            n += 1
    return n


class CommittedEds(unittest.TestCase):
    # Catches: variables skipped or records taken for variables (a count that
    # differs from the file's sections), a wrong slug rule, a sub-object named
    # without its parent.
    def test_every_variable_of_the_controller_eds_is_parsed_with_its_parent_in_its_name(self):
        eds = E.Eds.load(CONTROLLER_EDS)
        self.assertEqual(len(eds.objects), variable_sections(CONTROLLER_EDS))
        o = eds.find("joint-position-actual-value.joint-1-position-counts")
        self.assertEqual((o.index, o.sub, o.data_type, o.access, o.pdo_mapping), (0x2010, 1, E.INTEGER32, "ro", True))
        o = eds.find("identity-object.vendor-id")
        self.assertEqual((o.index, o.sub, o.data_type, o.access), (0x1018, 1, E.UNSIGNED32, "const"))
        o = eds.find("producer-heartbeat-time")
        self.assertEqual((o.index, o.sub, o.data_type, o.default_value()), (0x1017, 0, E.UNSIGNED16, 50))
        self.assertIs(eds.find("0x1018:1"), eds.find("identity-object.vendor-id"))

    # Catches: $NODEID defaults not resolved, or resolved without the node.
    def test_the_drive_eds_nodeid_defaults_resolve_for_the_node(self):
        eds = E.Eds.load(DRIVE_EDS)
        self.assertEqual(len(eds.objects), variable_sections(DRIVE_EDS))
        rx = eds.at(0x1200, 1)
        self.assertEqual(rx.default_value(node=2), 0x602)
        with self.assertRaises(E.EdsError):
            rx.default_value()

    def test_every_name_is_the_slug_rule_of_its_parameter_names(self):
        # The rule in its own words: lowercase, each run of other characters one '-'.
        self.assertEqual(E.slug("Joint 1 position [counts]"), "joint-1-position-counts")
        self.assertEqual(E.slug("  T_s "), "t-s")
        self.assertEqual(E.slug("joint[0].min_rad"), "joint-0-min-rad")
        for path in (CONTROLLER_EDS, DRIVE_EDS, FIXTURE_EDS):
            for o in E.Eds.load(path).objects:
                self.assertRegex(o.name, r"^[a-z0-9]+(-[a-z0-9]+)*(\.[a-z0-9]+(-[a-z0-9]+)*)?$", path)


class MalformedEds(unittest.TestCase):
    HEAD = "[2000]\nParameterName=Rec\nObjectType=0x9\nSubNumber=2\n\n"

    def sub(self, n, name, dt="0x0007"):
        return "[2000sub%d]\nParameterName=%s\nObjectType=0x7\nDataType=%s\nAccessType=rw\n\n" % (n, name, dt)

    # Catches: a second object of one name silently replacing the first.
    def test_two_objects_of_one_name_are_refused(self):
        with self.assertRaisesRegex(E.EdsError, "two objects are named 'rec.a-b'"):
            E.Eds(self.HEAD + self.sub(1, "A b") + self.sub(2, "A-b"))

    def test_a_sub_object_without_its_parent_and_an_unknown_data_type_are_refused(self):
        with self.assertRaisesRegex(E.EdsError, "has no"):
            E.Eds(self.sub(1, "A"))
        with self.assertRaisesRegex(E.EdsError, "DataType 0x0011"):
            E.Eds(self.HEAD + self.sub(1, "A", "0x0011"))


class Packing(unittest.TestCase):
    # Catches: big-endian REAL32/INTEGER (CiA 301 is little-endian), a
    # signed/unsigned swap, a range not checked, non-finite REAL32 sent.
    def test_values_pack_little_endian_by_data_type_and_refuse_what_does_not_fit(self):
        self.assertEqual(E.pack(E.REAL32, 1.5), bytes.fromhex("0000c03f"))
        self.assertEqual(E.pack(E.INTEGER8, -1), b"\xff")
        self.assertEqual(E.pack(E.UNSIGNED16, 0x1234), b"\x34\x12")
        self.assertEqual(E.pack(E.INTEGER32, -2), b"\xfe\xff\xff\xff")
        self.assertEqual(E.pack(E.UNSIGNED32, 0x65766173), b"save")
        self.assertEqual(E.pack(E.BOOLEAN, True), b"\x01")
        self.assertEqual(E.pack(E.VISIBLE_STRING, "ab"), b"ab")
        self.assertEqual(E.unpack(E.REAL32, bytes.fromhex("0000c03f")), 1.5)
        self.assertEqual(E.unpack(E.INTEGER16, b"\xff\xff"), -1)
        self.assertIs(E.unpack(E.BOOLEAN, b"\x01"), True)
        for dt, v in ((E.UNSIGNED8, 256), (E.UNSIGNED8, -1), (E.INTEGER8, 128), (E.BOOLEAN, 2),
                      (E.REAL32, math.nan), (E.REAL32, math.inf), (E.UNSIGNED16, 1.5)):
            with self.assertRaises(E.EdsError, msg="%#x %r" % (dt, v)):
                E.pack(dt, v)
        with self.assertRaises(E.EdsError):
            E.unpack(E.UNSIGNED32, b"\0\0")


# docs/motion.md's table of the proposed objects: index, subs, type, access.
TYPE_ALIASES = {"U8": "UNSIGNED8", "U32": "UNSIGNED32"}


def docs_object_rows():
    text = open(ROOT + "/docs/motion.md").read()
    section = text.split("## Proposed CANopen objects")[1].split("### SDO abort codes")[0]
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 5 or not re.fullmatch(r"0x[0-9A-F]{4}", cells[0]):
            continue
        subs_text = cells[1]
        m = re.fullmatch(r"(\d+)\.\.(\d+)", subs_text)
        subs = list(range(int(m.group(1)), int(m.group(2)) + 1)) if m else [int(s) for s in subs_text.split(",")]
        yield int(cells[0], 16), subs, cells[3], cells[4].split(",")[0].strip()


def config_fields():
    """visit_fields()'s order in firmware/include/ftsmc/motion/config.hpp."""
    text = open(ROOT + "/firmware/include/ftsmc/motion/config.hpp").read()
    body = text.split("constexpr void visit_fields")[1].split("\n}")[0]
    return [re.sub(r"^(l|m)\.", "", f) for f in re.findall(r"f\(([\w\.\[\]]+)\)", body)]


class MotionFixture(unittest.TestCase):
    # Catches: a fixture object missing or of another type or access than
    # docs/motion.md proposes (then the client would be tested against
    # objects the controller will not serve).
    def test_the_fixture_has_every_object_of_the_docs_table_with_its_type_and_access(self):
        eds = E.Eds.load(FIXTURE_EDS)
        rows = list(docs_object_rows())
        self.assertGreaterEqual(len(rows), 14)
        for index, subs, types, access in rows:
            objs = [eds.at(index, s) for s in subs]
            self.assertTrue(all(objs), "0x%04X %s missing" % (index, subs))
            want_access = {"ro": "ro", "rw": "rw", "wo": "wo"}[access.split()[0]]
            for o in objs:
                self.assertEqual(o.access, want_access, o)
            names = [TYPE_ALIASES.get(t.strip(), t.strip()) for t in types.split(",")]
            if all(n in E.TYPE_NAMES.values() for n in names):
                if len(names) == 1:
                    names = names * len(objs)
                self.assertEqual([E.TYPE_NAMES[o.data_type] for o in objs], names, hex(index))
        # The waypoint RPDO maps t u32, q1 i16, q2 i16: 8 bytes.
        bits = [int(eds.at(0x1604, k).default, 0) & 0xFF for k in (1, 2, 3)]
        self.assertEqual(sum(bits), 64)

    # Catches: the hand-written fixture drifting from the controller's
    # generated EDS (the client tested against objects of another type or
    # access than the controller serves).
    def test_every_fixture_object_has_the_type_and_access_of_the_controller_eds(self):
        fx, ctl = E.Eds.load(FIXTURE_EDS), E.Eds.load(CONTROLLER_EDS)
        shared = 0
        for o in fx.objects:
            c = ctl.at(o.index, o.sub)
            if c is None or o.index < 0x1010:
                continue
            shared += 1
            self.assertEqual((c.data_type, c.access), (o.data_type, o.access), o)
        self.assertGreaterEqual(shared, 60)

    # Catches: configuration sub-indices out of the record's field order.
    def test_the_configuration_records_follow_the_config_record_field_order(self):
        eds = E.Eds.load(FIXTURE_EDS)
        fields = config_fields()
        self.assertEqual(len(fields), 29)
        law = eds.record("law-parameters")
        lim = eds.record("limits")
        self.assertEqual([o.sub for o in law + lim], list(range(1, 22)) + list(range(1, 9)))
        self.assertEqual([o.name.split(".", 1)[1] for o in law + lim], [E.slug(f) for f in fields])

    def test_the_controlword_limits_are_the_command_range(self):
        o = E.Eds.load(FIXTURE_EDS).find("command.controlword")
        hdr = open(ROOT + "/firmware/include/ftsmc/motion/supervisor.hpp").read()
        count = int(re.search(r"kCommandCount = (\d+);", hdr).group(1))
        self.assertEqual(o.limits(), (0, count - 1))


if __name__ == "__main__":
    unittest.main()

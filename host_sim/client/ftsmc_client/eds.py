"""The object dictionary as an EDS describes it (CiA 306 INI sections).

Every object the client reads or writes comes from here: index, sub-index,
DataType, AccessType, DefaultValue, LowLimit/HighLimit. Nothing restates
an object table.

Names. ``slug(text)`` lowercases the ParameterName and replaces every run of
characters other than a-z and 0-9 by one '-', without a leading or trailing
'-' ("Joint 1 position [counts]" -> "joint-1-position-counts"). A variable
at the top level ([2000]) is named by its slug; a sub-object of a record or
array ([2000sub1]) by the slug of its parent, '.', and its own slug
("law-parameters.v"). Two objects with one name make the EDS refused
(EdsError), so a name is never ambiguous. ``Eds.find`` also takes an address,
"0x2001" or "0x2001:3" (hex index, decimal sub-index).
"""
import configparser
import math
import re
import struct

BOOLEAN = 0x0001
INTEGER8 = 0x0002
INTEGER16 = 0x0003
INTEGER32 = 0x0004
UNSIGNED8 = 0x0005
UNSIGNED16 = 0x0006
UNSIGNED32 = 0x0007
REAL32 = 0x0008
VISIBLE_STRING = 0x0009
UNSIGNED64 = 0x001B

# DataType -> struct format (little-endian, CiA 301 byte order).
_FORMATS = {
    BOOLEAN: "<B", INTEGER8: "<b", INTEGER16: "<h", INTEGER32: "<i",
    UNSIGNED8: "<B", UNSIGNED16: "<H", UNSIGNED32: "<I", REAL32: "<f",
    UNSIGNED64: "<Q",
}
TYPE_NAMES = {
    BOOLEAN: "BOOLEAN", INTEGER8: "INTEGER8", INTEGER16: "INTEGER16", INTEGER32: "INTEGER32",
    UNSIGNED8: "UNSIGNED8", UNSIGNED16: "UNSIGNED16", UNSIGNED32: "UNSIGNED32", REAL32: "REAL32",
    VISIBLE_STRING: "VISIBLE_STRING", UNSIGNED64: "UNSIGNED64",
}
READABLE = ("ro", "rw", "rwr", "rww", "const")
WRITABLE = ("rw", "wo", "rwr", "rww")


class EdsError(ValueError):
    """The EDS file is malformed, or a name or value does not fit it."""


def slug(text):
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")


def size_of(data_type):
    """Bytes of a value of this DataType; None for VISIBLE_STRING (its length)."""
    if data_type == VISIBLE_STRING:
        return None
    if data_type not in _FORMATS:
        raise EdsError("DataType 0x%04X is not supported" % data_type)
    return struct.calcsize(_FORMATS[data_type])


def pack(data_type, value):
    """The bytes of value as the EDS DataType says (EdsError if it does not fit)."""
    if data_type == VISIBLE_STRING:
        if not isinstance(value, str):
            raise EdsError("a VISIBLE_STRING takes text")
        try:
            return value.encode("ascii")
        except UnicodeEncodeError:
            raise EdsError("a VISIBLE_STRING is ASCII: %r" % value) from None
    fmt = _FORMATS.get(data_type)
    if fmt is None:
        raise EdsError("DataType 0x%04X is not supported" % data_type)
    if data_type == REAL32:
        value = float(value)
        if not math.isfinite(value):
            raise EdsError("a REAL32 value must be finite: %r" % value)
        return struct.pack(fmt, value)
    if isinstance(value, float):
        if not value.is_integer():
            raise EdsError("%s takes an integer: %r" % (TYPE_NAMES[data_type], value))
        value = int(value)
    if data_type == BOOLEAN and value not in (0, 1, True, False):
        raise EdsError("a BOOLEAN is 0 or 1: %r" % value)
    try:
        return struct.pack(fmt, int(value))
    except struct.error:
        raise EdsError("%r is out of the range of %s" % (value, TYPE_NAMES[data_type])) from None


def unpack(data_type, data):
    if data_type == VISIBLE_STRING:
        return bytes(data).decode("ascii", errors="replace")
    fmt = _FORMATS.get(data_type)
    if fmt is None:
        raise EdsError("DataType 0x%04X is not supported" % data_type)
    if len(data) != struct.calcsize(fmt):
        raise EdsError("%s needs %d bytes, got %d" % (TYPE_NAMES[data_type], struct.calcsize(fmt), len(data)))
    v = struct.unpack(fmt, bytes(data))[0]
    return bool(v) if data_type == BOOLEAN else v


def parse_value(data_type, text, node=None):
    """An EDS value string ("0x1A", "12", "$NODEID+0x180", "0.5") as a Python value."""
    t = text.strip()
    if data_type == VISIBLE_STRING:
        return t
    if data_type == REAL32:
        return float(t)
    m = re.fullmatch(r"\$NODEID\s*\+\s*(\S+)", t, re.IGNORECASE)
    if m:
        if node is None:
            raise EdsError("%r needs a node id" % text)
        return node + int(m.group(1), 0)
    return int(t, 0)


class Object:
    """One variable of the dictionary: a [index] VAR or an [indexsubN]."""

    def __init__(self, name, index, sub, parameter_name, data_type, access, default, low, high, pdo):
        self.name = name
        self.index = index
        self.sub = sub
        self.parameter_name = parameter_name
        self.data_type = data_type
        self.access = access
        self.default = default  # the DefaultValue string, or None
        self.low = low          # LowLimit / HighLimit strings, or None
        self.high = high
        self.pdo_mapping = pdo

    @property
    def readable(self):
        return self.access in READABLE

    @property
    def writable(self):
        return self.access in WRITABLE

    def default_value(self, node=None):
        return None if self.default is None else parse_value(self.data_type, self.default, node)

    def limits(self):
        """(low, high) as values of this DataType, None where the EDS gives none."""
        return tuple(None if x is None else parse_value(self.data_type, x) for x in (self.low, self.high))

    def __repr__(self):
        return "Object(%s, 0x%04X:%d, %s, %s)" % (
            self.name, self.index, self.sub, TYPE_NAMES.get(self.data_type, hex(self.data_type)), self.access)


_SECTION = re.compile(r"^([0-9A-Fa-f]{4})(?:sub([0-9A-Fa-f]+))?$")


class Eds:
    def __init__(self, text, source="<eds>"):
        cp = configparser.ConfigParser(interpolation=None, strict=True, comment_prefixes=(";",),
                                       inline_comment_prefixes=None)
        cp.optionxform = str
        try:
            cp.read_string(text, source=source)
        except configparser.Error as e:
            raise EdsError("%s: %s" % (source, e)) from None
        self.source = source
        self.objects = []
        self._by_name = {}
        self._by_address = {}
        parents = {}
        for sec in cp.sections():
            m = _SECTION.match(sec)
            if m and m.group(2) is None:
                parents[int(m.group(1), 16)] = cp[sec]
        for sec in cp.sections():
            m = _SECTION.match(sec)
            if not m:
                continue
            index = int(m.group(1), 16)
            s = cp[sec]
            if m.group(2) is None:
                otype = int(s.get("ObjectType", "0x7"), 0)
                if otype != 0x7:
                    continue  # a record or an array: its [indexsubN] are the variables
                name, sub = slug(self._field(s, sec, "ParameterName")), 0
            else:
                sub = int(m.group(2), 16)
                parent = parents.get(index)
                if parent is None:
                    raise EdsError("%s: [%s] has no [%s]" % (source, sec, m.group(1)))
                name = slug(self._field(parent, m.group(1), "ParameterName")) + "." + \
                    slug(self._field(s, sec, "ParameterName"))
            obj = Object(name, index, sub, self._field(s, sec, "ParameterName"),
                         int(self._field(s, sec, "DataType"), 0), self._field(s, sec, "AccessType").lower(),
                         s.get("DefaultValue"), s.get("LowLimit"), s.get("HighLimit"),
                         s.get("PDOMapping", "0").strip() == "1")
            if obj.data_type not in TYPE_NAMES:
                raise EdsError("%s: [%s] DataType 0x%04X is not supported" % (source, sec, obj.data_type))
            if name in self._by_name:
                o = self._by_name[name]
                raise EdsError("%s: two objects are named %r (0x%04X:%d and 0x%04X:%d)" % (
                    source, name, o.index, o.sub, index, sub))
            self._by_name[name] = obj
            self._by_address[(index, sub)] = obj
            self.objects.append(obj)

    @staticmethod
    def _field(section, name, key):
        v = section.get(key)
        if v is None:
            raise EdsError("[%s] has no %s" % (name, key))
        return v.strip()

    @classmethod
    def load(cls, path):
        with open(path, encoding="ascii", errors="replace") as f:
            return cls(f.read(), source=str(path))

    def names(self):
        return [o.name for o in self.objects]

    def find(self, name):
        """The object named name (a slug name or "0xIIII[:S]"); EdsError if none."""
        m = re.fullmatch(r"0x([0-9a-fA-F]{1,4})(?::(\d+))?", name.strip())
        if m:
            key = (int(m.group(1), 16), int(m.group(2) or 0))
            if key in self._by_address:
                return self._by_address[key]
        elif name in self._by_name:
            return self._by_name[name]
        raise EdsError("%s has no object %r" % (self.source, name))

    def at(self, index, sub=0):
        return self._by_address.get((index, sub))

    def record(self, prefix):
        """The variables of the record named prefix (slug of its ParameterName), by sub-index."""
        return [o for o in self.objects if o.name.startswith(prefix + ".") and o.sub != 0]

"""ftsmc_client: a host client for the ftsmc controller (node 127) over CANopen SDO."""
from .controller import Controller, Refused, open_bus, DEFAULT_EDS  # noqa: F401
from .eds import Eds, EdsError, slug  # noqa: F401
from .sdo import SdoAbort, SdoClient, SdoError, SdoTimeout, ABORT_SENTENCES  # noqa: F401

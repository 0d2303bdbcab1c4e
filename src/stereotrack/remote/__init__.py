"""Remote operation over Zenoh: the operator's station onshore, the cell offshore (docs/remote.md).

Key expressions (:mod:`~stereotrack.remote.keys`), payload schemas (:mod:`~stereotrack.remote.
schemas`) and their codec (:mod:`~stereotrack.remote.codec`), the clock offset and delay from the
messages (:mod:`~stereotrack.remote.clock`), the cell's side (:mod:`~stereotrack.remote.
cell_side`: the set-points into the dead-man, status, state and image out), the station
(:mod:`~stereotrack.remote.station`) and its page (:mod:`~stereotrack.remote.page`), the link
emulator (:mod:`~stereotrack.remote.relay`) and the demo (:mod:`~stereotrack.remote.demo`).
Needs the ``remote`` extra (eclipse-zenoh, jsonschema).
"""

from stereotrack.remote.clock import ClockOffsetEstimator
from stereotrack.remote.codec import MessageDroppedError, decode, encode
from stereotrack.remote.keys import link_keys
from stereotrack.remote.relay import LinkEmulator, LinkSettings

__all__ = ["ClockOffsetEstimator", "LinkEmulator", "LinkSettings", "MessageDroppedError", "decode",
           "encode", "link_keys"]

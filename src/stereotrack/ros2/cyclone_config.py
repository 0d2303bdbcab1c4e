"""Cyclone DDS configurations (XML) the bridge and the tests use.

:func:`loopback_config`: every participant on ``lo`` only, multicast off, discovery by unicast
to 127.0.0.1 (the participant indices ``0 .. max_participants - 1`` are probed there): two
processes on one machine find each other without any other interface or any multicast route
(a test's or a machine's without a network). A ROS 2 node on the same machine joins with
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``. Without a configuration Cyclone uses its own
defaults (every multicast-capable interface) or ``CYCLONEDDS_URI``.
"""

from __future__ import annotations

__all__ = ["loopback_config"]


def loopback_config(max_participants: int = 20, *, ignore_type_information: bool = False) -> str:
    """The XML of a loopback-only domain (module docstring); ``ignore_type_information``: also
    ignore eProsima's type information (vendor 1.15: Fast DDS 3, ROS 2 Kilted, whose type
    objects Cyclone rejects for types with sequences)."""
    compat = ("<Compatibility><IgnoreTypeInformation>1.15</IgnoreTypeInformation>"
              "</Compatibility>" if ignore_type_information else "")
    return ("<CycloneDDS><Domain Id=\"any\"><General><Interfaces>"
            "<NetworkInterface name=\"lo\"/></Interfaces>"
            "<AllowMulticast>false</AllowMulticast></General>"
            "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
            f"<MaxAutoParticipantIndex>{int(max_participants) - 1}</MaxAutoParticipantIndex>"
            "<Peers><Peer Address=\"127.0.0.1\"/></Peers></Discovery>"
            f"{compat}</Domain></CycloneDDS>")

"""Report section 9: collision avoidance in the shared cell (beyond the paper, Section IX-B).

The section itself lives with the collision package: :func:`stereotrack.collision.report.section`
(the crossing scenario with avoidance on and off: clearance and pointing error over time).
"""

from stereotrack.collision.report import section as run

__all__ = ["run"]

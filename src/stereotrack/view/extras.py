"""Imports of the optional extras, with a clear message when one is missing.

The viewer needs ``viser`` (extra ``view``), the robot meshes need ``rtbdata`` (extra ``view``,
package ``rtb-data``) and the gamepad needs ``pygame`` (extra ``teleop``). Nothing is imported
until a function here is called.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from stereotrack.view.errors import MissingExtraError

__all__ = ["require"]


def require(module: str, extra: str, purpose: str) -> ModuleType:
    """Import ``module`` or raise :class:`MissingExtraError` naming the extra to install."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        if exc.name is not None and exc.name != module and not module.startswith(exc.name):
            raise  # the module exists but one of its own imports failed: show that
        raise MissingExtraError(module.split(".")[0], extra, purpose) from None

"""Moved: the depth camera's pure-numpy geometry is ``msea_drake.core.depth_geometry``.

It is pure math (no Drake import), so it belongs to the core row of
docs/layout.md's layers table. This module re-exports what
``msea_drake.scenes.arm.contact_pairs`` still imports from here (an import
down the table) until that module imports the new path; then it goes.
"""

from msea_drake.core.depth_geometry import segments_closest

__all__ = ["segments_closest"]

"""pumaga: collision-free paths and minimum-time trajectories for industrial robot arms
with genetic algorithms (Abu-Dakka 2011), with a Rust core.

Units are SI and radians throughout.
"""

from ._native import Robot, __version__

__all__ = ["Robot", "__version__"]

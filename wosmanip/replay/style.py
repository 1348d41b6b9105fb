"""How a replay looks: the colours, opacities and display sizes of what it draws.

One place for them, because three modules use them: the geometry (the robot's colour), the builder
(everything else it draws) and the page (the legend's swatches). Colours are 0xRRGGBB integers and
opacities are in [0, 1]. The sizes are fractions of the arm's reach (the largest distance of a
joint origin or of the end-effector from the world origin along the path), so that a drawing looks
the same at any scale; they are for display only and change nothing that was planned.
"""

from __future__ import annotations

# Colours (0xRRGGBB) and opacities of the drawn elements.
ROBOT_COLLISION_COLOR = 0xF28E2B
START_COLOR = 0x2CA02C
GOAL_COLOR = 0x9467BD
GHOST_OPACITY = 0.4
OBSTACLE_COLOR = 0xD62728
OBSTACLE_OPACITY = 0.85
TRACE_COLOR = 0xFFD21F
SAFE_BALL_COLOR = 0xBFEFFF
SAFE_BALL_OPACITY = 0.08
GRID_COLOR = 0x5A5A5A

MIN_LINK_RADIUS = 0.0125  # display radius of radius-0 links, as a fraction of the reach
MARKER_RADIUS = 0.02  # display radius of point obstacles, as a fraction of the reach
TRACE_RADIUS = 0.007  # trace tube radius, as a fraction of the reach

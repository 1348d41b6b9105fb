"""meshcat, imported once and quietly, and the viewer script that every replay page inlines.

The other replay modules take meshcat from here rather than importing it themselves, so that the
import-time warning is silenced in one place, whichever of them is imported first.
"""

from __future__ import annotations

import warnings
from pathlib import Path

with warnings.catch_warnings():
    # Importing meshcat imports its ZMQ server module, which uses a deprecated pyzmq module; the
    # replay never starts that server.
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.animation as mc_animation
    import meshcat.geometry as mg

__all__ = ["VIEWER_JS", "mc_animation", "meshcat", "mg"]

#: meshcat's viewer bundle (three.js and its command handling), inlined into each page.
VIEWER_JS = Path(meshcat.viewer_assets_path()) / "dist" / "main.min.js"

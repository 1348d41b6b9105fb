"""``python -m wosmanip``: the same as the ``wosmanip`` command."""

from __future__ import annotations

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())

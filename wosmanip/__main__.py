"""``python -m wosmanip``: the same as the ``wosmanip`` command."""

from __future__ import annotations

import sys

from .cli import console_main

if __name__ == "__main__":
    sys.exit(console_main())

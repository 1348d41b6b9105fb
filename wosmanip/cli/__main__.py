"""``python -m wosmanip.cli``: the command line."""

import sys

from . import console_main

sys.exit(console_main())

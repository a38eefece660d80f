"""``python -m airl.cli``: the same as the ``airl`` command."""

import sys

from airl.cli import main

sys.exit(main())

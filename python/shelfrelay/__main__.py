"""``python -m shelfrelay``: the same as the ``shelfrelay`` command."""

import sys

from shelfrelay.cli import main

sys.exit(main())

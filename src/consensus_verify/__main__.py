"""``python -m consensus_verify`` -- the same as the ``consensus-verify`` command."""

import sys

from .cli import main

sys.exit(main())

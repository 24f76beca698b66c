"""``python -m pingpong_irl.cli``: the same as the ``pingpong-irl`` command."""

import sys

from . import main

sys.exit(main())

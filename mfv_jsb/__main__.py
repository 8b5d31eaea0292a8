"""``python -m mfv_jsb``: the ``mfv-jsb`` command."""

import sys

from mfv_jsb.cli import main

sys.exit(main())

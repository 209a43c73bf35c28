"""``python -m aeotts_mj`` is the ``aeotts`` console script."""

import sys

from aeotts_mj.cli import main

sys.exit(main())

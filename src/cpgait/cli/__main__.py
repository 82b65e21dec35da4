"""``python -m cpgait.cli``."""

import sys

from . import main

sys.exit(main())

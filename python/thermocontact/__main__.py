"""``python -m thermocontact`` = the ``thermocontact`` command."""

import sys

from .cli import main

sys.exit(main())

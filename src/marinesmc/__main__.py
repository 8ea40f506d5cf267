"""``python -m marinesmc``: the command line (:func:`marinesmc.cli.main`)."""

import sys

from marinesmc.cli import main

if __name__ == "__main__":  # not on import (the documentation build imports every module)
    sys.exit(main())

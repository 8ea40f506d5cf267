import sys

from marinesmc.cli import main

sys.exit(main())

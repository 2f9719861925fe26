import sys

from gkshot.cli import main

sys.exit(main())

import sys

from flap_tools.cli import main

sys.exit(main())

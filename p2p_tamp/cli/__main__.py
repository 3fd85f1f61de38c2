import sys

from p2p_tamp.cli import main

sys.exit(main())

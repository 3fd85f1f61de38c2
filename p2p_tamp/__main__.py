"""`python -m p2p_tamp` is the `p2p` command."""

import sys

from p2p_tamp.cli import main

sys.exit(main())

"""`python -m ramp_bringup_scripts.bench` (what `make bench` runs)."""
import sys

from . import main

sys.exit(main())

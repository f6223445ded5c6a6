"""python3 -m cpmflume: the post-processing command line."""
import sys

from .cli import main

sys.exit(main())

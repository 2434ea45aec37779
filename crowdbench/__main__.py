"""``python -m crowdbench``: the ``crowdbench`` command, with the current folder importable.

Python searches the current folder for imports under ``-m`` (a console script does not), so a
planner in a package beside you loads as ``--planner my_pkg.planner:Slow`` without installing.
"""

import sys

from crowdbench.cli import main

sys.exit(main())

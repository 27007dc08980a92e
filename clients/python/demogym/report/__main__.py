"""`/usr/bin/python3 -m demogym.report RUN_DIR` (see demogym.report)."""
import sys

from demogym.report import main

sys.exit(main())

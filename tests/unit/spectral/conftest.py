"""Make the synthetic-signal helpers of this folder importable from sibling test folders."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

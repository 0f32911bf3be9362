"""Shared test fixtures. Numerical tests compare with known truth within stated tolerances."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"

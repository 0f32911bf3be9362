"""`flightid pipeline` and `flightid demo`: the offline campaign pipeline (issue 6)."""

from __future__ import annotations

import argparse
import sys

from flightid.cli import command

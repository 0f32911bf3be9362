"""`flightid demo`: generate the synthetic campaign, process it as a pipeline job and serve the
dashboard on it (issues 6-8)."""

from __future__ import annotations

import argparse
import sys

from flightid.cli import command

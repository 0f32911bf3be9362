"""`flightid simulate-campaign`: the synthetic flight-test campaign (issue 3)."""

from __future__ import annotations

import argparse
import sys

from flightid.cli import command

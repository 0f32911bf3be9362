"""`flightid frequency-response`: composite / conditioned / JIO responses from records (issue 4)."""

from __future__ import annotations

import argparse
import sys

from flightid.cli import command

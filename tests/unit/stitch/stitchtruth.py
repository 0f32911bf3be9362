"""Constants of the stitching tests' truth anchors (a module of its own: several test folders
have a ``conftest.py``, so ``from conftest import ...`` would find whichever pytest loaded)."""

ALT_FT = 20000.0
ANCHOR_KIAS = (200.0, 250.0, 300.0, 360.0, 420.0)

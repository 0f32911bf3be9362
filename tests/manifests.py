"""The campaign manifest the tests write by hand (docs/formats.md §7), in one place.

``MANIFEST``: the aircraft, the heavy loading and test point TP3 (20,000 ft, 300 KIAS); a test
adds its ``[[record]]`` tables with :func:`record_table` (or :func:`manifest`) and changes what
it is about with ``str.replace``. Tests that check the manifest reader itself (other inertia
units, a second loading, identification tables) add those tables to the same head. A module of
its own, importable from every test folder (``tests/`` is on the path through its conftest).
"""

from __future__ import annotations

AIRCRAFT = """\
[aircraft]
name = "NF-16D VISTA (synthetic)"
wing_area_ft2 = 300.0
span_ft = 30.0
chord_ft = 11.32
"""

HEAVY_LOADING = """
[[loading]]
name = "heavy"
weight_lb = 27387
xcg_in = 324.9
zcg_in = 93.2
ixx_slugft2 = 10773.0
iyy_slugft2 = 73353.0
izz_slugft2 = 91638.0
ixz_slugft2 = 228.7
"""

TP3 = """
[[test_point]]
id = "TP3"
alt_ft = 20000
kias = 300
loading = "heavy"
"""

MANIFEST = AIRCRAFT + HEAVY_LOADING + TP3


def _toml(value: object) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str):
        return f'"{value}"'
    return repr(value)


def record_table(file: str, **keys: object) -> str:
    """One ``[[record]]`` table: ``file`` and ``keys`` in the order given."""
    return "\n[[record]]\n" + "".join(f"{k} = {_toml(v)}\n" for k, v in {"file": file, **keys}.items())


def manifest(*records: str, head: str = MANIFEST) -> str:
    """``head`` followed by the ``[[record]]`` tables ``records`` (from :func:`record_table`)."""
    return head + "".join(records)

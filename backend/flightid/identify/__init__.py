"""Identification: the CIFER cost (``cost``), NAVFIT-like transfer functions (``tfit``),
model structures of Eqs. 7-8 (``structures``), DERIVID-like point models with Cramer-Rao bounds
and structure determination (``derivid``), time-domain verification (``verify``) and LSS speed
derivatives (``lss``). docs/method.md §7-10. Import the submodules directly."""

"""Small wording helpers shared by the command line, the reports and the figures."""

import re


def count(n, noun: str) -> str:
    """``n`` and ``noun``, in the plural unless ``n`` is 1: ``count(1, "cycle")`` is ``"1 cycle"``."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"

#: a measured number: not one inside an identifier (P1, d_1, x2) nor an equation's or table's number
_MEASURED_NUMBER = re.compile(r"(?<![\w.])(?<!eq\. )(?<!eqs\. )(?<!eq\. \()(?<!equation )(?<!Table )"
                               r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def mask_numbers(text: str, mark: str = "…") -> str:
    """``text`` with its measured numbers replaced by ``mark``, so that like messages group together.

    Numbers inside identifiers (``P1``, ``P2``, ``d_1``) and those naming an equation or a table
    (``eq. 27``, ``Table 2``) are kept: ``"non-finite P1/P2 samples in 3 cycles"`` becomes
    ``"non-finite P1/P2 samples in … cycles"``.
    """
    return _MEASURED_NUMBER.sub(mark, str(text))

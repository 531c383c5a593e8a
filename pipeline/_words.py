"""Small wording helpers shared by the command line, the reports and the figures."""


def count(n, noun: str) -> str:
    """``n`` and ``noun``, in the plural unless ``n`` is 1: ``count(1, "cycle")`` is ``"1 cycle"``."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"

"""One module per ``drillproc`` sub-command; each defines ``command``."""

from .._words import count  # noqa: F401  (the commands' "1 cycle" / "2 cycles")

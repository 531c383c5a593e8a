"""One module per ``drillproc`` sub-command; each defines ``command``."""

"""One module per ``drillproc`` sub-command; each defines ``command``."""

from .._words import count  # noqa: F401  (the commands' "1 cycle" / "2 cycles")


#: options that only ``drillproc ingest`` takes, which a reader's message may name
INGEST_ONLY = ("--unit", "--fs", "--allow-gaps", "--channel", "--ambient", "--require", "--drop")
#: ... and the commands that take one of them too (``drillproc info --drop`` previews an ingest)
ALSO_TAKEN_BY = {"--drop": ("info",)}


def read_export(command: str, path, **kwargs):
    """:func:`pipeline.io.read` for ``drillproc COMMAND``, whose message names the ingest step for ingest's options.

    A reader's one-line advice ("Give it with --unit P1=bar", "pass --allow-gaps") names options of
    ``drillproc ingest``; analyse and info answered such advice with "No such option '--unit'"
    (session 19's ingest review). The message then says to ingest the export first.
    """
    import re

    from ..errors import DrillprocError
    from ..io import read

    try:
        return read(path, **kwargs)
    except DrillprocError as exc:
        said = [o for o in INGEST_ONLY if re.search(rf"{re.escape(o)}\b", exc.cli_message)
                and command not in ALSO_TAKEN_BY.get(o, ())]
        if not said:
            raise
        note = (f" ({' and '.join(dict.fromkeys(said))} {'is an option' if len(said) == 1 else 'are options'} "
                f"of drillproc ingest: 'drillproc ingest {path} ... -o REC.h5' first, then 'drillproc "
                f"{command} REC.h5'.)")
        if exc.cli is not None:          # (the message the CLI prints)
            exc.cli += note
        exc.args = (f"{exc}{note}",)
        raise

"""Safe output: refuse to overwrite without ``force`` (--force), write to a temporary name, rename on success."""

from __future__ import annotations

import contextlib
import os
import shutil
import stat
import tempfile
from pathlib import Path

from .errors import OutputExistsError, UnsafeOutputError, worded


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _inside(child: Path, parent: Path) -> bool:
    """True if resolved ``child`` is ``parent`` or lies under it."""
    return child == parent or parent in child.parents


def input_dirs(*dirs) -> list:
    """Input directories and the files directly in them, as ``inputs`` for :func:`check_output`."""
    items = []
    for d in dirs:
        if d is None:
            continue
        items.append(d)
        if Path(d).is_dir():
            items.extend(p for p in Path(d).iterdir() if p.is_file())
    return items


def check_output(path, force: bool, inputs=(), foreign_ok: bool = False, *, late: bool = False,
                 directory: bool = False) -> Path:
    """Check an output path before any work; return it as a Path.

    Raises :class:`OutputExistsError` if ``path`` exists and ``force`` is false, and
    :class:`UnsafeOutputError` if replacing it could destroy something that is not an output: the
    current directory or one of its parents (``-o .``, ``-o ""``, ``-o ..``), the filesystem root
    or the home directory, or a path that is or holds one of ``inputs`` (files or directories the
    command reads).

    Parameters
    ----------
    path : str or Path
        The output file or directory.
    force : bool
        Allow replacing an existing ``path``.
    inputs : iterable of str or Path, default ()
        Files and directories the command reads (:func:`input_dirs`); None entries are ignored.
    foreign_ok : bool, default False
        Skip :func:`check_replaceable` (a caller that judges an existing directory itself).
    late : bool, default False
        The writers' check when they start, after the work: an output this process found free
        before has appeared meanwhile, and the refusal says that the results are not written.
    directory : bool, default False
        The output is a directory: an existing regular file there is refused even with ``force``
        (no command's directory output is a file; ``report -o notes.txt --force`` deleted the notes).

    Returns
    -------
    Path

    Raises
    ------
    OutputExistsError
        ``path`` exists and ``force`` is False.
    UnsafeOutputError
        An empty path, the current directory or a parent of it, the root or home directory, a
        path that is or holds an input, or a device, FIFO or socket; with ``directory``, a regular file.
    """
    raw = str(path)
    path = Path(path)
    if raw.strip() == "":
        raise worded(UnsafeOutputError, lambda w: f"The output path is empty; give a new file or directory name "
                                                  f"{w['with_output']}.")
    target = path.resolve()
    cwd = Path.cwd().resolve()
    if _inside(cwd, target) or target == Path(target.anchor) or target == Path.home().resolve():
        raise worded(UnsafeOutputError, lambda w: f"Refusing to write the output to '{raw}': it is the current "
                     "directory, one of its parents, the home directory or the root, which replacing the output "
                     f"would delete. Give a new directory name {w['with_output']}.")
    for item in inputs:
        if item is None:
            continue
        src = Path(item).resolve()
        if _inside(src, target):
            raise UnsafeOutputError(f"Refusing to write the output to '{raw}': it is or holds the input '{item}', "
                                    "which replacing the output would delete. Choose another output path.")
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        mode = None
    except OSError:                       # e.g. a name too long: the write reports it
        mode = None
    if mode is not None and not (stat.S_ISREG(mode) or stat.S_ISDIR(mode) or stat.S_ISLNK(mode)):
        raise worded(UnsafeOutputError, lambda w: f"Refusing to write the output to '{raw}': it is a device, FIFO "
                     "or socket, not a file or directory that an output could replace. Give a new file name "
                     f"{w['with_output']}.")
    if directory and mode is not None and stat.S_ISREG(mode):
        raise worded(UnsafeOutputError, lambda w: f"Refusing to replace '{raw}': it is a file, and this output is "
                     f"a directory ({w['force']} replaces an earlier output directory, never a file). Give a new "
                     f"directory name {w['with_output']}, or move the file away.")
    in_use = _entries(path) != []         # (an empty directory has nothing in it to lose)
    if in_use and force and not foreign_ok:
        check_replaceable(path, raw)
    appeared = late and target in _CLEARED
    if late:
        _CLEARED.discard(target)          # (a later write of this process has no start check to go by)
    if in_use and path.exists() and not force:
        # found free by the command's own check and there now, when the writer starts: it appeared while
        # the command ran, and the message says so (session 20's verification review)
        raise OutputExistsError(path, appeared=appeared)
    if not late:
        _CLEARED.add(target)
    return path


#: Output paths :func:`check_output` found free (absent or empty) in this process, resolved.
_CLEARED: set = set()


def check_replaceable(path, raw: str | None = None) -> None:
    """:class:`UnsafeOutputError` if ``path`` is a directory holding files that no drillproc command wrote.

    ``--force`` replaces an output; a directory without one of :data:`OUTPUT_MARKS` at its top is not
    one (``analyse -o res --force`` deleted the notes and photos a test engineer kept in ``res/``,
    session 19's ingest review). Empty directories, files and symlinks pass.
    """
    path = Path(path)
    entries = _entries(path)
    if not entries or ".drillproc-demo" in entries:      # (the demo's marker claims the whole directory)
        return
    if any(name in entries for name in OUTPUT_MARKS):
        # an output with the user's own files added beside it (thesis.docx next to summary.json) was
        # wiped whole (session 19's verification review): only what drillproc writes may be replaced
        entries = [e for e in entries if e not in OUTPUT_NAMES and not e.endswith(".png")]
        if not entries:
            return
    shown = ", ".join(sorted(entries)[:3]) + (", ..." if len(entries) > 3 else "")
    raise worded(UnsafeOutputError, lambda w: f"Refusing to replace '{raw if raw is not None else path}': it is a "
                 f"directory holding files drillproc did not write ({shown}); {w['force']} replaces only a drillproc "
                 f"output directory (one with {', '.join(OUTPUT_MARKS[:-1])} or {OUTPUT_MARKS[-1]}). Choose "
                 f"{w['another_output']}, or move those files out first.")


#: a directory holding one of these at its top is a drillproc output, which --force may replace
OUTPUT_MARKS = ("summary.json", "report.json", "sweep.csv", ".drillproc-demo")
#: what the commands write at the top of an output directory (and figures, ``*.png``): anything else
#: beside them is the user's, and the directory is not replaced
OUTPUT_NAMES = frozenset(OUTPUT_MARKS) | {
    "cycles.csv", "analysis.h5", "simulation.h5", "recording.h5", "report.html", "report.pdf", "table2.csv",
    "table2.md", "results.csv", "results.md", "figures", "runs", "analysis", "simulation", "report"}


def _entries(path: Path) -> list | None:
    """The names in directory ``path`` (not following a symlink), or None if it is no directory."""
    if path.is_symlink() or not path.is_dir():
        return None
    try:
        return [e.name for e in os.scandir(path)]
    except OSError:
        return None


#: characters of the output's name kept in its temporary name (a long name plus the temporary
#: suffix would pass the file system's 255-byte limit for a name the output itself fits in)
TEMP_NAME_CHARS = 32


def _temp_prefix(path: Path) -> str:
    """``.NAME.`` for the temporary file or directory beside ``path``, NAME cut to :data:`TEMP_NAME_CHARS`."""
    return f".{path.name[:TEMP_NAME_CHARS]}."


def remove_path(path: Path) -> None:
    """Delete ``path``: a directory tree, or a file or symlink (never what a symlink points to).

    Parameters
    ----------
    path : Path
        What to delete; nothing happens if it does not exist.
    """
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()


def _make_parents(path: Path) -> list:
    """Create the missing parent directories of ``path``; return them, deepest first."""
    made = []
    parent = path.parent
    while not parent.exists():
        made.append(parent)
        parent = parent.parent
    path.parent.mkdir(parents=True, exist_ok=True)
    return made


def _remove_empty(dirs) -> None:
    """Remove directories that :func:`_make_parents` created, if the failed write left them empty."""
    for d in dirs:
        try:
            d.rmdir()
        except OSError:
            break


@contextlib.contextmanager
def atomic_file(path, force: bool = False, suffix: str | None = None):
    """Yield a temporary path beside ``path``; rename it onto ``path`` only if the block succeeds.

    The temporary file is removed on failure, so no half-written output is left.

    Parameters
    ----------
    path : str or Path
        The output file; missing parent directories are created (and removed again on failure).
    force : bool, default False
        Replace an existing ``path`` (a directory there is deleted).
    suffix : str, optional
        Suffix of the temporary name (default ``".tmp"``).

    Yields
    ------
    Path
        The temporary file (created empty) to write.

    Raises
    ------
    OutputExistsError, UnsafeOutputError
        See :func:`check_output`; also when ``path`` appears while the block runs.
    """
    path = check_output(path, force, late=True)
    made = _make_parents(path)
    fd, tmp = tempfile.mkstemp(prefix=_temp_prefix(path), suffix=suffix or ".tmp", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        if (path.exists() or path.is_symlink()) and not force and _entries(path) != []:
            raise OutputExistsError(path, appeared=True)   # appeared while this command ran: not ours to replace
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        if tmp.exists():
            # mkstemp creates the file 0600; give the output an ordinary new file's permissions
            os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        _remove_empty(made)
        raise


@contextlib.contextmanager
def atomic_dir(path, force: bool = False):
    """Yield a temporary directory beside ``path``; move it onto ``path`` only if the block succeeds.

    Parameters
    ----------
    path : str or Path
        The output directory; missing parent directories are created (and removed again on failure).
    force : bool, default False
        Replace an existing ``path`` (a directory; a regular file there is refused: :func:`check_output`).

    Yields
    ------
    Path
        The temporary directory (created empty) to fill.

    Raises
    ------
    OutputExistsError, UnsafeOutputError
        See :func:`check_output`; also when ``path`` appears while the block runs without ``force``.
    """
    path = check_output(path, force, late=True, directory=True)
    made = _make_parents(path)
    tmp = Path(tempfile.mkdtemp(prefix=_temp_prefix(path), suffix=".tmp", dir=path.parent))
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp creates it 0700
        if path.exists() or path.is_symlink():
            if not force and _entries(path) != []:   # appeared while this command ran: not ours to replace
                raise OutputExistsError(path, appeared=True)
            remove_path(path)
        os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        _remove_empty(made)
        raise


#: first line of every CSV that drillproc writes from synthetic data; readers skip it with
#: ``pandas.read_csv(path, comment="#")`` (spreadsheets show it as the first row)
SYNTHETIC_CSV_LINE = "# SYNTHETIC DATA: simulated or constructed; not a field measurement"


def csv_preamble(synthetic: bool | str) -> str:
    """The comment line that labels a CSV table as synthetic, or ``""`` for measured data.

    ``synthetic`` is True for :data:`SYNTHETIC_CSV_LINE`, a string for a table that needs to say more
    precisely what is synthetic (``# SYNTHETIC DATA: <it>``), False or ``""`` for none.

    Parameters
    ----------
    synthetic : bool or str
        See above.

    Returns
    -------
    str
        One line ending in a newline, or ``""``.
    """
    if not synthetic:
        return ""
    return (SYNTHETIC_CSV_LINE if synthetic is True else f"# SYNTHETIC DATA: {synthetic}") + "\n"


def write_csv_table(frame, path, *, synthetic: bool | str, float_format: str | None = None) -> None:
    """Write a pandas table to ``path`` as CSV, with the synthetic comment line first if ``synthetic``.

    ``synthetic`` as in :func:`csv_preamble`. ``path`` is the temporary name inside
    :func:`atomic_file` / :func:`atomic_dir`.

    Parameters
    ----------
    frame : pandas.DataFrame
        The table; written without its index.
    path : str or Path
        The file to write (overwritten).
    synthetic : bool or str
        The synthetic label, as in :func:`csv_preamble` (keyword only).
    float_format : str, optional
        ``%``-format of the floats (``"%.9g"``); pandas' default repr when None.
    """
    with open(path, "w", newline="", encoding="utf-8") as fh:
        fh.write(csv_preamble(synthetic))
        frame.to_csv(fh, index=False, float_format=float_format)

"""The README names only commands, options, scripts, files and Python names that exist.

A design reviewer copies commands from README.md, which has grown over 23 sessions while options, files
and signatures changed. What is checked is read from the README text itself (no list of what it
contains) and looked up in the code:

1. ``drillproc COMMAND ...`` in inline code, fenced or indented code (and a span that starts with a
   command and an option, ``simulate --set delta=0.1``): the command is one of the click group's, and
   every ``-x`` / ``--xyz`` in it is an option of that command or of the group.
2. ``--set NAME=...`` with a literal NAME (``d_1+d_2`` is two): each name is a parameter of the shipped
   parameter file. An all-capitals NAME is a placeholder (``--set NAME=VALUE``).
3. ``python scripts/X.py ...`` / ``benchmarks/X.py ...`` (and a span that starts with a script's bare
   name, ``search_contrast.py --free-air ...``): the script exists and takes every option shown (its
   argparse parser, captured in one subprocess that runs the scripts up to ``parse_args``). A bare
   ``X.py`` in backticks is a file somewhere in the repository.
4. A standalone option span (```--no-pdf```): an option of some drillproc command or repository script;
   another program's option is written with its program (```timeout --preserve-status```).
5. Paths under the repository's top-level folders (``pipeline/``, ``tests/``, ``.ci/``, ...; read from
   the tree), backticked or not: they exist (a ``*`` is globbed). Paths the ``.gitignore`` ignores
   (``reports/demo/``, ``__pycache__``) are generated outputs, not repository files; output paths such
   as ``DIR/summary.json`` and places outside the tree (``experiments/...`` on a local branch) do not
   start with a top-level folder and are not checked.
6. ``pipeline.x.y`` names resolve (imported); where the README writes a call or a signature
   (``pipeline.sim.simulate(params, duration, overrides=...)``), each keyword is a parameter of the
   function, ``overrides={'NAME': ...}`` names parameters, and a full signature (one with a bare ``*``)
   lists the function's parameters and defaults as they are. A ``name=`` span in a sentence that names
   ``pipeline.*`` functions is a parameter of at least one of them.

Not checked: option values and placeholders, option names in plain prose outside backticks, methods
(``.write(dir, force=False)``) and bare function names (``write_testlab_text(...)``), short options of
other programs (``-v7.3``), and whether each command the README describes does what it says.
"""

from __future__ import annotations

import ast
import fnmatch
import functools
import importlib
import inspect
import json
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: the README checked (the self-tests give the checks a broken copy instead)
README = ROOT / "README.md"
SCRIPT_DIRS = ("scripts", "benchmarks")


# --------------------------------------------------------------------------------------------------
# the README's code: inline spans, fenced and indented code lines, each with its line number

class Code:
    def __init__(self, text: str, line: int, name: str = "README"):
        self.text, self.line, self.name = text, line, name

    def __repr__(self):
        return f"{self.name} line {self.line}: `{self.text}`"


class Readme:
    def __init__(self, path: Path):
        self.path = Path(path)
        self.name = "README" if self.path.name == "README.md" else str(self.path.relative_to(ROOT))
        self.text = self.path.read_text(encoding="utf-8")
        self.spans: list[Code] = []          # inline code
        self.code_lines: list[Code] = []     # fenced and indented code
        self.prose = ""                      # the text without fenced blocks (spans kept)
        self._parse()

    def line_of(self, offset: int) -> int:
        """The line of ``offset`` in :attr:`prose` (the README's line: fenced lines are kept empty)."""
        return self.prose.count("\n", 0, offset) + 1

    def _parse(self):
        prose, fenced = [], False
        for number, line in enumerate(self.text.splitlines(keepends=True), start=1):
            if line.lstrip().startswith("```"):
                fenced = not fenced
                prose.append("\n")
            elif fenced:
                self.code_lines.append(Code(line.strip(), number, self.name))
                prose.append("\n")
            else:
                if re.match(r" {4,}(drillproc|python) ", line):
                    self.code_lines.append(Code(line.strip(), number, self.name))
                prose.append(line)
        self.prose = "".join(prose)          # same line numbers as the README
        for m in re.finditer(r"`([^`]+)`", self.prose):
            self.spans.append(Code(m.group(1), self.line_of(m.start()), self.name))

    @property
    def code(self) -> list[Code]:
        return self.spans + self.code_lines

    def sentences(self):
        """(text, line) of each sentence of the prose, split outside code spans."""
        masked = re.sub(r"`[^`]+`", lambda m: m.group(0).replace(".", "\0"), self.prose)
        start = 0
        for m in re.finditer(r"\.(?=\s+[A-Z(`*])|\n\s*\n", masked):
            yield self.prose[start:m.end()], self.line_of(start)
            start = m.end()
        yield self.prose[start:], self.line_of(start)


@functools.lru_cache(maxsize=None)
def _readme(path: Path) -> Readme:
    return Readme(path)


#: the documents beside it whose commands, paths and names are checked alike (the history of the README's
#: benchmarks and audits, moved out of it in session 24)
DOCS = sorted((ROOT / "docs").glob("*.md"))


@pytest.fixture(scope="module", params=[README, *DOCS], ids=lambda p: p.name)
def readme(request) -> Readme:
    return _readme(request.param)


@pytest.fixture(scope="module")
def main_readme() -> Readme:
    return _readme(README)


# --------------------------------------------------------------------------------------------------
# what exists: the click commands, the parameters, the scripts' options, the tree

@functools.lru_cache(maxsize=None)
def _cli():
    from pipeline._cli import main as group

    return group


def _options(command) -> set[str]:
    import click

    return {o for p in command.params if isinstance(p, click.Option) for o in (*p.opts, *p.secondary_opts)}


def _global_options() -> set[str]:
    return _options(_cli()) | {"-h", "--help"}


@functools.lru_cache(maxsize=None)
def _parameters() -> frozenset:
    from pipeline.params import load_params

    return frozenset(load_params().as_dict())


_CAPTURE = r"""
import argparse, json, runpy, sys
class Captured(BaseException):
    pass
def capture(self, *args, **kwargs):
    raise Captured(self)
argparse.ArgumentParser.parse_args = argparse.ArgumentParser.parse_known_args = capture
out = {}
for path in sys.argv[1:]:
    sys.argv = [path]
    try:
        runpy.run_path(path, run_name="__main__")
        out[path] = None
    except Captured as exc:
        out[path] = sorted(exc.args[0]._option_string_actions)
    except BaseException as exc:
        out[path] = f"{type(exc).__name__}: {exc}"
print(json.dumps(out))
"""


@functools.lru_cache(maxsize=None)
def _script_options(paths: tuple) -> dict:
    """{path: sorted option strings} of each script's argparse parser, run up to its ``parse_args``."""
    if not paths:
        return {}
    out = subprocess.run([sys.executable, "-c", _CAPTURE, *paths], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def _all_scripts() -> tuple:
    return tuple(sorted(str(p.relative_to(ROOT)) for d in SCRIPT_DIRS for p in (ROOT / d).rglob("*.py")))


@functools.lru_cache(maxsize=None)
def _top_level() -> tuple:
    """The repository's top-level folders (not ignored ones such as a venv)."""
    return tuple(sorted(p.name for p in ROOT.iterdir()
                        if p.is_dir() and p.name != ".git" and not _ignored(p.name)))


@functools.lru_cache(maxsize=None)
def _ignore_patterns() -> tuple:
    path = ROOT / ".gitignore"
    lines = path.read_text().splitlines() if path.exists() else []
    return tuple(s.strip() for s in lines if s.strip() and not s.startswith("#"))


def _ignored(relpath: str) -> bool:
    """Whether .gitignore ignores ``relpath`` or a folder on it (the patterns drillproc's uses: no ``!``)."""
    parts = [p for p in relpath.strip("/").split("/") if p]
    for pattern in _ignore_patterns():
        bare = pattern.strip("/")
        if "/" in bare:        # anchored at the root
            if any(fnmatch.fnmatch("/".join(parts[:k]), bare) for k in range(1, len(parts) + 1)):
                return True
        elif any(fnmatch.fnmatch(p, bare) for p in parts):
            return True
    return False


# --------------------------------------------------------------------------------------------------
# reading invocations

def _tokens(text: str) -> list[str]:
    text = text.replace("\n", " ")
    try:
        tokens = shlex.split(text)
    except ValueError:
        tokens = text.split()
    return [t.strip("[]") for t in tokens if t.strip("[]")]


def _is_option(token: str) -> bool:
    return re.match(r"--?[A-Za-z]", token) is not None


def _option_names(token: str) -> list[str]:
    """``--set=x`` -> ``["--set"]``; ``--start/--stop`` -> ``["--start", "--stop"]``."""
    name = token.split("=", 1)[0]
    parts = name.split("/")
    return parts if all(_is_option(p) for p in parts) else [name]


def _invocations(readme: Readme):
    """(Code, tokens after 'drillproc') of each drillproc invocation, up to a shell separator."""
    commands = "|".join(_cli().list_commands(None))
    for code in readme.code:
        text = code.text
        if re.match(rf"({commands})\s+-", text):
            text = "drillproc " + text
        for m in re.finditer(r"(?<![\w/.-])drillproc(?=\s)", text):
            rest = re.split(r"\s(?:\||&&|;|\|\|)\s|\s\|$", text[m.end():])[0]
            yield code, _tokens(rest)


def _placeholder(token: str) -> bool:
    return token.startswith("<") or re.fullmatch(r"[A-Z][A-Z_]*(\.\.\.)?", token) is not None


def _set_names(readme: Readme):
    """(Code, NAME) of each ``--set NAME=...`` with a literal NAME."""
    for code in readme.code:
        tokens = _tokens(code.text)
        for i, token in enumerate(tokens):
            if token.startswith("--set="):
                value = token[len("--set="):]
            elif token == "--set" and i + 1 < len(tokens):
                value = tokens[i + 1]
            else:
                continue
            name, sep, _ = value.partition("=")
            if sep and name and not _placeholder(name):
                yield code, name


def _script_calls(readme: Readme):
    """(Code, script path, [options]) of each ``python scripts/X.py ...`` or a span starting with a script
    (``search_contrast.py --free-air ...``: a bare name is the one script of that name)."""
    tops = "|".join(SCRIPT_DIRS)
    by_name = {}
    for path in _all_scripts():
        by_name.setdefault(Path(path).name, []).append(path)
    for code in readme.code:
        for m in re.finditer(rf"(?:^|\bpython3? +)((?:{tops})/[\w/.-]+\.py|[\w-]+\.py)\b(.*)", code.text, re.S):
            path = m.group(1)
            if "/" not in path:
                if len(by_name.get(path, ())) != 1:
                    continue            # not a script's name alone (test_bare_file_names_exist looks for it)
                path = by_name[path][0]
            rest = re.split(r"\s(?:\||&&|;)\s", m.group(2))[0]
            yield code, path, [o for t in _tokens(rest) if _is_option(t) for o in _option_names(t)]


# --------------------------------------------------------------------------------------------------
# 1-2. drillproc commands, their options and the --set names

def test_readme_is_read(main_readme):
    # the rules below found something to check (a README rewritten in another notation would pass silently)
    assert len(list(_invocations(main_readme))) >= 20
    assert len(list(_set_names(main_readme))) >= 5
    assert len(list(_script_calls(main_readme))) >= 10
    assert DOCS, "docs/*.md: the README's history files"


def test_commands_and_their_options_exist(readme):
    group = _cli()
    problems = []
    for code, tokens in _invocations(readme):
        options = _global_options()
        i = 0
        while i < len(tokens) and _is_option(tokens[i]):
            problems += [f"{code}: drillproc has no global option {o}" for o in _option_names(tokens[i])
                         if o not in options]
            i += 1
        if i == len(tokens) or _placeholder(tokens[i]):
            continue
        name = tokens[i]
        command = group.get_command(None, name)
        if command is None:
            problems.append(f"{code}: no command 'drillproc {name}' (commands: {', '.join(group.list_commands(None))})")
            continue
        options |= _options(command)
        for token in tokens[i + 1:]:
            for option in _option_names(token) if _is_option(token) else ():
                if option not in options:
                    problems.append(f"{code}: 'drillproc {name}' has no option {option} "
                                    f"(its options: {', '.join(sorted(_options(command)))})")
    assert not problems, "\n".join(problems)


def test_set_names_are_parameters(readme):
    known = _parameters()
    problems = [f"{code}: --set {name}=...: '{part}' is not a parameter of pipeline/data/drill_default.toml"
                for code, name in _set_names(readme) for part in name.split("+") if part.strip() not in known]
    assert not problems, "\n".join(problems)


# --------------------------------------------------------------------------------------------------
# 3-4. scripts and standalone options

def test_scripts_exist_and_take_the_options_shown(readme):
    calls = list(_script_calls(readme))
    problems = [f"{code}: no file {path}" for code, path, _ in calls if not (ROOT / path).is_file()]
    wanted = tuple(sorted({path for _, path, options in calls if options and (ROOT / path).is_file()}))
    parsers = _script_options(wanted)
    for code, path, options in calls:
        known = parsers.get(path)
        if not options or path not in parsers:
            continue
        if not isinstance(known, list):
            problems.append(f"{code}: could not read the options of {path}: {known}")
            continue
        for option in options:
            if option not in known:
                close = [k for k in known if k.startswith(option)]
                hint = f" (an abbreviation of {' or '.join(close)}; give it whole)" if close else ""
                problems.append(f"{code}: {path} has no option {option}{hint} (its options: {', '.join(known)})")
    assert not problems, "\n".join(problems)


def test_standalone_options_exist(readme):
    group = _cli()
    known = set(_global_options())
    for name in group.list_commands(None):
        known |= _options(group.get_command(None, name))
    for options in _script_options(_all_scripts()).values():
        known |= set(options or ())
    problems = []
    for code in readme.spans:
        for token in _tokens(code.text)[:1]:
            for option in _option_names(token):                # (--start/--stop)
                if option.startswith("--") and _is_option(option) and option not in known:
                    problems.append(f"{code}: {option} is an option of no drillproc command or repository script")
    assert not problems, "\n".join(problems)


# --------------------------------------------------------------------------------------------------
# 5. repository paths

def _paths(readme: Readme):
    tops = "|".join(re.escape(t) for t in _top_level())
    for m in re.finditer(rf"(?<![\w./<>~$-])((?:{tops})/[\w.*/-]*)", readme.prose):
        yield Code(m.group(1).rstrip(".,;:"), readme.line_of(m.start())), m.group(1).rstrip(".,;:")


def test_repository_paths_exist(readme):
    problems = []
    for code, path in _paths(readme):
        if _ignored(path):
            continue
        if any(c in path for c in "*?["):
            if not list(ROOT.glob(path)):
                problems.append(f"{code}: no file matches {path}")
        elif not (ROOT / path).exists():
            problems.append(f"{code}: no such file or folder in the repository: {path}")
    assert not problems, "\n".join(problems)


def test_bare_file_names_exist(readme):
    """``integrator.py``, ``bench_uff.py``: a Python file of that name is somewhere in the repository."""
    names = {p.name for p in ROOT.rglob("*.py") if not _ignored(str(p.relative_to(ROOT)))}
    problems = [f"{code}: no file {m.group(1)} in the repository" for code in readme.spans
                for m in re.finditer(r"(?<![\w/.-])([\w-]+\.py)\b", code.text) if m.group(1) not in names]
    assert not problems, "\n".join(problems)


# --------------------------------------------------------------------------------------------------
# 6. Python names and their keyword arguments

def _resolved(dotted: str):
    """:func:`_resolve`, or None for a name that does not resolve (which :func:`test_api_names_resolve` reports)."""
    try:
        return _resolve(dotted)
    except (ImportError, AttributeError):
        return None


def _resolve(dotted: str):
    """The object ``pipeline.a.b`` (``pipeline.cli:main`` too) names; raises if there is none."""
    parts = dotted.replace(":", ".").split(".")
    obj = importlib.import_module(parts[0])
    for i, name in enumerate(parts[1:], start=1):
        try:
            obj = getattr(obj, name)
        except AttributeError:
            obj = importlib.import_module(".".join(parts[:i + 1]))
    return obj


_DOTTED = r"\bpipeline(?:[.:][A-Za-z_]\w*)+"


def test_api_names_resolve(readme):
    problems = []
    for m in re.finditer(_DOTTED, readme.prose):
        try:
            _resolve(m.group(0))
        except (ImportError, AttributeError) as exc:
            problems.append(f"{readme.name} line {readme.line_of(m.start())}: {m.group(0)} does not resolve "
                            f"({type(exc).__name__}: {exc})")
    assert not problems, "\n".join(problems)


def _python(text: str) -> str:
    """A span as Python: placeholders (``<Pa>``) as ``...``, the return annotation (``-> X``, ``→ X``) gone."""
    text = re.sub(r"<[^<>`]*>", "...", text.replace("\n", " "))
    return re.split(r"\s*(?:->|→)\s*", text)[0]


def _calls_in(text: str):
    """Each ``pipeline.x(...)`` call or signature in ``text``: (dotted name, argument text)."""
    for m in re.finditer(_DOTTED + r"\(", text):
        depth, i = 1, m.end()
        while i < len(text) and depth:
            depth += {"(": 1, ")": -1}.get(text[i], 0)
            i += 1
        if depth == 0:
            yield m.group(0)[:-1], text[m.end():i - 1]


def _dotted_name(node) -> str | None:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        base = _dotted_name(node.value)
        return f"{base}.{node.attr}" if base else None
    return None


def _named_parameters(func) -> dict:
    return {n: p for n, p in inspect.signature(func).parameters.items()
            if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)}


def _check_call(call: ast.Call, where: str, problems: list) -> None:
    name = _dotted_name(call.func)
    if not name or not name.startswith("pipeline."):
        return
    func = _resolved(name)
    if func is None:
        return
    params = _named_parameters(func)
    for kw in call.keywords:
        if kw.arg is None:
            continue
        if kw.arg not in params:
            problems.append(f"{where}: {name}() has no parameter {kw.arg}= (its parameters: {', '.join(params)})")
        elif kw.arg == "overrides" and isinstance(kw.value, ast.Dict):
            for key in kw.value.keys:
                if isinstance(key, ast.Constant) and isinstance(key.value, str) and key.value not in _parameters():
                    problems.append(f"{where}: overrides={{{key.value!r}: ...}}: not a parameter of the shipped "
                                    "parameter file")


def _check_signature(name: str, args: ast.arguments, where: str, problems: list) -> None:
    func = _resolved(name)
    if func is None:
        return
    params = inspect.signature(func).parameters
    given = [a.arg for a in (*args.posonlyargs, *args.args, *args.kwonlyargs)]
    if given != [n for n, p in params.items() if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]:
        problems.append(f"{where}: the signature of {name} is ({', '.join(params)}), not ({', '.join(given)})")
        return
    defaults = dict(zip([a.arg for a in args.args][::-1], args.defaults[::-1]))
    defaults.update({a.arg: d for a, d in zip(args.kwonlyargs, args.kw_defaults) if d is not None})
    for arg, node in defaults.items():
        try:
            value = ast.literal_eval(node)
        except ValueError:
            continue
        if params[arg].default != value:
            problems.append(f"{where}: {name}'s {arg} defaults to {params[arg].default!r}, not {value!r}")


def test_calls_and_signatures_match_the_functions(readme):
    problems, seen = [], 0
    for code in readme.code:
        for name, args in _calls_in(_python(code.text)):
            where = f"{code}"
            try:
                tree = ast.parse(f"_f({args})", mode="eval")
            except SyntaxError:
                try:
                    tree = ast.parse(f"def _f({args}): pass")
                except SyntaxError:
                    continue                     # neither a call nor a signature: not read
                seen += 1
                _check_signature(name, tree.body[0].args, where, problems)
                continue
            seen += 1
            _check_call(ast.Call(func=ast.parse(name, mode="eval").body, args=tree.body.args,
                                 keywords=tree.body.keywords), where, problems)
            for node in ast.walk(tree):
                if isinstance(node, ast.Call) and node is not tree.body:
                    _check_call(node, where, problems)
    assert seen >= 3 or readme.name != "README"          # (the history files hold no signatures)
    assert not problems, "\n".join(problems)


def test_keywords_belong_to_a_function_of_their_sentence(readme):
    """A ``name=`` span beside ``pipeline.*`` functions is a parameter of one of them (``window=``, ``force=True``)."""
    problems = []
    for sentence, line in readme.sentences():
        functions = {}
        for m in re.finditer(_DOTTED, sentence):
            obj = _resolved(m.group(0))
            if callable(obj) and not inspect.isclass(obj) and not inspect.ismodule(obj):
                functions[m.group(0)] = obj
        if not functions:
            continue
        for m in re.finditer(r"`([a-z_]\w*)=([^`]*)`", sentence):
            kw = m.group(1)
            if not any(kw in _named_parameters(f) for f in functions.values()):
                problems.append(f"{readme.name} line {line + sentence.count(chr(10), 0, m.start())}: `{kw}=` is a "
                                "parameter "
                                f"of none of {', '.join(functions)} in its sentence")
    assert not problems, "\n".join(problems)


# --------------------------------------------------------------------------------------------------
# the checks can fail

#: (text in the README, the same broken, what the failing check says)
BREAKAGES = [
    ("`drillproc analyse REC.h5 -o DIR [--params FILE]",
     "`drillproc analyse REC.h5 -o DIR [--nonexistent-option] [--params FILE]",
     (test_commands_and_their_options_exist, "'drillproc analyse' has no option --nonexistent-option")),
    ("| `drillproc demo` |", "| `drillproc demos` |",
     (test_commands_and_their_options_exist, "no command 'drillproc demos'")),
    ("`drillproc sweep --set delta=", "`drillproc sweep --set deltaa=",
     (test_set_names_are_parameters, "'deltaa' is not a")),
    ("`python benchmarks/bench_ingest.py --gzip", "`python benchmarks/bench_ingest.py --gzipped",
     (test_scripts_exist_and_take_the_options_shown, "benchmarks/bench_ingest.py has no option --gzipped")),
    ("`--no-pdf` skips", "`--no-pdfs` skips", (test_standalone_options_exist, "--no-pdfs is an option of no")),
    ("`scripts/make_sample.py`", "`scripts/make_samples.py`", (test_repository_paths_exist, "scripts/make_samples.py")),
    ("`bench_uff.py`", "`bench_ufff.py`", (test_bare_file_names_exist, "no file bench_ufff.py")),
    ("`search_contrast.py --free-air`", "`search_contrast.py --free-airs`",
     (test_scripts_exist_and_take_the_options_shown, "scripts/search_contrast.py has no option --free-airs")),
    ("`pipeline.load_params()`", "`pipeline.load_parameters()`",
     (test_api_names_resolve, "pipeline.load_parameters does not resolve")),
    ("`pipeline.campaign.collect(dirs)`", "`pipeline.campaign.collect(dirs, strict=True)`",
     (test_calls_and_signatures_match_the_functions, "pipeline.campaign.collect() has no parameter strict=")),
    ("compression=None, ambient=None, drop=None)`", "compression=None, ambient=None, drop=())`",
     (test_calls_and_signatures_match_the_functions, "pipeline.ingest.ingest's drop defaults to None, not ()")),
    ("`window=(start_s, stop_s)`", "`windows=(start_s, stop_s)`",
     (test_keywords_belong_to_a_function_of_their_sentence, "`windows=` is a parameter of none of")),
]


@pytest.mark.parametrize("original, broken, check", BREAKAGES, ids=[b[1].strip("`| ")[:40] for b in BREAKAGES])
def test_a_broken_readme_fails(tmp_path, original, broken, check):
    text = README.read_text(encoding="utf-8")
    assert original in text, original
    path = tmp_path / "README.md"
    path.write_text(text.replace(original, broken, 1), encoding="utf-8")
    test, said = check
    with pytest.raises(AssertionError, match=re.escape(said)):
        test(_readme(path))

"""Every error of the command line is one line (``pedspine: error: ...``, exit status 2), never a
traceback, and nothing is written or overwritten (issue 17 §2).

Folders the user cannot write are made honestly: the kernel itself refuses the write. The tests
run as root here, and root ignores permission bits (CAP_DAC_OVERRIDE); so as root the command
runs under ``setpriv`` with the capabilities that override permissions dropped from its bounding
set (it stays root and owns its files, but a mode-0555 folder is then read-only to it, exactly
as to a user). Run as a normal user, ``chmod`` alone is enough. A monkeypatched write would
test our own stand-in, not the operating system's error.
"""

from __future__ import annotations

import errno
import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import REPO

from pedspine import cli
from pedspine.cli import main

#: Capabilities that let root ignore permission bits; dropped to make root honest.
OVERRIDES = "-dac_override,-dac_read_search,-fowner"
HAVE_MESHCAT = importlib.util.find_spec("meshcat") is not None
MESHCAT_REASON = "meshcat is not installed: pip install 'pedspine[viewer]'"
HAVE_DASK = importlib.util.find_spec("distributed") is not None
DASK_REASON = "dask.distributed is not installed: pip install 'pedspine[sweep]'"
SPEC = 'sexes = ["male"]\nages_years = [10]\ntasks = ["standing_relaxed"]\n'
#: Seconds the unreachable-scheduler test waits for an answer (loopback, port 1: nobody).
SCHEDULER_TIMEOUT_S = 1


def one_error_line(err: str) -> str:
    """The single ``pedspine: error:`` line that ``err`` must be (no traceback)."""
    assert err.startswith("pedspine: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err, err
    return err.strip()


def snapshot(folder: Path) -> dict[str, bytes | None]:
    return {
        str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
        for p in sorted(folder.rglob("*"))
    }


def unprivileged_prefix(probe_dir: Path) -> list[str]:
    """The command prefix under which a mode-0555 folder is read-only (see module), checked
    by trying to write into ``probe_dir``; skips, saying why, when it cannot be had."""
    prefix = []
    if os.geteuid() == 0:
        if shutil.which("setpriv") is None:
            pytest.skip("running as root without setpriv (util-linux): cannot drop CAP_DAC_*")
        prefix = ["setpriv", f"--bounding-set={OVERRIDES}", "--"]
    probe = [*prefix, sys.executable, "-c", f"open({str(probe_dir / 'probe')!r}, 'w')"]
    tried = subprocess.run(probe, capture_output=True, text=True, timeout=60)
    if tried.returncode == 0:
        (probe_dir / "probe").unlink()
        pytest.skip("this system lets the test process write into a mode-0555 folder")
    assert "PermissionError" in tried.stderr, tried.stderr  # refused by the kernel, not else
    return prefix


@pytest.fixture
def locked(tmp_path):
    """(a folder nobody may write into, the command prefix that makes that true)."""
    folder = tmp_path / "locked"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        yield folder, unprivileged_prefix(folder)
    finally:
        folder.chmod(0o755)


def run_pedspine(prefix: list[str], *args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    return subprocess.run(
        [*prefix, sys.executable, "-m", "pedspine", *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
        env=env,
    )


# --- one place: main() -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("error", "words"),
    [
        (PermissionError(errno.EACCES, "Permission denied", "/data/out"),
         ["'/data/out': permission denied", "allowed to use"]),
        (IsADirectoryError(errno.EISDIR, "Is a directory", "/data/x.html"),
         ["'/data/x.html': is a directory", "a file, not a folder"]),
        (OSError(errno.ENOSPC, "No space left on device", "/data/big"),
         ["'/data/big': no space left on device", "free space"]),
        (ConnectionRefusedError("the peer went away"), ["the peer went away"]),
    ],
)  # fmt: skip
def test_an_operating_system_error_becomes_one_line(monkeypatch, capsys, error, words):
    def fails(args):
        raise error

    monkeypatch.setattr(cli, "_models", fails)  # the function `pedspine models` calls
    assert main(["models"]) == 2
    line = one_error_line(capsys.readouterr().err)
    for word in words:
        assert word in line, line


def test_anything_else_is_a_bug_and_stays_a_traceback(monkeypatch):
    def fails(args):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(cli, "_models", fails)
    with pytest.raises(ZeroDivisionError, match="a bug"):
        main(["models"])


# --- Ctrl-C: one line, exit status 130 -------------------------------------------------------

#: 128 + SIGINT, as a shell reports a command stopped by Ctrl-C
INTERRUPTED_STATUS = 130


def interrupted_line(err: str, command: str) -> str:
    """The single ``pedspine COMMAND: interrupted`` line that ``err`` must be (no traceback)."""
    assert err.startswith(f"pedspine {command}: interrupted") and err.count("\n") == 1, err
    assert "Traceback" not in err, err
    return err.strip()


def _interrupted_cases(tmp: Path) -> list[tuple]:
    """(argv, module and name of what the command calls while it works, words of the line)."""
    out = tmp / "record.csv"
    return [
        (["run", "ldc_backpack_8kg", "--sex", "female", "--age", "12.5", "--out", str(out)],
         ("pedspine.models", "load_model"), [f"nothing was written to {out}"]),
        (["stand", "--model", "male_10"], ("pedspine.statics.standing", "relaxed_standing"),
         ["nothing was written"]),
        (["validate", "--models", "male:10", "--out", str(tmp / "v"), "--no-progress"],
         ("pedspine.studies.validate", "validate"),
         [f"finished models are kept in {tmp / 'v' / 'records'}", "run the same command"]),
    ]  # fmt: skip


@pytest.mark.parametrize("case", range(3), ids=["run", "stand", "validate"])
def test_ctrl_c_is_one_line_saying_what_is_kept(monkeypatch, capsys, tmp_path, case):
    import importlib

    argv, (module, name), words = _interrupted_cases(tmp_path)[case]

    def ctrl_c(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(importlib.import_module(module), name, ctrl_c)
    try:
        status = main(argv)
    except KeyboardInterrupt:
        pytest.fail(f"Ctrl-C in pedspine {argv[0]} escaped main: a traceback")
    assert status == INTERRUPTED_STATUS
    line = interrupted_line(capsys.readouterr().err, argv[0])
    for word in words:
        assert word in line, line
    assert list(tmp_path.iterdir()) == [], "an interrupted command left files behind"


#: ``pedspine run`` with a real SIGINT, sent by the process to itself as the model starts to be
#: built (a fixed point inside main, whatever the machine's speed). SIGINT is first given back
#: Python's own handler, as at a terminal: a process started in the background by a
#: non-interactive shell (CI, say) inherits SIGINT ignored, and Python then installs none.
CTRL_C_IN_RUN = """
import os, signal, sys

signal.signal(signal.SIGINT, signal.default_int_handler)
import pedspine.models
from pedspine.cli import main

build = pedspine.models.load_model


def load_model(*args, **kwargs):
    os.kill(os.getpid(), signal.SIGINT)
    return build(*args, **kwargs)


pedspine.models.load_model = load_model
sys.exit(main(sys.argv[1:]))
"""


def test_a_real_sigint_stops_run_with_one_line(tmp_path):
    out = tmp_path / "record.csv"
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    args = ["run", "ldc_backpack_8kg", "--sex", "female", "--age", "12.5", "--out", str(out)]
    done = subprocess.run([sys.executable, "-c", CTRL_C_IN_RUN, *args], env=env, text=True,
                          capture_output=True, timeout=300, check=False)  # fmt: skip
    assert done.returncode == INTERRUPTED_STATUS, done.stderr
    line = interrupted_line(done.stderr, "run")
    assert f"nothing was written to {out}" in line, line
    assert list(tmp_path.iterdir()) == []


# --- folders the user cannot write -----------------------------------------------------------


def _unwritable_cases(tmp: Path, locked: Path) -> dict[str, list[str]]:
    spec = tmp / "spec.toml"
    spec.write_text(SPEC, encoding="utf-8")
    return {
        "validate": ["validate", "--models", "male:10", "--out", str(locked / "v"),
                     "--no-progress"],
        "sweep": ["sweep", str(spec), "--out", str(locked / "s"), "--executor", "inprocess",
                  "--no-progress"],
        "view": ["view", "--model", "gait2354_simbody", "--html", str(locked / "page.html")],
        "run": ["run", "standing_relaxed", "--sex", "male", "--age", "10", "--out",
                str(locked / "r.csv")],
    }  # fmt: skip


@pytest.mark.parametrize(
    "command",
    # one place in the CLI turns the error into the line: "run" in -m "not slow", all in the
    # full suite (each is a subprocess importing pedspine's statics, seconds each)
    [*(pytest.param(c, marks=pytest.mark.slow) for c in ("validate", "sweep", "view")), "run"],
)
def test_a_folder_the_user_cannot_write_is_one_line(locked, tmp_path, command):
    folder, prefix = locked
    if command == "view" and not HAVE_MESHCAT:
        pytest.skip(reason=MESHCAT_REASON)
    args = _unwritable_cases(tmp_path, folder)[command]
    run = run_pedspine(prefix, *args, cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    line = one_error_line(run.stderr)
    assert str(folder) in line, line
    assert "permission denied" in line or "not writable" in line, line
    assert list(folder.iterdir()) == [], "something was written into the locked folder"


# --- view --html -----------------------------------------------------------------------------


@pytest.mark.skipif(not HAVE_MESHCAT, reason=MESHCAT_REASON)
def test_view_html_into_a_folder_is_one_line(tmp_path, capsys):
    assert main(["view", "--model", "gait2354_simbody", "--html", str(tmp_path)]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert f"argument --html: page file {str(tmp_path)!r} is a folder" in line, line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(not HAVE_MESHCAT, reason=MESHCAT_REASON)
@pytest.mark.parametrize(
    "text",
    [
        "my notes\n",
        "<!DOCTYPE html>\n<html><head><meta charset='utf-8'>\n<title>my own page</title>\n",
        "",
    ],
)
def test_view_html_never_overwrites_a_file_pedspine_did_not_write(tmp_path, capsys, text):
    mine = tmp_path / "existing.txt"
    mine.write_text(text, encoding="utf-8")
    before = snapshot(tmp_path)
    assert main(["view", "--model", "gait2354_simbody", "--html", str(mine)]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "was not written by pedspine" in line and str(mine) in line, line
    assert snapshot(tmp_path) == before


@pytest.mark.skipif(not HAVE_MESHCAT, reason=MESHCAT_REASON)
def test_view_html_replaces_a_page_pedspine_wrote(tmp_path, capsys):
    page = tmp_path / "view.html"
    args = ["view", "--model", "gait2354_simbody", "--html", str(page)]
    assert main(args) == 0, capsys.readouterr().err
    first = page.read_text(encoding="utf-8")
    assert "<meta name='generator' content='pedspine" in first
    assert main([*args, "--pose", "knee_angle_r=-40"]) == 0, capsys.readouterr().err
    assert page.read_text(encoding="utf-8") != first  # replaced (another pose)
    # a page of a version before the generator tag: its first three lines, as they were
    page.write_text(
        "<!DOCTYPE html>\n<html><head><meta charset='utf-8'>\n<title>pedspine: old</title>\n"
    )
    assert main(args) == 0, capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["view.html"]  # no temporary left


# --- validate: a corrupted records file ------------------------------------------------------


@pytest.fixture(scope="module")
def validate_folder(tmp_path_factory) -> Path:
    """A validate folder holding male_10's chunk, written by validate itself (one task)."""
    from pedspine.studies.validate import Job, validate

    out = tmp_path_factory.mktemp("validate") / "v"
    job = Job("male", 10, ("standing_relaxed",))
    validate([], out, jobs=[job], workers=1, progress=False, report=False)
    assert (out / "records" / "male_10.csv").is_file()
    return out


@pytest.mark.parametrize(
    "corrupt",
    [
        b"model,task\nmale_10,a,b,c,d\n",  # pandas ParserError: too many fields
        b"",  # EmptyDataError
        b"\xff\xfe\x00garbage\x00\xff\n",  # not UTF-8
        b"model,task,value\nmale_10,standing_relaxed,1\n",  # parses, not a chunk
    ],
    ids=["parser-error", "empty", "not-utf8", "other-columns"],
)
def test_a_corrupted_records_file_is_named_with_how_to_recompute(
    validate_folder, tmp_path, capsys, corrupt
):
    out = tmp_path / "v"
    shutil.copytree(validate_folder, out)
    chunk = out / "records" / "male_10.csv"
    chunk.write_bytes(corrupt)
    before = snapshot(out)
    assert main(["validate", "--models", "male:10", "--out", str(out), "--no-progress"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert str(chunk) in line and "delete it" in line and "recompute male_10" in line, line
    assert snapshot(out) == before


# --- sweep: a scheduler that does not answer -------------------------------------------------


@pytest.mark.skipif(not HAVE_DASK, reason=DASK_REASON)
@pytest.mark.parametrize(
    ("address", "words"),
    [
        # each case costs seconds (a subprocess importing dask): both in the full suite
        pytest.param(
            "tcp://127.0.0.1:1",
            f"did not answer within {SCHEDULER_TIMEOUT_S} s",
            marks=pytest.mark.slow,
        ),
        pytest.param("127.0.0.1", "is not a scheduler address", marks=pytest.mark.slow),
    ],
)
def test_an_unreachable_scheduler_is_one_line_naming_it(tmp_path, address, words):
    """In a subprocess: a failed dask Client would print its own traceback when collected."""
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC, encoding="utf-8")
    out = tmp_path / "out"
    timeout = ["--scheduler-timeout", str(SCHEDULER_TIMEOUT_S)]
    args = ["sweep", str(spec), "--out", str(out), "--scheduler", address, *timeout]
    run = run_pedspine([], *args, "--no-progress", cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    line = one_error_line(run.stderr)
    assert f"Dask scheduler {address!r}" in line and words in line, line
    assert not out.exists()


def test_a_scheduler_timeout_must_be_positive(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC, encoding="utf-8")
    args = ["sweep", str(spec), "--out", str(tmp_path / "o"), "--scheduler", "tcp://127.0.0.1:1"]
    if not HAVE_DASK:
        pytest.skip(reason=DASK_REASON)
    assert main([*args, "--scheduler-timeout", "0"]) == 2
    assert "> 0" in one_error_line(capsys.readouterr().err)
    assert not (tmp_path / "o").exists()

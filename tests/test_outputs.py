"""Owned outputs (exuflap.outputs): a command replaces only its declared names, stages them
beside the target first, publishes them with the completeness marker last, and never touches
anything else in the folder; unusable paths are one-line user errors, a full disk mid-write is
an OutputError, and nothing half-written is left (issue 10, "never lose a user's file").

Faults that root cannot provoke (a read-only folder, a full disk) are injected by replacing the
os function that meets them; /proc and files-as-folders are real.
"""
import errno
import json
import os
import socket
import threading
from pathlib import Path

import pytest

from exuflap import outputs as O
from exuflap.errors import OutputError, UserError
from exuflap.oserrors import describe
from support import make_tree


def tree(root: Path) -> dict:
    """Every entry under root with its content (files) or None (folders)."""
    out = {}
    for p in sorted(root.rglob("*")):
        out[str(p.relative_to(root))] = p.read_bytes() if p.is_file() else None
    return out


def write_set(folder, outputs, contents: dict, **kw):
    with O.replacing(folder, outputs, **kw) as st:
        for name, text in contents.items():
            st.path(name).write_text(text)
    return Path(folder)


RUN_NEW = {"timeseries.csv": "t\n1\n", "summary.json": "{}\n", "cycle.png": "png"}

# id, files before {relative path: text or None for a folder}, out (relative), set, new contents,
# expected tree after (relative paths -> text or None)
REPLACE_CASES = [
    ("new folder, parents created", {}, "a/b/run", O.RUN, RUN_NEW,
     {"a": None, "a/b": None, "a/b/run": None, "a/b/run/timeseries.csv": "t\n1\n", "a/b/run/summary.json": "{}\n",
      "a/b/run/cycle.png": "png"}),
    ("unrelated files in the folder stay", {"mine/notes.txt": "keep", "mine/sub/data.bin": "x"}, "mine", O.RUN,
     RUN_NEW, {"mine": None, "mine/notes.txt": "keep", "mine/sub": None, "mine/sub/data.bin": "x",
               "mine/timeseries.csv": "t\n1\n", "mine/summary.json": "{}\n", "mine/cycle.png": "png"}),
    ("stale names of the set go, others stay",
     {"r/timeseries.csv": "old", "r/summary.json": "old", "r/loadcell.png": "old", "r/loadcell.png.bak": "user"},
     "r", O.RUN, {"timeseries.csv": "new", "summary.json": "new"},
     {"r": None, "r/timeseries.csv": "new", "r/summary.json": "new", "r/loadcell.png.bak": "user"}),
    ("the current folder itself ('.')", {"keep.txt": "k", "timeseries.csv": "old"}, ".", O.RUN,
     {"timeseries.csv": "new", "summary.json": "s"},
     {"keep.txt": "k", "timeseries.csv": "new", "summary.json": "s"}),
    ("plot redraws only the PNGs", {"r/timeseries.csv": "t", "r/summary.json": "s", "r/cycle.png": "old",
                                    "r/loadcell.png": "old"}, "r", O.RUN_PLOTS, {"cycle.png": "new"},
     {"r": None, "r/timeseries.csv": "t", "r/summary.json": "s", "r/cycle.png": "new"}),
    ("sweep files; case folders and user files untouched",
     {"s/sweep.csv": "old", "s/sweep.png": "old", "s/0123456789ab/summary.json": "{}", "s/README": "u"},
     "s", O.SWEEP, {"sweep.csv": "new"},
     {"s": None, "s/sweep.csv": "new", "s/0123456789ab": None, "s/0123456789ab/summary.json": "{}", "s/README": "u"}),
    ("compare with its own json name", {"r/compare.json": "old", "r/compare.png": "old", "r/x.json": "u"}, "r",
     O.compare_outputs("mine.json"), {"mine.json": "j", "mine.png": "p"},
     {"r": None, "r/compare.json": "old", "r/compare.png": "old", "r/x.json": "u", "r/mine.json": "j",
      "r/mine.png": "p"}),
]



@pytest.mark.parametrize("name,before,out,outs,new,after", REPLACE_CASES, ids=[c[0] for c in REPLACE_CASES])
def test_replace_only_the_declared_names(name, before, out, outs, new, after, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    make_tree(tmp_path, before)
    write_set(out, outs, new)
    got = {k: (v.decode() if v is not None else None) for k, v in tree(tmp_path).items()}
    assert got == after          # no staging folder left, nothing else touched


# id, files before, out, set, what the one message line must say
REFUSED_CASES = [
    ("--out is a file", {"f.txt": "user"}, "f.txt", O.RUN, ["f.txt", "is a file, not a folder"]),
    ("--out under a file", {"f.txt": "user"}, "f.txt/run", O.RUN, ["f.txt/run", "f.txt is a file"]),
    ("a folder where a file is wanted", {"r/summary.json/x": "user"}, "r", O.RUN,
     ["r/summary.json", "is a folder where exuflap writes its file 'summary.json'"]),
    ("a folder where a plot is wanted", {"r/cycle.png/keep": "u"}, "r", O.RUN_PLOTS, ["cycle.png", "is a folder"]),
    ("under /proc", {}, "/proc/exuflap-test/run", O.RUN, ["/proc/exuflap-test", "cannot create folder"]),
]


@pytest.mark.parametrize("name,before,out,outs,expect", REFUSED_CASES, ids=[c[0] for c in REFUSED_CASES])
def test_unusable_output_paths_are_user_errors_and_touch_nothing(name, before, out, outs, expect, tmp_path,
                                                                 monkeypatch):
    monkeypatch.chdir(tmp_path)
    make_tree(tmp_path, before)
    snapshot = tree(tmp_path)
    ran = []
    with pytest.raises(UserError) as ei:
        with O.replacing(out, outs) as st:
            ran.append(st)
    msg = str(ei.value)
    assert "\n" not in msg
    for s in expect:
        assert s in msg, msg
    assert not ran                      # refused before the command's work starts
    assert tree(tmp_path) == snapshot   # the user's file is still a file, nothing hidden beside it


def _fail_for(monkeypatch, func_name, under: Path, err, strerror):
    """os.<func_name> raises OSError(err) for paths under ``under`` (what a read-only or full
    file system does), and works normally elsewhere."""
    real = getattr(os, func_name)

    def fake(path, *a, **k):
        if str(Path(path)).startswith(str(under)):
            raise OSError(err, strerror, str(path))
        return real(path, *a, **k)

    monkeypatch.setattr(os, func_name, fake)


@pytest.mark.parametrize("err,strerror", [(errno.EROFS, "Read-only file system"), (errno.EACCES, "Permission denied")])
def test_read_only_or_forbidden_folder_is_a_user_error(err, strerror, tmp_path, monkeypatch):
    ro = tmp_path / "ro"
    ro.mkdir()
    (ro / "timeseries.csv").write_text("old")
    _fail_for(monkeypatch, "mkdir", ro, err, strerror)
    with pytest.raises(UserError) as ei:
        with O.replacing(ro, O.RUN):
            pytest.fail("must not start")
    assert f"{ro}: cannot write into the folder: {strerror}" in str(ei.value)
    assert (ro / "timeseries.csv").read_text() == "old" and sorted(os.listdir(ro)) == ["timeseries.csv"]
    # a new folder inside a read-only place: the folder named is the one that could not be made
    with pytest.raises(UserError, match=f"{ro}/new: cannot create folder: {strerror}"):
        O.prepare(ro / "new", O.RUN)


FULL = (errno.ENOSPC, "No space left on device")


@pytest.mark.parametrize("where", ["writing a file", "write without a path", "publishing"])
def test_full_disk_mid_write_is_an_output_error_and_keeps_the_old_set(where, tmp_path, monkeypatch):
    out = write_set(tmp_path / "r", O.RUN, {"timeseries.csv": "old", "summary.json": "old", "cycle.png": "old"})
    before = tree(tmp_path)
    if where == "publishing":
        real = os.replace

        def replace(src, dst):
            if str(dst).endswith("cycle.png"):
                raise OSError(*FULL, str(dst))
            return real(src, dst)

        monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(OutputError) as ei:
        with O.replacing(out, O.RUN) as st:
            st.path("timeseries.csv").write_text("new")
            if where == "writing a file":
                raise OSError(*FULL, str(st.path("cycle.png")))
            if where == "write without a path":
                st.path("cycle.png")
                raise OSError(*FULL)
            st.path("cycle.png").write_text("new")
            st.path("summary.json").write_text("new")
    msg = str(ei.value)
    assert msg == f"{out / 'cycle.png'}: cannot write: No space left on device"  # the final name
    assert ei.value.errno == errno.ENOSPC
    # also when the failure came in the middle of the renames: the steps done are undone
    assert tree(tmp_path) == before


def test_an_interrupt_while_staging_leaves_the_old_set_and_removes_created_folders(tmp_path):
    out = write_set(tmp_path / "old", O.RUN, {"timeseries.csv": "old", "summary.json": "old"})
    before = tree(tmp_path)
    for folder in (out, tmp_path / "new" / "deeper"):
        with pytest.raises(KeyboardInterrupt):
            with O.replacing(folder, O.RUN) as st:
                st.path("timeseries.csv").write_text("half")
                raise KeyboardInterrupt
    assert tree(tmp_path) == before          # 'new' and 'new/deeper' were ours and empty: gone


def test_modes_follow_the_umask(tmp_path):
    old = os.umask(0o027)
    try:
        out = write_set(tmp_path / "a" / "r", O.RUN, {"timeseries.csv": "t", "summary.json": "s"})
    finally:
        os.umask(old)
    assert (out.stat().st_mode & 0o777) == 0o750 and ((tmp_path / "a").stat().st_mode & 0o777) == 0o750
    assert ((out / "summary.json").stat().st_mode & 0o777) == 0o640


def test_undeclared_names_are_refused(tmp_path):
    with pytest.raises(ValueError, match="not an output of 'run'"):
        with O.replacing(tmp_path, O.RUN) as st:
            st.path("notes.txt")
    with pytest.raises(RuntimeError, match="undeclared outputs"):
        with O.replacing(tmp_path, O.RUN) as st:
            (st.dir / "extra.txt").write_text("x")
    assert os.listdir(tmp_path) == []
    with pytest.raises(ValueError, match="plain file name"):
        O.OutputSet("x", files=("../evil",))


def test_staging_of_dead_processes_is_removed_and_live_ones_kept(tmp_path):
    host = socket.gethostname()
    dead_pid = 2 ** 22 + 12345          # above the default pid_max: no such process
    dead = tmp_path / f"{O.STAGING_PREFIX}{dead_pid}@{host}-0123abcd"
    live = tmp_path / f"{O.STAGING_PREFIX}{os.getppid()}@{host}-0123abcd"
    other_host = tmp_path / f"{O.STAGING_PREFIX}{dead_pid}@not-{host}-0123abcd"
    user = tmp_path / ".exuflap-staging-notes"
    for p in (dead, live, other_host, user):
        p.mkdir()
        (p / "timeseries.csv").write_text("x")
    write_set(tmp_path, O.RUN, {"timeseries.csv": "t", "summary.json": "s"})
    assert not dead.exists() and live.exists() and other_host.exists() and user.exists()


def test_discard_live_removes_what_a_dying_worker_was_writing(tmp_path):
    t = O.prepare(tmp_path / "case", O.RUN)
    st = t.stage()
    st.path("timeseries.csv").write_text("half")
    O.discard_live()
    assert not (tmp_path / "case").exists()


def test_completeness_and_a_reader_never_sees_a_mix(tmp_path):
    """A reader of a run folder reads summary.json and timeseries.csv; a publish between the two
    reads makes it read again, so the pair it returns always belongs together."""
    out = write_set(tmp_path / "r", O.RUN, {"timeseries.csv": "1", "summary.json": "1"})
    assert O.is_complete(out, O.RUN)
    calls = []

    def read():
        s = (out / "summary.json").read_text()
        if not calls:              # a rerun publishes while this reader is between its two reads
            write_set(out, O.RUN, {"timeseries.csv": "2", "summary.json": "2"})
        calls.append(1)
        return s, (out / "timeseries.csv").read_text()

    assert O.read_complete(out, O.RUN, read) == ("2", "2") and len(calls) == 2
    (out / "summary.json").unlink()
    with pytest.raises(O.Incomplete, match="summary.json missing"):
        O.read_complete(out, O.RUN, read)


def test_concurrent_readers_during_many_publishes_see_whole_sets(tmp_path):
    out = write_set(tmp_path / "r", O.RUN, {"timeseries.csv": "0", "summary.json": "0"})
    stop, seen, bad = threading.Event(), [], []

    def reader():
        while not stop.is_set():
            try:
                pair = O.read_complete(out, O.RUN, lambda: ((out / "summary.json").read_text(),
                                                            (out / "timeseries.csv").read_text()))
            except (O.Incomplete, FileNotFoundError):
                continue
            (seen if pair[0] == pair[1] else bad).append(pair)

    th = threading.Thread(target=reader)
    th.start()
    for i in range(1, 200):
        write_set(out, O.RUN, {"timeseries.csv": str(i), "summary.json": str(i)})
    stop.set()
    th.join()
    assert not bad and seen


def test_describe_names_the_path_and_the_reason(tmp_path):
    f = tmp_path / "f.txt"
    f.write_text("x")
    try:
        os.mkdir(f / "sub")
    except OSError as exc:
        assert describe(exc, action="create folder") == \
            f"{f / 'sub'}: cannot create folder: Not a directory ({f} is a file, not a folder)"
    assert describe(OSError(errno.ENOSPC, "No space left on device"), "out/x.csv") == \
        "out/x.csv: cannot write: No space left on device"
    json.dumps(str(OutputError("m")))

"""Output folders: claimed before the work, replaced atomically, only when they are ours.

The rules are stated in docs/reliability.md ("Output folders"); every rule has a test here,
the command-line cases are rows of docs/bad-input.md as well.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from intervalsysid import outputs
from intervalsysid.errors import InputError
from intervalsysid.outputs import (
    MANIFEST,
    atomic_output_dir,
    check_output_dir,
    claim_output_dir,
    dumps_json,
    safe_stem,
    write_json,
)


def _result(target: Path, text: str = "old") -> None:
    """An earlier result of this tool in ``target``."""
    with atomic_output_dir(target, force=True) as tmp:
        (tmp / "result.json").write_text(text)


def _siblings(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir())


# ------------------------------------------------------------------ the basic contract
def test_success_moves_the_folder_into_place_with_its_manifest(tmp_path):
    target = tmp_path / "out"
    with atomic_output_dir(target, command="test") as tmp:
        assert tmp != target and tmp.parent == tmp_path
        (tmp / "a.txt").write_text("new")
    assert (target / "a.txt").read_text() == "new"
    manifest = json.loads((target / MANIFEST).read_text())
    assert manifest["files"] == ["a.txt"] and manifest["command"] == "test"
    assert _siblings(tmp_path) == ["out"]  # no lock, no temporary folder left


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt()])
def test_failure_or_interrupt_keeps_the_previous_result(tmp_path, exc):
    target = tmp_path / "out"
    _result(target)
    with pytest.raises(type(exc)), atomic_output_dir(target, force=True) as tmp:
        (tmp / "result.json").write_text("half")
        raise exc
    assert (target / "result.json").read_text() == "old"
    assert _siblings(tmp_path) == ["out"]


def test_force_replaces_an_earlier_result(tmp_path):
    target = tmp_path / "out"
    _result(target)
    with pytest.raises(InputError, match="already holds a result.*--force"):
        check_output_dir(target, force=False)
    with atomic_output_dir(target, force=True) as tmp:
        (tmp / "new.txt").write_text("new")
    assert _siblings(target) == [MANIFEST, "new.txt"]


def test_a_result_of_version_0_1_counts_as_ours(tmp_path):
    target = tmp_path / "old"
    target.mkdir()
    (target / "result.json").write_text('{\n  "schema": "intervalsysid.result/1"\n}')
    (target / "envelope_x.png").write_bytes(b"png")
    with pytest.raises(InputError, match="already holds a result"):
        check_output_dir(target, force=False)
    assert check_output_dir(target, force=True) == target
    # ... but not with a file 0.1 never wrote, nor without its record
    (target / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match=r"did not write \(notes.txt\)"):
        check_output_dir(target, force=True)


def test_a_folder_with_other_files_is_never_replaced(tmp_path):
    (tmp_path / "mine").mkdir()
    for name in ("experiment.csv", "notes.txt"):
        (tmp_path / "mine" / name).write_text("mine")
    for force in (False, True):
        with pytest.raises(InputError, match=r"did not write \(experiment.csv, notes.txt\)"):
            check_output_dir(tmp_path / "mine", force=force)
    # an earlier result to which the user added a file
    target = tmp_path / "out"
    _result(target)
    (target / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match=r"notes.txt"):
        check_output_dir(target, force=True)
    assert (target / "notes.txt").read_text() == "mine"


def test_a_folder_holding_an_input_is_refused(tmp_path):
    data = tmp_path / "mydata"
    data.mkdir()
    csv = data / "experiment.csv"
    csv.write_text("t,u,y")
    with pytest.raises(InputError, match="holds the input"):
        check_output_dir(data, force=True, inputs=[csv])
    with pytest.raises(InputError, match="holds the input"):
        check_output_dir(tmp_path, force=True, inputs=[csv])  # an ancestor too


def test_many_names_are_listed_briefly(tmp_path):
    for k in range(8):
        (tmp_path / f"f{k}").write_text("x")
    with pytest.raises(InputError, match="f4 and 3 more"):
        check_output_dir(tmp_path, force=False)


def test_files_links_and_the_current_folder(tmp_path, monkeypatch):
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match="is a file"):
        check_output_dir(tmp_path / "file", force=True)
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    with pytest.raises(InputError, match="symbolic link to .*which does not exist"):
        check_output_dir(tmp_path / "dangling", force=False)
    assert not (tmp_path / "nowhere").exists()
    # a link to a folder is followed: the results go where it points, the link stays
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "real")
    for _ in range(2):
        with atomic_output_dir(tmp_path / "link", force=True) as tmp:
            (tmp / "r.txt").write_text("x")
    assert (tmp_path / "link").is_symlink() and (tmp_path / "real" / "r.txt").exists()
    assert _siblings(tmp_path) == ["dangling", "file", "link", "real"]
    monkeypatch.chdir(tmp_path / "real")
    for out in (".", "..", "/", str(tmp_path)):
        with pytest.raises(InputError, match="the current folder or one that holds it"):
            check_output_dir(out, force=True)


def test_parents_are_created_and_removed_again_on_failure(tmp_path):
    target = tmp_path / "a" / "b" / "out"
    with pytest.raises(RuntimeError), atomic_output_dir(target) as tmp:
        (tmp / "x").write_text("x")
        raise RuntimeError("boom")
    assert _siblings(tmp_path) == []
    with atomic_output_dir(target) as tmp:
        (tmp / "x").write_text("x")
    assert (target / "x").exists()


# ------------------------------------------------------------------ claims and locks
def test_a_claimed_folder_is_refused_at_once_and_free_again_after(tmp_path):
    target = tmp_path / "out"
    with claim_output_dir(target):
        lock = tmp_path / ".out.intervalsysid-lock"
        assert lock.read_text().strip() == str(os.getpid())
        with pytest.raises(InputError, match=rf"being written by another .*process {os.getpid()}"):
            claim_output_dir(target).__enter__()
        # the same folder through a symbolic link is the same claim
        (tmp_path / "link").symlink_to(target.parent)
        with pytest.raises(InputError, match="being written by another"):
            claim_output_dir(tmp_path / "link" / "out").__enter__()
    assert not lock.exists()
    with claim_output_dir(target):
        pass


def test_a_lock_left_by_a_killed_run_is_taken_over(tmp_path):
    (tmp_path / ".out.intervalsysid-lock").write_text("999999\n")  # no flock held
    with atomic_output_dir(tmp_path / "out") as tmp:
        (tmp / "x").write_text("x")
    assert _siblings(tmp_path) == ["out"]


def test_a_file_in_the_way_of_the_lock_is_not_overwritten(tmp_path):
    (tmp_path / ".out.intervalsysid-lock").write_text("my notes\n")
    with pytest.raises(InputError, match="not written by intervalsysid"):
        claim_output_dir(tmp_path / "out").__enter__()
    assert (tmp_path / ".out.intervalsysid-lock").read_text() == "my notes\n"


def test_a_link_in_place_of_the_lock_is_not_followed(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("")  # empty: would look like a lock file to take over
    (tmp_path / ".out.intervalsysid-lock").symlink_to(victim)
    with pytest.raises(InputError, match="cannot write to"):
        claim_output_dir(tmp_path / "out").__enter__()
    assert victim.read_text() == "" and (tmp_path / ".out.intervalsysid-lock").is_symlink()


def test_writing_needs_a_claim(tmp_path):
    folder = outputs.OutputFolder(tmp_path / "out")
    with pytest.raises(RuntimeError, match="claim"), folder.writing():
        pass


def test_partial_folders_of_killed_runs_are_removed_and_only_those(tmp_path):
    target = tmp_path / "out"
    _result(target)
    # what a run killed outright leaves: its temporary folder, marked as partial
    stale = tmp_path / ".out.partial-dead1"
    stale.mkdir()
    outputs._write_manifest(stale, {"state": "partial", "target": "out"})
    from intervalsysid.schemas import validate

    validate("manifest", json.loads((stale / outputs.MANIFEST).read_text()))
    (stale / "result.json").write_text("half")
    empty = tmp_path / ".out.partial-dead2"  # killed right after mkdtemp
    empty.mkdir()
    old = tmp_path / ".out.old-dead3"  # the replaced result, killed before its removal
    shutil.copytree(target, old)
    # not ours: a user's folder of that name, and the partial of a target "out.partial-x"
    user = tmp_path / ".out.partial-mine"
    user.mkdir()
    (user / "notes.txt").write_text("mine")
    other = tmp_path / ".out.partial-x.partial-live"
    other.mkdir()
    outputs._write_manifest(other, {"state": "partial", "target": "out.partial-x"})
    with atomic_output_dir(target, force=True) as tmp:
        (tmp / "result.json").write_text("new")
    assert _siblings(tmp_path) == [".out.partial-mine", ".out.partial-x.partial-live", "out"]
    assert (user / "notes.txt").read_text() == "mine"


def test_the_swap_is_one_exchange(tmp_path, monkeypatch):
    """Killed right after the swap: the new result is in place, the old one is cleaned later."""
    target = tmp_path / "out"
    _result(target)
    seen = []

    def killed(folder, names):
        # Right after the swap: the target holds the new result, the old one is aside.
        seen.append(((target / "result.json").read_text(), (folder / "result.json").read_text()))
        raise KeyboardInterrupt

    monkeypatch.setattr(outputs, "_remove_entries", killed)
    with pytest.raises(KeyboardInterrupt), atomic_output_dir(target, force=True) as tmp:
        (tmp / "result.json").write_text("new")
    assert seen == [("new", "old")]
    assert (target / "result.json").read_text() == "new"
    monkeypatch.undo()
    with atomic_output_dir(target, force=True) as tmp:
        (tmp / "result.json").write_text("newer")
    assert _siblings(tmp_path) == ["out"]


def test_exchange_swaps_two_folders(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    (tmp_path / "a" / "x").write_text("a")
    (tmp_path / "b" / "x").write_text("b")
    if not outputs._exchange(tmp_path / "a", tmp_path / "b"):
        pytest.skip("this platform has no atomic exchange (the two-step rename is tested)")
    assert (tmp_path / "a" / "x").read_text() == "b"
    assert (tmp_path / "b" / "x").read_text() == "a"


def test_without_an_exchange_the_two_step_rename_is_used(tmp_path, monkeypatch):
    monkeypatch.setattr(outputs, "_exchange", lambda a, b: False)
    target = tmp_path / "out"
    _result(target)
    with atomic_output_dir(target, force=True) as tmp:
        (tmp / "result.json").write_text("new")
    assert (target / "result.json").read_text() == "new"
    assert _siblings(tmp_path) == ["out"]


def test_a_file_added_during_the_run_stops_the_replacement(tmp_path):
    target = tmp_path / "out"
    _result(target)
    with pytest.raises(InputError, match="changed during the run"):
        with atomic_output_dir(target, force=True) as tmp:
            (tmp / "result.json").write_text("new")
            (target / "notes.txt").write_text("written meanwhile")
    assert (target / "notes.txt").exists() and (target / "result.json").read_text() == "old"
    assert _siblings(tmp_path) == ["out"]


@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EROFS, errno.EDQUOT])
def test_a_full_or_read_only_disk_is_a_one_line_error(tmp_path, code):
    target = tmp_path / "out"
    _result(target)
    with pytest.raises(InputError) as info, atomic_output_dir(target, force=True) as tmp:
        (tmp / "a").write_text("x")
        raise OSError(code, os.strerror(code))
    assert os.strerror(code) in str(info.value) and "nothing was replaced" in str(info.value)
    assert (target / "result.json").read_text() == "old"
    assert _siblings(tmp_path) == ["out"]


# ------------------------------------------------------------------ names from files
def test_safe_stems_stay_in_their_folder():
    for name in ("../../escaped", "/some/dir/victim.x", "a/b", "..", ".hidden", "-rf", "a\x00b"):
        stem = safe_stem(name)
        assert "/" not in stem and ".." not in stem and "\x00" not in stem
        assert not stem.startswith((".", "-")) and 0 < len(stem) <= 64
    assert safe_stem("x" * 300) == "x" * 64
    assert safe_stem("CON") == "_CON"
    taken: list[str] = []
    for name in ("a/b", "a_b", "a:b"):
        taken.append(safe_stem(name, taken))
    assert taken == ["a_b", "a_b-2", "a_b-3"]


def test_json_text_is_valid_and_keeps_number_lists_on_one_line(tmp_path):
    rec = {"a": [1.0, 2.5e-8], "m": [[1, 2], [3, 4]], "s": {"x": None, "y": "z"}, "e": [], "o": {}}
    write_json(tmp_path / "r.json", rec)
    text = (tmp_path / "r.json").read_text()
    assert json.loads(text) == rec
    assert '"a": [1.0, 2.5e-08]' in text and "[1, 2]" in text
    with pytest.raises(ValueError):
        dumps_json({"bad": float("nan")})


# ------------------------------------------------------------------ whole runs, as processes
def _cli(*args: object, **kw) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "intervalsysid", *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def _wait_for(pred, proc: subprocess.Popen, what: str, timeout: float = 60) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return
        if proc.poll() is not None:
            break
        time.sleep(0.01)
    _, err = proc.communicate(timeout=60)
    pytest.fail(f"{what} did not happen (exit {proc.returncode}): {err}")


def _children(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")  # a zombie has exited


def _writing(tmp_path: Path, name: str):
    return lambda: any(p.name.startswith(f".{name}.partial-") for p in tmp_path.iterdir())


def _drawing(tmp_path: Path, name: str):
    """True once a figure (PNG or SVG) is in a temporary folder of ``name``.

    By then the figure pool is up and drawing.  A signal while the pool is still starting
    its workers (inside ``ProcessPoolExecutor.submit``) can leave them waiting for work
    and the command hanging at exit after its error line: a separate problem, which this
    test does not look for.
    """

    def figure_in_a_partial_folder() -> bool:
        for p in tmp_path.iterdir():
            if p.name.startswith(f".{name}.partial-"):
                try:
                    if any(f.suffix in (".png", ".svg") for f in p.iterdir()):
                        return True
                except OSError:  # swapped in or removed meanwhile
                    continue
        return False

    return figure_in_a_partial_folder


@pytest.mark.parametrize(
    ("sig", "code", "message"),
    [
        (signal.SIGINT, 130, "error: interrupted; no output was written"),
        (signal.SIGTERM, 143, "error: stopped by SIGTERM; no output was written"),
        (signal.SIGHUP, 129, "error: stopped by SIGHUP; no output was written"),
    ],
    ids=["SIGINT", "SIGTERM", "SIGHUP"],
)
def test_a_signal_during_a_run_leaves_the_previous_result(tmp_path, sig, code, message):
    out = tmp_path / "run"
    _result(out, '{"previous": true}')
    # With the bootstrap the run draws ten figures (six without) in two workers: seconds of
    # writing, so that a signal sent when the first figure is done lands mid-run even on an
    # idle machine (a fixed delay after the folder appeared once came after the end).
    proc = _cli(
        "demo", "minimast", "--bootstrap", "20", "--jobs", "2", "--out", out, "--force", "-q"
    )
    # Interrupt while the figure workers draw into the temporary folder: wait for that
    # state, not for a time, then signal at once.  Waiting for a figure file, not merely
    # for the workers, keeps the signal out of the pool's start-up (see _drawing).
    _wait_for(_drawing(tmp_path, "run"), proc, "the first figure", timeout=300)
    os.kill(proc.pid, sig)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == code, err
    assert err.strip().splitlines()[-1] == message
    assert "Traceback" not in err
    assert (out / "result.json").read_text() == '{"previous": true}'
    assert _siblings(tmp_path) == ["run"]


def test_a_second_run_into_a_claimed_folder_is_refused_at_once(tmp_path):
    out = tmp_path / "run"
    first = _cli("demo", "minimast", "--bootstrap", "0", "--out", out, "-q")
    _wait_for(lambda: (tmp_path / ".run.intervalsysid-lock").exists(), first, "the claim")
    t0 = time.monotonic()
    second = _cli("demo", "minimast", "--out", out, "--force", "-q")
    _, err = second.communicate(timeout=60)
    assert second.returncode == 2 and "being written by another intervalsysid run" in err, err
    assert time.monotonic() - t0 < 20  # refused before computing, not after
    _, err = first.communicate(timeout=120)
    assert first.returncode == 0, err
    assert json.loads((out / "result.json").read_text())["command"] == "demo minimast"


def test_kill_9_leaves_no_worker_and_the_next_run_cleans_up(tmp_path):
    out = tmp_path / "run"
    # Two figure workers, whatever the default (one per test runner under pytest-xdist).
    proc = _cli("demo", "minimast", "--bootstrap", "0", "--jobs", "2", "--out", out, "-q")
    _wait_for(lambda: _writing(tmp_path, "run")() and _children(proc.pid), proc, "figures")
    workers = _children(proc.pid)
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=60)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.05)
    assert not [w for w in workers if _alive(w)], "figure workers outlived their parent"
    assert not out.exists() and any(n.startswith(".run.partial-") for n in _siblings(tmp_path))
    demo = tmp_path / "mm.csv"
    from intervalsysid.data import write_csv
    from intervalsysid.examples import minimast

    write_csv(demo, minimast.generate(seed=1).data)
    r = _cli("identify", demo, "--order", "6", "--out", out, "-q")
    _, err = r.communicate(timeout=60)
    assert r.returncode == 0, err
    assert _siblings(tmp_path) == ["mm.csv", "run"]


def _family_file(tmp_path: Path) -> Path:
    from intervalsysid.interval.examples import minimast_standin

    path = tmp_path / "family.json"
    path.write_text(json.dumps(minimast_standin().to_dict()))
    return path


def test_a_file_size_limit_is_reported_and_nothing_is_lost(tmp_path):
    """A real write failure, without privileges: RLIMIT_FSIZE makes large writes fail."""
    import resource

    out = tmp_path / "run"
    _result(out, "old")
    family = _family_file(tmp_path)

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))

    proc = _cli("analyze", family, "--out", out, "--force", preexec_fn=limit)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, err
    lines = err.strip().splitlines()
    assert lines[-1].startswith("error: cannot write the results into"), lines
    assert "File too large" in lines[-1]
    assert (out / "result.json").read_text() == "old"
    assert _siblings(tmp_path) == ["family.json", "run"]


def _unshare_available() -> bool:
    if shutil.which("unshare") is None:
        return False
    probe = subprocess.run(
        ["unshare", "-rm", "sh", "-c", "mount -t tmpfs -o size=64k tmpfs /mnt || exit 3"],
        capture_output=True,
    )
    return probe.returncode == 0


needs_mounts = pytest.mark.skipif(
    not sys.platform.startswith("linux") or not _unshare_available(),
    reason="needs unshare with a mount namespace (util-linux) to mount a small tmpfs",
)


def _in_namespace(script: str, tmp_path: Path) -> subprocess.CompletedProcess:
    """Run ``script`` (sh) in its own mount namespace, with $PY the interpreter."""
    env = {**os.environ, "PY": sys.executable, "T": str(tmp_path)}
    return subprocess.run(
        ["unshare", "-rm", "sh", "-c", script], capture_output=True, text=True, env=env, timeout=300
    )


@needs_mounts
def test_a_full_disk_is_reported_and_nothing_is_lost(tmp_path):
    (tmp_path / "disk").mkdir()
    _family_file(tmp_path)
    r = _in_namespace(
        'mount -t tmpfs -o size=100k tmpfs "$T/disk" && cd "$T" && '
        '"$PY" -m intervalsysid analyze family.json --out disk/run -q; echo "rc=$?"; '
        "ls -A disk",
        tmp_path,
    )
    assert "rc=2" in r.stdout, (r.stdout, r.stderr)
    assert "No space left on device" in r.stderr.strip().splitlines()[-1], r.stderr
    assert "Traceback" not in r.stderr
    assert r.stdout.split("rc=2")[1].split() == [], r.stdout  # the disk is left empty


@needs_mounts
def test_a_read_only_file_system_is_refused_before_the_work(tmp_path):
    (tmp_path / "ro").mkdir()
    r = _in_namespace(
        'mount -t tmpfs -o ro tmpfs "$T/ro" && cd "$T" && '
        '"$PY" -m intervalsysid demo minimast --out ro/a/run; echo "rc=$?"',
        tmp_path,
    )
    assert "rc=2" in r.stdout, (r.stdout, r.stderr)
    assert "Read-only file system" in r.stderr and "Traceback" not in r.stderr
    assert "data (Mini-Mast benchmark)" not in r.stdout  # refused before computing


@needs_mounts
def test_a_mount_point_is_refused_before_the_work(tmp_path):
    (tmp_path / "mnt").mkdir()
    r = _in_namespace(
        'mount -t tmpfs tmpfs "$T/mnt" && cd "$T" && '
        '"$PY" -m intervalsysid demo minimast --out mnt; echo "rc=$?"',
        tmp_path,
    )
    assert "rc=2" in r.stdout and "is a mount point" in r.stderr, (r.stdout, r.stderr)
    assert "data (Mini-Mast benchmark)" not in r.stdout


def test_a_read_only_home_gives_no_matplotlib_warning(tmp_path):
    (tmp_path / "home").write_text("a file, so nothing can be created below it")
    env = {k: v for k, v in os.environ.items() if k not in ("MPLCONFIGDIR", "XDG_CONFIG_HOME")}
    env.update(HOME=str(tmp_path / "home"), XDG_CACHE_HOME=str(tmp_path / "home" / "cache"))
    proc = _cli("analyze", _family_file(tmp_path), "--out", tmp_path / "run", "-q", env=env)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert err == "" and out == ""

"""Hostile targets for every writer: nothing is written through a link, over a FIFO or a
folder, or to a predictable temp name; a full disk is one line and leaves the old file."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from palace.cli import main
from palace.errors import PalaceError
from palace.paths import write_file

VICTIM_BYTES = b"precious, must not change\n"


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("palace: error: ")
    return err[0]


@pytest.fixture
def victim(tmp_path):
    path = tmp_path / "victim.txt"
    path.write_bytes(VICTIM_BYTES)
    return path


def _no_temp_left(folder: Path) -> None:
    assert not [p.name for p in folder.iterdir() if p.name.endswith(".tmp")]


def test_export_refuses_a_symlink_target(tmp_path, victim, capsys):
    target = tmp_path / "out.json"
    target.symlink_to(victim)
    assert main(["export", str(target)]) != 0
    line = _one_error_line(capsys)
    assert str(target) in line and "symbolic link" in line
    assert victim.read_bytes() == VICTIM_BYTES and target.is_symlink()


def test_export_refuses_a_fifo_target(tmp_path, capsys):
    target = tmp_path / "out.json"
    os.mkfifo(target)
    assert main(["export", str(target)]) != 0
    assert "FIFO" in _one_error_line(capsys)
    assert Path(target).is_fifo()


@pytest.mark.parametrize("name, words", [("", "empty path"), ("folder", "a folder"),
                                         ("missing/out.json", "does not exist")])
def test_export_to_a_folder_an_empty_path_or_no_folder(tmp_path, capsys, name, words):
    (tmp_path / "folder").mkdir()
    target = str(tmp_path / name) if name else ""
    assert main(["export", target]) != 0
    assert words in _one_error_line(capsys)
    assert (tmp_path / "folder").is_dir() and not list((tmp_path / "folder").iterdir())


def test_a_link_planted_at_the_old_fixed_temp_names_is_never_followed(tmp_path, victim, capsys):
    # Before: export-anki wrote `.deck.apkg.tmp`, eval --gif `.run.gif.tmp`, export `.x.json.*`.
    for name in (".out.json.tmp", ".out.gif.tmp", ".out.apkg.tmp"):
        (tmp_path / name).symlink_to(victim)
    assert main(["export", str(tmp_path / "out.json")]) == 0
    import numpy as np

    from palace.commands.eval import write_gif

    write_gif([np.zeros((4, 4, 3), dtype=np.uint8)] * 2, tmp_path / "out.gif")
    assert victim.read_bytes() == VICTIM_BYTES
    assert (tmp_path / "out.gif").read_bytes()[:3] == b"GIF"
    assert b"dqn-palace-reviews" in (tmp_path / "out.json").read_bytes()


def test_temp_names_are_unpredictable_and_exclusive(tmp_path):
    seen = []

    def spy(fh):
        seen.append(Path(os.readlink(f"/proc/self/fd/{fh.fileno()}")).name)
        fh.write(b"x")

    write_file(tmp_path / "a.bin", spy)
    write_file(tmp_path / "a.bin", spy)
    assert len(set(seen)) == 2 and all(n.startswith(".a.bin.") for n in seen)
    _no_temp_left(tmp_path)


def test_a_failed_write_leaves_the_old_file_and_no_temp(tmp_path):
    target = tmp_path / "a.bin"
    target.write_bytes(VICTIM_BYTES)

    def boom(fh):
        fh.write(b"half")
        raise OSError(28, "No space left on device")

    with pytest.raises(PalaceError, match=r"a\.bin: cannot write it \(the disk is full\); "
                                          "the old file is unchanged"):
        write_file(target, boom)
    assert target.read_bytes() == VICTIM_BYTES
    _no_temp_left(tmp_path)


@pytest.mark.slow
def test_export_on_a_full_disk_is_one_line(tmp_path, palace_home):
    """A real short write: the file-size limit makes the kernel refuse the bytes (EFBIG)."""
    target = tmp_path / "out.json"
    target.write_bytes(VICTIM_BYTES)
    from palace.review import store

    conn = store.connect()
    conn.execute("INSERT INTO settings VALUES ('pad', ?)", ("x" * 200_000,))
    conn.close()
    code = ("import resource, signal, sys; signal.signal(signal.SIGXFSZ, signal.SIG_IGN); "
            "resource.setrlimit(resource.RLIMIT_FSIZE, (150_000, 150_000)); "
            "from palace.cli import main; sys.exit(main(sys.argv[1:]))")
    done = subprocess.run([sys.executable, "-c", code, "export", str(target)],
                          capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PALACE_HOME": str(palace_home)})
    assert done.returncode != 0
    err = done.stderr.strip().splitlines()
    assert len(err) == 1 and str(target) in err[0] and "cannot write" in err[0], err
    assert target.read_bytes() == VICTIM_BYTES
    _no_temp_left(tmp_path)


def test_export_anki_refuses_a_link_before_preparing_notes(tmp_path, victim, capsys):
    target = tmp_path / "deck.apkg"
    target.symlink_to(victim)
    assert main(["export-anki", str(target)]) != 0
    assert "symbolic link" in _one_error_line(capsys)
    assert victim.read_bytes() == VICTIM_BYTES


@pytest.mark.parametrize("kind", ["folder", "link"])
def test_eval_gif_target_is_checked_before_the_evaluation(tmp_path, victim, capsys, kind):
    checkpoint = tmp_path / "last"
    checkpoint.write_bytes(b"not read: the --gif check comes first")
    gif = tmp_path / "run.gif"
    if kind == "folder":
        gif.mkdir()
    else:
        gif.symlink_to(victim)
    assert main(["eval", str(checkpoint), "--gif", str(gif)]) != 0
    line = _one_error_line(capsys)
    assert str(gif) in line and ("a folder" in line if kind == "folder" else "link" in line)
    assert victim.read_bytes() == VICTIM_BYTES


@pytest.mark.parametrize("device, words", [("meta", "meta device holds shapes"),
                                           ("tpu", "not a device this palace runs on")])
def test_eval_and_train_name_a_device_problem(tmp_path, capsys, device, words):
    checkpoint = tmp_path / "last"
    checkpoint.write_bytes(b"x")
    assert main(["eval", str(checkpoint), "--device", device]) != 0
    assert words in _one_error_line(capsys)
    assert main(["train", "--preset", "cartpole", "--device", device,
                 "--run-dir", str(tmp_path / "run")]) != 0
    assert words in _one_error_line(capsys)
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("kind", ["fifo", "link", "folder"])
def test_a_checkpoint_or_replay_save_never_replaces_a_non_regular_file(tmp_path, victim, kind):
    from dqn.checkpoint import write_atomic

    target = tmp_path / "last"
    if kind == "fifo":
        os.mkfifo(target)
    elif kind == "link":
        target.symlink_to(victim)
    else:
        target.mkdir()
    with pytest.raises(OSError, match="exists and is not a regular file"):
        write_atomic(target, {"x": 1})
    assert victim.read_bytes() == VICTIM_BYTES
    assert (target.is_fifo() if kind == "fifo" else target.is_symlink() if kind == "link"
            else target.is_dir())
    _no_temp_left(tmp_path)


def test_the_native_output_log_does_not_follow_a_planted_link(palace_home, victim, monkeypatch):
    from palace.app import native_stderr_to_log

    class Terminal:  # the log is opened only when stderr is a terminal
        encoding, errors = "utf-8", "strict"

        def isatty(self) -> bool:
            return True

        def flush(self) -> None:
            pass

    monkeypatch.setattr(sys, "__stderr__", Terminal())
    (palace_home / "native-output.log").symlink_to(victim)
    with native_stderr_to_log():
        os.write(2, b"ALE banner\n")
    assert victim.read_bytes() == VICTIM_BYTES

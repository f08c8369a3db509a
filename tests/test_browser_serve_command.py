"""`palace serve`'s command line and its safety rules, without a browser (fast: not marked)."""

from __future__ import annotations

import shlex
import socket
import sys

import pytest

from palace.cli import main


@pytest.mark.parametrize(("argv", "message"), [
    (["--port", "0"], "--port: must be at least 1, got 0"),
    (["--port", "70000"], "--port: must be at most 65535, got 70000"),
    (["--port", "eighty"], "--port: expected a whole number, got 'eighty'"),
    (["--max-sessions", "0"], "--max-sessions: must be at least 1, got 0"),
    (["--max-sessions", "1000"], "--max-sessions: must be at most 64, got 1000"),
    (["--host", " "], "--host: expected an address or a name"),
])
def test_absurd_values_are_one_line_errors(argv, message, capsys):
    assert main(["serve", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_a_data_dir_that_is_a_file_is_refused(tmp_path, capsys):
    not_a_folder = tmp_path / "file"
    not_a_folder.write_text("x")
    assert main(["serve", "--data-dir", str(not_a_folder), "--port", "8765"]) == 2
    assert "not a folder" in capsys.readouterr().err
    assert not_a_folder.read_text() == "x"


def test_without_textual_serve_it_says_how_to_install_the_web_extra(monkeypatch, capsys):
    monkeypatch.delitem(sys.modules, "palace.webserve", raising=False)
    monkeypatch.setitem(sys.modules, "textual_serve", None)  # as if it were not installed
    monkeypatch.setitem(sys.modules, "textual_serve.server", None)
    assert main(["serve", "--port", "8765"]) == 2
    err = capsys.readouterr().err
    assert "pip install -e '.[web]'" in err and err.count("\n") == 1


def test_another_host_is_warned_about_and_a_port_that_cannot_be_had_is_an_error(tmp_path, capsys):
    # 192.0.2.1 (TEST-NET-1) is never this machine's: the warning, then a clean bind error.
    assert main(["serve", "--host", "192.0.2.1", "--port", "8765",
                 "--data-dir", str(tmp_path)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("palace serve: warning: --host 192.0.2.1: anyone who can reach "
                             "port 8765 can use the palace and its data folder")
    assert err[1].startswith("palace: error: cannot listen on 192.0.2.1:8765")


def test_a_port_in_use_is_a_one_line_error(tmp_path, capsys):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert main(["serve", "--port", str(port), "--data-dir", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert f"cannot listen on 127.0.0.1:{port}" in err and "warning" not in err


@pytest.mark.parametrize(("host", "loopback"), [
    ("localhost", True), ("127.0.0.1", True), ("127.8.9.10", True), ("::1", True),
    ("[::1]", True), ("0.0.0.0", False), ("::", False), ("192.168.1.20", False),
    ("example.org", False),
])
def test_what_counts_as_this_machine_only(host, loopback):
    from palace.webserve import is_loopback

    assert is_loopback(host) is loopback


def test_the_data_folder_reaches_each_tabs_palace_exactly_even_with_shell_characters(tmp_path):
    from palace.webserve import palace_command

    folder = tmp_path / "my palace; rm -rf ~ $(x) 'q'"
    words = shlex.split(palace_command(folder))
    assert words == [sys.executable, "-m", "palace", "--data-dir", str(folder)]


async def test_a_palace_that_stops_with_an_error_shows_why_in_its_tab():
    from textual_serve.download_manager import DownloadManager

    from palace.webserve import PalaceAppService

    sent: list[bytes] = []

    async def write_bytes(data: bytes) -> None:
        sent.append(data)

    async def nothing(*_: object) -> None:
        return None

    failing = shlex.join([sys.executable, "-c",
                          "import sys; sys.stderr.write('palace: error: the cards are broken\\n');"
                          " sys.exit(2)"])
    service = PalaceAppService(failing, write_bytes=write_bytes, write_str=nothing,
                               close=nothing, download_manager=DownloadManager())
    await service.start(80, 24)
    await service._task  # the process ends by itself
    page = b"".join(sent).decode()
    assert "The palace stopped (exit code 2)" in page
    assert "palace: error: the cards are broken" in page

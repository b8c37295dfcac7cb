"""Audit (round 2): the CLI's outputs on places that are not plain new files -- a FIFO or a device
that exists (writing must go into it, never replace it), a folder where nothing can be created, a
full stdout -- give a clear error or the output, never an "internal error"."""

import os
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from poise.cli import main


def _drain(path, out: list, stop: threading.Event):
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    chunks = []
    try:
        while not stop.is_set():
            try:
                b = os.read(fd, 1 << 16)
            except BlockingIOError:
                time.sleep(0.01)
                continue
            if b:
                chunks.append(b)
            else:
                time.sleep(0.01)
        while True:  # what is left after the writer closed
            try:
                b = os.read(fd, 1 << 16)
            except BlockingIOError:
                break
            if not b:
                break
            chunks.append(b)
    finally:
        os.close(fd)
    out.append(b"".join(chunks))


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
@pytest.mark.parametrize("force", [False, True])
def test_json_into_an_existing_fifo_is_written_into_it_not_over_it(tmp_path, force, capsys):
    # `--json /dev/stdout` or a named pipe: it was refused as "already exists", and with --force the
    # atomic rename replaced the pipe (or, as root, a device such as /dev/null) by a regular file
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    got, stop = [], threading.Event()
    reader = threading.Thread(target=_drain, args=(fifo, got, stop))
    reader.start()
    time.sleep(0.05)
    try:
        rc = main(["region", "flat-tripod", "--json", str(fifo)] + (["--force"] if force else []))
    finally:
        stop.set()
        reader.join(10)
    assert rc == 0, capsys.readouterr().err
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert got and b'"status": "bounded"' in got[0]
    assert not [p.name for p in tmp_path.iterdir() if p.name != "pipe.json"]  # no temporary left


def test_an_existing_regular_file_is_still_refused_without_force(tmp_path, capsys):
    out = tmp_path / "r.json"
    out.write_text("mine\n")
    assert main(["region", "flat-tripod", "--json", str(out)]) == 2
    assert "already exists" in capsys.readouterr().err
    assert out.read_text() == "mine\n"


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs /proc (a folder where no file can be created)")
@pytest.mark.parametrize("option", [["region", "flat-tripod", "--json"], ["check", "flat-tripod", "--com", "0.1", "0.1", "--json"]])
def test_a_folder_where_nothing_can_be_written_is_a_clear_error(option, capsys):
    rc = main(option + ["/proc/poise-audit.json"])
    err = capsys.readouterr().err
    assert rc != 0
    assert "internal error" not in err and "cannot write" in err and "/proc/poise-audit.json" in err


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
@pytest.mark.parametrize("args", [["scenes"], ["region", "flat-tripod", "--json", "-"]])
def test_a_full_stdout_is_a_clear_error(args):
    with open("/dev/full", "w") as full:
        p = subprocess.run([sys.executable, "-m", "poise.cli", *args], stdout=full, stderr=subprocess.PIPE,
                           text=True, timeout=300)
    assert p.returncode != 0
    assert "internal error" not in p.stderr and "Traceback" not in p.stderr and "Exception ignored" not in p.stderr
    assert "No space left" in p.stderr

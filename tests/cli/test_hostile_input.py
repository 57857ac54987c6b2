"""Malformed and hostile input (issue 11, items 4, 7, 11): one line, exit 2, nothing destroyed."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from flutter_env.cli import main
from flutter_env.errors import OutputError
from flutter_env.io import atomic_path, remove_orphans, write_json, write_text

SHORT = ("--duration", "0.2")  # the shortest run that can be classified


def _fixtures(tmp: Path) -> dict[str, str]:
    (tmp / "bad_utf8.yaml").write_bytes(b"motor:\n  R: \xff\xfe\n")
    (tmp / "recursive.yaml").write_text("a: &x\n  b: *x\n")
    bomb = "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1]\n" + "".join(
        f"{c}: &{c} {{{', '.join(f'k{i}: *{p}' for i in range(9))}}}\n"
        for p, c in zip("abcdefgh", "bcdefghi", strict=True))
    (tmp / "bomb.yaml").write_text(bomb.replace("[1, 1, 1, 1, 1, 1, 1, 1, 1]", "{x: 1, y: 2}"))
    (tmp / "folder").mkdir()
    (tmp / "file").write_text("x")
    return {k: str(tmp / k) for k in ("bad_utf8.yaml", "recursive.yaml", "bomb.yaml", "folder", "file")}


CASES = [
    (["config", "--set", "motor.R={"], "motor.R must be a number"),
    (["config", "--set", "motor.R=[1"], "motor.R must be a number"),
    (["config", "--set", "motor.R=@x"], "motor.R must be a number"),
    (["config", "--set", "motor.R=!!python/object/apply:os.system ['echo pwned']"], "motor.R must be a"),
    (["config", "--set", "pid.kp=" + "1" * 100_000], "--set pid.kp value"),
    (["config", "--config", "{bad_utf8.yaml}"], "is not UTF-8"),
    (["config", "--config", "{recursive.yaml}"], "recursive YAML anchor"),
    (["config", "--config", "{bomb.yaml}"], "more than"),
    (["config", "--config", "{folder}"], "is a folder"),
    (["simulate", "--speed", "1e308", *SHORT], "--speed must be in [0, 3000]"),
    (["simulate", "--speed", "1" * 100_000, *SHORT], "--speed must be a finite number"),
    (["simulate", "--set", "pid.kp=1e308", *SHORT], "error:"),
    (["simulate", "--duration", "1e12"], "--duration must be in (0, 100]"),
    (["simulate", "--delta0-deg", "-1e308", *SHORT], "--delta0-deg must be in"),
    (["sweep", "--speeds", "700:1000:1e-9", *SHORT], "1 to 10000 speeds"),
    (["sweep", "--speeds", "-5,700", *SHORT], "--speeds must be"),
    (["flutter", "--v-max", "1e308"], "--v-max must be in [0, 3000]"),
    (["flutter", "--v-max", "inf"], "--v-max must be a finite number"),
    (["flutter", "--method", "pk", "--n-speeds", "100000000"], "--n-speeds must be in [3, 10000]"),
    (["stiffness", "--method", "h1", "--period", "1e6"], "--period times --n-avg"),
    (["stiffness", "--method", "stepped-sine", "--cycles", "100000000"], "--cycles must be in"),
    (["simulate", *SHORT, "--out", "{file}/sub"], "cannot write"),
    (["sweep", "--speeds", "700", *SHORT, "--out", "{folder}"], "is a folder"),
    (["sweep", "--speeds", "700", *SHORT, "--out", "{folder}/" + "x" * 300], "cannot write"),
    (["sweep", "--speeds", "700", *SHORT, "--out", "{file}/x.json"], "cannot write"),
    (["flutter", "--plot", "{folder}"], "is a folder"),
    (["stiffness", "--method", "exact", "--plot", "{file}/x.png"], "cannot write"),
]


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # overflow of the 1e308 cases, reported as errors
@pytest.mark.parametrize(("argv", "msg"), CASES, ids=[" ".join(a)[:60] for a, _ in CASES])
def test_malformed_input_one_line_exit_2(capsys, tmp_path, argv, msg):
    fx = _fixtures(tmp_path)
    for name, path in fx.items():
        argv = [a.replace("{" + name + "}", path) for a in argv]
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err and err.count("\n") == 1, err
    assert msg in err, err
    assert not [p for p in tmp_path.rglob(".*") if ".tmp-" in p.name]  # no temp file left


def test_read_only_output_folder(capsys, tmp_path, read_only_fs):
    code = main(["sweep", "--speeds", "700", *SHORT, "--out", str(tmp_path / "ro" / "x.json")])
    err = capsys.readouterr().err
    assert code == 2 and "Permission denied" in err and "Traceback" not in err and err.count("\n") == 1


def test_disk_full_is_a_clean_error(tmp_path, monkeypatch):
    def full(*a, **k):
        raise OSError(28, "No space left on device")

    with pytest.raises(OutputError, match="No space left on device"), atomic_path(tmp_path / "x.txt") as tmp:
        tmp.write_text("partial")
        full()
    assert list(tmp_path.iterdir()) == []  # neither the file nor its temporary


def test_out_refuses_a_device_and_writes_through_a_symlink(tmp_path):
    with pytest.raises(OutputError, match="not a regular file"):
        write_text("/dev/null", "x")
    assert Path("/dev/null").is_char_device()
    target = tmp_path / "real.json"
    target.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    write_json(link, {"a": 1})
    assert link.is_symlink() and link.resolve() == target and '"a": 1' in target.read_text()
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(OutputError, match="not a regular file"):
        write_text(fifo, "x")


def test_orphaned_temporaries_are_removed(tmp_path):
    (tmp_path / ".model.zip.tmp-abc123.zip").write_bytes(b"half")
    (tmp_path / "model.zip").write_bytes(b"whole")
    (tmp_path / ".hidden").write_text("not ours")
    assert [p.name for p in remove_orphans(tmp_path)] == [".model.zip.tmp-abc123.zip"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [".hidden", "model.zip"]


def test_broken_pipe_is_quiet():
    """``flutter-env config | head -1``: no traceback when the reader closes the pipe."""
    cmd = f"{sys.executable} -m flutter_env config | head -1"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    r = subprocess.run(["bash", "-o", "pipefail", "-c", cmd], capture_output=True, text=True, env=env,
                       timeout=120)
    assert "Traceback" not in r.stderr and "BrokenPipe" not in r.stderr, r.stderr
    assert r.stdout.count("\n") == 1

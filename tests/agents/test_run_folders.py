"""Run folders are data, not code (issue 11, items 5, 6, 8): nothing from a folder is unpickled
unless the user opts in; only names inside the folder are used; bad folders give one-line errors."""

from __future__ import annotations

import base64
import contextlib
import json
import pickle
import shutil
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")
from agents.controllers import load_run, load_vecnormalize_stats  # noqa: E402
from agents.runfiles import RunFolderError, member  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
RUN = ROOT / "agents" / "data" / "runs" / "ppo_light_friction_s0"


class Evil:
    """Unpickling this creates the file ``marker``: proof that code from the folder ran."""

    def __init__(self, marker: Path):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def _obs(pol, n=4):
    return np.random.default_rng(1).standard_normal((n, pol.model.observation_space.shape[0])).astype(
        np.float32)


def _with_zip_data(src: Path, dst: Path, edit) -> None:
    """Copy an SB3 zip with its ``data`` JSON changed by ``edit(data)``."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            raw = zin.read(item.filename)
            if item.filename == "data":
                d = json.loads(raw)
                edit(d)
                raw = json.dumps(d).encode()
            zout.writestr(item, raw)


def _crafted(tmp_path: Path, marker: Path, norm_obs: bool = False, entry: str = "policy_class") -> Path:
    run = tmp_path / "downloaded_run"
    run.mkdir(parents=True)
    cfg = yaml.safe_load((RUN / "config.yaml").read_text())
    cfg["normalize"]["norm_obs"] = norm_obs
    (run / "config.yaml").write_text(yaml.safe_dump(cfg))
    evil = base64.b64encode(pickle.dumps(Evil(marker))).decode()

    def edit(d):
        d[entry] = {":type:": "x", ":serialized:": evil}

    _with_zip_data(RUN / "best_model.zip", run / "best_model.zip", edit)
    (run / "best_vecnormalize.pkl").write_bytes(pickle.dumps(Evil(marker)))
    return run


def test_committed_run_loads_without_any_pickle(monkeypatch):
    import cloudpickle

    ref = load_run(RUN)

    def refuse(*a, **k):
        raise AssertionError("a pickle was loaded")

    monkeypatch.setattr(pickle, "load", refuse)
    monkeypatch.setattr(pickle, "loads", refuse)
    monkeypatch.setattr(cloudpickle, "loads", refuse)
    pol = load_run(RUN)
    assert (RUN / "best_policy.pt").is_file() and (RUN / "best_vecnormalize.npz").is_file()
    assert type(pol.model).__name__ == "ActorCriticPolicy" and pol.describe()["algo"] == "PPO"
    np.testing.assert_array_equal(pol.act(_obs(pol)), ref.act(_obs(ref)))


def test_safe_files_match_the_sb3_zip():
    """policy.pt + config give the same actions as the SB3-native zip (loaded with its pickles)."""
    from stable_baselines3 import PPO

    pol = load_run(RUN)
    sb3 = PPO.load(str(RUN / "best_model.zip"), device="cpu")
    a, _ = sb3.predict(_obs(pol), deterministic=True)
    np.testing.assert_allclose(pol.act(_obs(pol)), np.clip(a, -1, 1), rtol=0, atol=1e-6)


def test_crafted_run_folder_runs_no_code(tmp_path):
    marker = tmp_path / "PWNED"
    run = _crafted(tmp_path, marker)
    pol = load_run(run)  # the zip's pickled entries are rebuilt from the config, never unpickled
    assert pol.act(_obs(pol)).shape == (4, 1)
    assert not marker.exists()
    with pytest.raises(RunFolderError, match="pickle"):
        load_vecnormalize_stats(run / "best_vecnormalize.pkl")
    assert not marker.exists()
    run2 = _crafted(tmp_path / "b", marker, norm_obs=True)  # needs its statistics: only the pickle
    with pytest.raises(RunFolderError, match="allow_pickle"):
        load_run(run2)
    assert not marker.exists()
    run3 = _crafted(tmp_path / "c", marker, entry="evil_entry")
    with pytest.raises(RunFolderError, match="cannot be rebuilt"):
        load_run(run3)
    assert not marker.exists()
    # a policy.pt that is a pickle of code, not tensors
    import torch

    torch.save({"w": Evil(marker)}, run / "best_policy.pt")
    with pytest.raises(RunFolderError, match="not the policy weights"):
        load_run(run)
    assert not marker.exists()
    # the opt-in really unpickles (so the crafted files above were live)
    with contextlib.suppress(RunFolderError):  # what the pickle returns is no VecNormalize
        load_vecnormalize_stats(run / "best_vecnormalize.pkl", allow_pickle=True)
    assert marker.exists()


def test_only_names_inside_the_run_folder(tmp_path):
    (tmp_path / "victim.txt").write_text("x")
    run = tmp_path / "run"
    run.mkdir()
    for bad in ("../victim.txt", "/etc/passwd", "..", "", "sub/x.zip", 3, None):
        with pytest.raises(RunFolderError, match="not a file name inside the run folder"):
            member(run, bad)
    (run / "link.zip").symlink_to(tmp_path / "victim.txt")
    with pytest.raises(RunFolderError):
        member(run, "link.zip")
    assert member(run, "ckpt_1.zip") == run / "ckpt_1.zip"


def _copy_run(tmp_path: Path) -> Path:
    run = tmp_path / "run"
    shutil.copytree(RUN, run)
    return run


def test_bad_run_folders_give_one_line_errors(tmp_path):
    run = _copy_run(tmp_path)
    cfg = yaml.safe_load((run / "config.yaml").read_text())

    def expect(match, **kw):
        with pytest.raises(RunFolderError, match=match) as ei:
            load_run(run, **kw)
        assert "\n" not in str(ei.value)

    (run / "config.yaml").write_text(yaml.safe_dump({**cfg, "algo": "dqn2"}))
    expect("algo must be one of")
    (run / "config.yaml").write_text("algo: [1\n")
    expect("not valid YAML")
    (run / "config.yaml").write_text("")
    expect("must be a mapping")
    (run / "config.yaml").write_text(yaml.safe_dump({**cfg, "algo": "sac"}))  # wrong algorithm
    (run / "best_policy.pt").unlink()
    expect("cannot load as a sac model|not the policy weights|policy")
    (run / "config.yaml").write_text(yaml.safe_dump(cfg))
    (run / "best_model.zip").write_bytes((RUN / "best_model.zip").read_bytes()[:5000])  # truncated
    expect("not a readable SB3 model zip")
    with zipfile.ZipFile(run / "best_model.zip", "w") as zf:  # a zip without data
        zf.writestr("policy.pth", b"")
    expect("not a readable SB3 model zip")
    shutil.copy(RUN / "best_model.zip", run / "best_model.zip")
    (run / "best_vecnormalize.npz").write_bytes(b"PK\x03\x04garbage")
    expect("not VecNormalize statistics")
    with pytest.raises(RunFolderError, match="is not a run folder"):
        load_run(run / "config.yaml")  # a file as run folder
    with pytest.raises(RunFolderError, match="no config.yaml"):
        load_run(tmp_path)


EVAL_BAD = [
    (["--run", "{file}"], "is not a run folder"),
    (["--seeds", "abc"], "--seeds must be a comma list of integers >= 0"),
    (["--seeds", "-1"], "--seeds must be a comma list of integers >= 0"),
    (["--run", "{bad}"], "algo must be one of"),
    (["--out", "{file}"], "cannot write"),
]


@pytest.mark.parametrize(("argv", "msg"), EVAL_BAD, ids=[" ".join(a) for a, _ in EVAL_BAD])
def test_evaluate_bad_inputs(capsys, tmp_path, argv, msg):
    from flutter_env.cli import main

    (tmp_path / "file").write_text("x")
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "config.yaml").write_text("algo: nope\n")
    argv = [a.format(file=tmp_path / "file", bad=bad) for a in argv]
    code = main(["evaluate", "--baselines", "none", "--reduced", "--quiet", "--no-plots",
                 *(["--out", str(tmp_path / "out")] if "--out" not in argv else []), *argv])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err and err.count("\n") == 1 and msg in err, err


def test_evaluate_help_names_the_cli(capsys):
    from flutter_env.cli import main

    with pytest.raises(SystemExit):
        main(["evaluate", "--help"])
    out = capsys.readouterr().out
    assert out.startswith("usage: flutter-env evaluate") and "--allow-pickle" in out


def test_evaluate_read_only_out(capsys, tmp_path, read_only_fs):
    from flutter_env.cli import main

    code = main(["evaluate", "--baselines", "pid+light", "--reduced", "--out", str(tmp_path / "ro" / "eval")])
    err = capsys.readouterr().err
    assert code == 2 and "Permission denied" in err and "Traceback" not in err and err.count("\n") == 1


if __name__ == "__main__":
    sys.exit(pytest.main([__file__]))

"""HmiUserReplay's ``walk_csv`` reads only regular files of bounded size inside the allowed folders."""
from __future__ import annotations

import os
import threading

import pytest

from interface import ParameterError
from user_model import replay
from user_model.replay import ReplayUser

WALK = "time,x_head_x,x_head_y,x_hand_goal_x,x_hand_goal_y\n0,1,1,1.5,1\n1,1.5,1,2,1\n"


def test_a_device_is_refused_without_reading_it():
    with pytest.raises(ParameterError, match="not a regular file"):
        ReplayUser(walk_csv="/dev/zero")


def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "walk.csv"
    os.mkfifo(fifo)
    result = {}

    def build():
        try:
            ReplayUser(walk_csv=str(fifo))
        except ParameterError as err:
            result["err"] = str(err)

    t = threading.Thread(target=build, daemon=True)
    t.start()
    t.join(20)
    assert not t.is_alive(), "opening the FIFO blocked"
    assert "not a regular file" in result["err"]


def test_a_folder_is_refused(tmp_path):
    with pytest.raises(ParameterError, match="not a regular file|cannot be read"):
        ReplayUser(walk_csv=str(tmp_path))


def test_an_oversized_file_is_refused(tmp_path, monkeypatch):
    p = tmp_path / "walk.csv"
    p.write_text(WALK + "2,1.5,1,2,1\n" * 100)
    monkeypatch.setattr(replay, "MAX_WALK_BYTES", 200)
    with pytest.raises(ParameterError, match="more than the 200"):
        ReplayUser(walk_csv=str(p))


def test_inside_an_fmu_only_the_resources_and_allowed_folders(tmp_path, monkeypatch):
    res, other = tmp_path / "resources", tmp_path / "elsewhere"
    res.mkdir()
    other.mkdir()
    (res / "walk.csv").write_text(WALK)
    (other / "walk.csv").write_text(WALK)
    cls = ReplayUser.resolving_in(str(res))
    assert cls(walk_csv="walk.csv").x_head_x == 1.0
    monkeypatch.delenv(replay.WALK_DIRS_ENV, raising=False)
    for path in (str(other / "walk.csv"), "../elsewhere/walk.csv", "/etc/passwd"):
        with pytest.raises(ParameterError, match="outside"):
            cls(walk_csv=path)
    (res / "link.csv").symlink_to(other / "walk.csv")
    with pytest.raises(ParameterError, match="outside"):
        cls(walk_csv="link.csv")
    monkeypatch.setenv(replay.WALK_DIRS_ENV, str(other))
    assert cls(walk_csv=str(other / "walk.csv")).x_head_x == 1.0

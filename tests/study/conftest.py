"""Small studies (a few runs of 1-2 s) shared by the study tests."""
from __future__ import annotations

from pathlib import Path

import pytest

#: 2 radii x 3 (method, L_tail) x 2 seeds = 12 runs of 1 s; method 1 with L_tail = 0 is refused.
from study_common import SMALL


@pytest.fixture(scope="session")
def small_study(ssp_dir, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("study") / "small.toml"
    path.write_text(SMALL.format(ssp=ssp_dir / "s1_rope.ssp"))
    return path


@pytest.fixture(scope="session")
def small_reference(small_study, tmp_path_factory):
    """The small study run once locally on 2 worker processes."""
    from cosim.study.run import run_study

    return run_study(small_study, tmp_path_factory.mktemp("ref"), workers=2, progress=False)

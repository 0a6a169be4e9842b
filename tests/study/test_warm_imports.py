"""A warmed worker's first run imports nothing: the imports happen before a study's clock starts."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

_SCRIPT = """
import json, sys
from cosim.study.execute import _task, _warm, execute_run
from cosim.study.expand import expand
from cosim.study.spec import study_from_dict

study = study_from_dict({"study": {"name": "w", "ssp": sys.argv[1], "stop_time": 0.05, "seeds": 1,
                                   "backend": sys.argv[2], "metrics": ["all.margin_m"]}})
task = _task(study, expand(study)[0], None)
_warm()
before = set(sys.modules)
rec = execute_run(task, sys.argv[1])
print(json.dumps({"status": rec["status"], "error": rec["error"], "new": sorted(set(sys.modules) - before)}))
"""


@pytest.mark.parametrize("backend", ["direct", "fmu"])
def test_a_run_after_warm_imports_no_module(ssp_dir, backend):
    # run in a fresh interpreter: this test process has imported everything already
    out = subprocess.run([sys.executable, "-c", _SCRIPT, str(Path(ssp_dir) / "s1_rope.ssp"), backend],
                         capture_output=True, text=True, timeout=300, check=True)
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert res["status"] == "ok", res["error"]
    # every module here would be imported inside the first run of each worker, on the study's clock
    assert res["new"] == [], f"add these to cosim.study.execute.RUN_MODULES: {res['new']}"

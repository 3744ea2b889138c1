"""The benchmark scripts run and print their JSON (slow: they time full identifications)."""

import json
import subprocess
import sys

import pytest

from support import ROOT


@pytest.mark.slow
@pytest.mark.parametrize("script", ["pylon.py", "identify.py", "aircraft.py", "sensitivity.py"])
def test_benchmark_prints_json(script):
    extra = {"identify.py": ["--repeat", "1"], "aircraft.py": ["--lk-speeds", "2"],
             "sensitivity.py": ["--study", "quick"]}.get(script, [])
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / script), *extra],
                         capture_output=True, text=True, check=True, timeout=900).stdout
    assert "benchmark" in json.loads(out)

"""fmu-manipulation-toolbox's checker (`fmutool -check`) on every FMU.

A second, independent reading of each modelDescription.xml beside FMPy's
validator: the FMI 2.0 schema and its semantic rules (causality and
variability combinations, initial and start, unique names and value
references, ModelStructure indices). One description carries both the
<ModelExchange> and the <CoSimulation> element, so one check covers both
interfaces. A broken copy of each FMU shows the checker would fail it.
"""

from __future__ import annotations

import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from conftest import ExtractedFMU

FMUTOOL = Path(sys.executable).parent / "fmutool"


def fmutool_check(path: Path) -> subprocess.CompletedProcess:
    if not FMUTOOL.exists():
        pytest.fail(f"{FMUTOOL} is missing: install tests/requirements.txt (fmu-manipulation-toolbox)")
    return subprocess.run([str(FMUTOOL), "-input", str(path), "-check"],
                          capture_output=True, text=True, timeout=120)


def test_fmutool_check_passes(fmu: ExtractedFMU):
    run = fmutool_check(fmu.path)
    log = run.stdout + run.stderr
    assert run.returncode == 0, log
    assert "seems to be compliant with FMI-2.0" in log, log
    assert "No semantic error" in log, log


def test_fmutool_check_fails_a_broken_copy(fmu: ExtractedFMU, tmp_path: Path):
    """The first parameter made continuous: illegal for a parameter (FMI 2.0, 2.2.7)."""
    with zipfile.ZipFile(fmu.path) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    description = members["modelDescription.xml"].decode()
    pattern = re.compile(r'(name="([^"]+)"[^>]*causality="parameter"[^>]*variability=")(fixed|tunable)"')
    found = pattern.search(description)
    if found is None:
        pytest.skip("no parameter to break")
    members["modelDescription.xml"] = pattern.sub(r'\1continuous"', description, count=1).encode()
    broken = tmp_path / fmu.path.name
    with zipfile.ZipFile(broken, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    run = fmutool_check(broken)
    log = run.stdout + run.stderr
    assert run.returncode != 0, log
    assert f"'{found.group(2)}'" in log and "continuous" in log, log

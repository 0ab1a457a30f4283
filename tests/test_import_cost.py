"""What a command imports (issue 24): a model built from a derivative table and simulated
(``pmmkit simulate TABLE --base``, ``pmmkit model TABLE --base``) does not import the fitting
code of the analysis (statsmodels, scipy.stats): the table is read, not fitted. Each case runs
in a fresh interpreter and reads its ``sys.modules``; no time is measured here
(benchmarks/bench_startup.py times the paths).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from pmmkit.datasets import dataset_path

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]
TABLE = dataset_path("s175_seed", "deep_calm")
#: Modules of the analysis' fits that a table-based command must not load.
FITTING = ("statsmodels", "scipy.stats", "scipy.signal", "matplotlib")
#: ... nor pandas: pmmkit's own tables (derivatives.csv, covariance.csv) are plain CSV, read
#: without it (pmmkit.derivatives.files.plain_csv; tests/test_derivative_records.py)
TABLE_PATH = FITTING + ("pandas",)

_CHILD = """
import json, sys
{body}
print(json.dumps({{"status": status,
                   "loaded": sorted(m for m in {fitting!r} if m in sys.modules)}}))
"""


def _loaded(body: str, modules=FITTING) -> dict:
    code = _CHILD.format(body=body, fitting=modules)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow  # a fresh interpreter each
@pytest.mark.parametrize("module", ["pmmkit.model_building", "pmmkit.derivatives.table",
                                    "pmmkit.derivatives", "pmmkit.cli.simulate"])
def test_the_model_building_modules_import_no_fitting_code(module):
    got = _loaded(f"import {module}\nstatus = 0")
    assert got["loaded"] == [], got


def test_a_simulation_on_a_derivative_table_imports_no_fitting_code(tmp_path):
    # in the quick set (about 1 s): the one command path the issue is about
    argv = ["simulate", str(TABLE), "--base", "s175", "--maneuver", "turning", "--no-plots",
            "-q", "--out", str(tmp_path / "sim")]
    got = _loaded(f"from pmmkit.cli import main\nstatus = main({argv!r})", TABLE_PATH)
    assert got == {"status": 0, "loaded": []}
    assert (tmp_path / "sim" / "indices.json").is_file()


@pytest.mark.slow  # a fresh interpreter
def test_the_table_path_of_simulate_and_model_imports_no_numba(tmp_path):
    """numba (the optional compiled batch kernel) only where a batch runs on it
    (tests/test_compiled_kernel.py): not for ``import pmmkit``, the table path of
    ``simulate`` (single runs) and ``model``."""
    sim = ["simulate", str(TABLE), "--base", "s175", "--maneuver", "zigzag", "--no-plots",
           "-q", "--out", str(tmp_path / "sim")]
    model = ["model", str(TABLE), "--base", "s175", "--out", str(tmp_path / "m.json")]
    got = _loaded(f"import pmmkit\nfrom pmmkit.cli import main\n"
                  f"status = main({sim!r}) + main({model!r})", modules=("numba",))
    assert got == {"status": 0, "loaded": []}


@pytest.mark.slow  # a fresh interpreter
def test_a_model_built_from_a_derivative_table_imports_no_fitting_code(tmp_path):
    argv = ["model", str(TABLE), "--base", "s175", "--out", str(tmp_path / "m.json")]
    got = _loaded(f"from pmmkit.cli import main\nstatus = main({argv!r})", TABLE_PATH)
    assert got == {"status": 0, "loaded": []}
    assert (tmp_path / "m.json").is_file()


@pytest.mark.slow  # a fresh interpreter that imports statsmodels
def test_the_analysis_still_loads_its_fits():
    """The other side: the analysis imports statsmodels where it fits (the deferral moved it,
    not lost it)."""
    got = _loaded("from pmmkit.derivatives import analyse_runs\nstatus = 0")
    assert "statsmodels" in got["loaded"] and "scipy.stats" in got["loaded"]


def test_the_package_names_of_the_derivatives_are_loaded_on_first_use():
    import pmmkit.derivatives as d
    from pmmkit.derivatives import analysis, driver, results, runs, table

    homes = {"analysis": analysis, "driver": driver, "results": results, "runs": runs,
             "table": table}
    for name in d.__all__:
        assert getattr(d, name) is getattr(homes[d._EXPORTS[name]], name), name
    assert set(d.__all__) <= set(dir(d))
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        d.nothing  # noqa: B018

import sys
from pathlib import Path

import pytest

# the tests share a few helpers (tests/ptyutil.py, the planted-effect table of test_analysis.py)
sys.path.insert(0, str(Path(__file__).parent))

from bearingtrade.spec import TABLE1 as SPEC_TABLE1  # noqa: E402

#: Table 1 of the paper in the model's input keys, derived from the one input spec; test_spec.py pins
#: these values against the paper's own numbers, so a changed default fails there, not silently here.
TABLE1 = dict(SPEC_TABLE1)


@pytest.fixture
def table1():
    return dict(TABLE1)


@pytest.fixture(scope="session")
def full_report(tmp_path_factory):
    """One ``report`` folder of a joint with [drive] and [uncertainty], the example data and the rig trace
    (small studies: the tests check the report, not the statistics). Returns (folder, CliRunner result)."""
    from typer.testing import CliRunner

    from bearingtrade.cli import app
    from bearingtrade.reporting import review
    root = Path(__file__).parents[1]
    mp = pytest.MonkeyPatch()
    mp.setattr(review, "UNCERTAINTY_DRAWS", 1024)
    mp.setattr(review, "SOBOL_BASE", 128)
    mp.setattr(review, "SOBOL_BOOTSTRAP", 20)
    out = tmp_path_factory.mktemp("report") / "out"
    try:
        r = CliRunner().invoke(app, ["report", str(root / "configs" / "hinge_deploy.toml"),
                                     "--data", str(root / "examples" / "hinge_synthetic.csv"),
                                     "--trace", str(root / "examples" / "rig_trace.csv"), "--sigma", "2%",
                                     "-o", str(out)])
    finally:
        mp.undo()
    assert r.exit_code == 0, r.stderr
    return out, r

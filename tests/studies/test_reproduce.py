"""What the committed results promise on another machine: a rerun of a study
with the command its inputs record gives every number of its tables to 1e-6
relative (on the machine that wrote them, byte for byte; elsewhere the last
digits move with the BLAS, the compiler and IPOPT's floating-point path).

The reference is the committed file in ``results/``, not this code: a change
of the code that moves a number beyond the tolerance fails here until the
results are regenerated.
"""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from _study import load_study

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "results"
RTOL = 1e-6
"""The promised agreement across machines, relative."""
MULTIPLIER_RTOL = 1e-3
"""The agreement of constraint multipliers, relative to the table's largest."""

CASES = [("codesign", "codesign_inputs.json", ["codesign.csv"]),
         ("pareto", "pareto_twin_inputs.json", ["pareto_twin.csv", "pareto_twin_designs.csv"])]


def _same(path, again):
    """Every column equal: numbers to RTOL (an absolute floor of RTOL times the
    column's scale for values near zero), text exactly. A constraint's multiplier
    to MULTIPLIER_RTOL of the table's largest multiplier: IPOPT's dual estimates
    converge to its tolerance on the scaled dual infeasibility, not to RTOL of
    each value (an inactive constraint's is barrier residue, ~1e-14), and their
    digits moved by 1e-4 with the number of BLAS threads here."""
    ref, new = pd.read_csv(path), pd.read_csv(again)
    assert list(ref.columns) == list(new.columns) and len(ref) == len(new), path.name
    multipliers = ref[[c for c in ref.columns if c.startswith("multiplier[")]]
    multiplier_scale = np.nanmax(np.abs(multipliers.to_numpy(float)), initial=0.0)
    for c in ref.columns:
        a, b = ref[c], new[c]
        if pd.api.types.is_numeric_dtype(a) and pd.api.types.is_numeric_dtype(b):
            a, b = a.to_numpy(float), b.to_numpy(float)
            dual = c.startswith("multiplier[")
            scale = (multiplier_scale if dual else
                     np.nanmax(np.abs(a[np.isfinite(a)]), initial=0.0))
            tol = MULTIPLIER_RTOL if dual else RTOL
            np.testing.assert_allclose(b, a, rtol=0.0 if dual else RTOL, atol=tol * scale,
                                       err_msg=f"{path.name}: {c}")
        else:
            assert a.astype(str).tolist() == b.astype(str).tolist(), f"{path.name}: {c}"


@pytest.mark.slow
@pytest.mark.parametrize("study, inputs, outputs", CASES)
def test_a_rerun_reproduces_the_committed_results(tmp_path, capsys, study, inputs, outputs):
    argv = json.loads((RESULTS / inputs).read_text())["argv"]
    argv = [a for a in argv if a != "--quiet"]
    assert "--out" not in argv   # these live in results/ itself
    assert load_study(study).main([*argv, "--quiet", "--out", str(tmp_path)]) == 0, \
        capsys.readouterr().err
    for name in outputs:
        _same(RESULTS / name, tmp_path / name)

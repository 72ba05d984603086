"""Tests of models.weighting against independent references."""
import dataclasses
import math

import numpy as np
import pytest
import scipy.signal as sig

from models.weighting import (N_STATES, WkSections, wk_function, wk_gain,
                              wk_state_space)

# ISO 2631-1:1997 Table 3, weighting factor Wk (x 1000), one-third-octave
# bands 0.5 ... 80 Hz. Values as quoted in the project brief; they agree digit
# for digit with several independent public transcriptions of Table 3 (the
# full table runs from 0.1 to 400 Hz). The standard's own text could not be
# consulted, so this is a transcription, not the authoritative print.
ISO_TABLE3_WK = {
    0.5: 418, 0.63: 459, 0.8: 477, 1.0: 482, 1.25: 484, 1.6: 494, 2.0: 531,
    2.5: 631, 3.15: 804, 4.0: 967, 5.0: 1039, 6.3: 1054, 8.0: 1036,
    10.0: 988, 12.5: 902, 16.0: 768, 20.0: 636, 25.0: 513, 31.5: 405,
    40.0: 314, 50.0: 246, 63.0: 186, 80.0: 132,
}
# The table is evaluated at the NOMINAL band frequencies: the realisation
# matches them to 0.3 % at worst, while at the exact centres 10**(k/10) the
# deviation reaches 1.4 % (80 Hz nominal vs 79.43 Hz exact, on the steep
# low-pass flank), so the tabulated factors were computed at nominal values.


def ss_response(A, B, C, D, f):
    """C (j w I - A)^-1 B + D, solved directly (no library helper)."""
    n = A.shape[0]
    return np.array([(C @ np.linalg.solve(2j * np.pi * fi * np.eye(n) - A, B)
                      + D).item() for fi in np.atleast_1d(f)])


def iso_sections_scipy():
    """The four ISO 2631-1 Annex A sections for Wk, as scipy transfer
    functions, written out from the standard's formulas with literal values."""
    w = {k: 2 * math.pi * v for k, v in
         dict(f1=0.4, f2=100.0, f3=12.5, f4=12.5, f5=2.37, f6=3.35).items()}
    q = 1 / math.sqrt(2)
    return [
        sig.TransferFunction([1, 0, 0], [1, w["f1"] / q, w["f1"] ** 2]),
        sig.TransferFunction([w["f2"] ** 2], [1, w["f2"] / q, w["f2"] ** 2]),
        sig.TransferFunction([1 / w["f3"], 1],
                             [1 / w["f4"] ** 2, 1 / (0.63 * w["f4"]), 1]),
        sig.TransferFunction([1, w["f5"] / 0.91, w["f5"] ** 2],
                             [1, w["f6"] / 0.91, w["f6"] ** 2]),
    ]


def test_gain_matches_iso_table3():
    f = np.array(list(ISO_TABLE3_WK))
    ref = np.array(list(ISO_TABLE3_WK.values())) / 1000.0
    g = np.abs(ss_response(*wk_state_space(), f))
    rel = np.abs(g / ref - 1)
    assert len(f) >= 8 and f.min() == 0.5 and f.max() == 80.0
    assert rel.max() < 0.02, dict(zip(f, rel))


def test_state_space_equals_scipy_section_product():
    f = np.logspace(np.log10(0.1), np.log10(200.0), 400)
    w = 2 * np.pi * f
    H_ref = np.ones_like(w, dtype=complex)
    for tf in iso_sections_scipy():
        H_ref *= sig.freqresp(tf, w)[1]
    H = ss_response(*wk_state_space(), f)
    np.testing.assert_allclose(H, H_ref, rtol=1e-9, atol=0)
    np.testing.assert_allclose(wk_gain(f), np.abs(H_ref), rtol=1e-9, atol=0)


def test_shapes_hurwitz_dc_gain_and_minimality():
    A, B, C, D = wk_state_space()
    assert (A.shape, B.shape, C.shape, D.shape) == (
        (N_STATES, N_STATES), (N_STATES, 1), (1, N_STATES), (1, 1))
    assert all(M.dtype == float for M in (A, B, C, D))
    lam = np.linalg.eigvals(A)
    assert lam.real.max() < 0
    assert abs((D - C @ np.linalg.solve(A, B)).item()) < 1e-12  # G(0) = 0
    assert wk_gain(0.0) == 0.0
    # PBH test: controllable and observable at every eigenvalue -> minimal.
    for l in lam:
        M = A - l * np.eye(N_STATES)
        assert np.linalg.matrix_rank(np.hstack([M, B])) == N_STATES
        assert np.linalg.matrix_rank(np.vstack([M, C])) == N_STATES


def test_custom_sections_change_the_response():
    p = WkSections(f5=2.0)
    H = ss_response(*wk_state_space(p), [3.0])
    assert abs(abs(H[0]) - wk_gain(3.0, p)) < 1e-12
    assert abs(wk_gain(3.0, p) - wk_gain(3.0)) > 1e-3


def test_casadi_function_matches_matrices():
    fn = wk_function()
    assert fn.name() == "wk" and not fn.has_free()
    assert fn.name_in() == ["x", "u"] and fn.name_out() == ["xdot", "y"]
    A, B, C, D = wk_state_space()
    rng = np.random.default_rng(0)
    for _ in range(5):
        x, u = rng.standard_normal(N_STATES), rng.standard_normal()
        out = fn(x=x, u=u)
        np.testing.assert_allclose(np.array(out["xdot"]).ravel(),
                                   A @ x + B.ravel() * u, rtol=1e-12)
        np.testing.assert_allclose(float(out["y"]), (C @ x + D.ravel() * u)
                                   .item(), rtol=1e-12)


def test_wk_gain_vectorised_shape():
    assert isinstance(wk_gain(1.0), float)
    assert wk_gain(np.ones((2, 3))).shape == (2, 3)


@pytest.mark.parametrize("name", [f.name for f in dataclasses.fields(WkSections)])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.inf, math.nan, "1", True])
def test_sections_validation(name, bad):
    with pytest.raises(ValueError, match=rf"WkSections\.{name} must be a "
                       r"finite real number > 0, got "):
        WkSections(**{name: bad})


def test_sections_frozen_and_type_checked():
    with pytest.raises(dataclasses.FrozenInstanceError, match="cannot assign"):
        WkSections().f1 = 1.0
    with pytest.raises(TypeError, match="sections must be a WkSections or "
                       "None, got"):
        wk_state_space({"f1": 0.4})


@pytest.mark.parametrize("bad", [-0.1, math.inf, math.nan, [1.0, -2.0]])
def test_wk_gain_rejects_bad_frequencies(bad):
    with pytest.raises(ValueError, match=r"f must be finite and >= 0 Hz, got"):
        wk_gain(bad)


# ISO 2631-1:1997 Table 4, weighting factor We (x 1000, rotational vibration), nominal
# one-third-octave bands 0.5 ... 80 Hz, as in public transcriptions of the table
ISO_TABLE4_WE = {
    0.5: 862, 0.63: 939, 0.8: 941, 1.0: 880, 1.25: 772, 1.6: 632, 2.0: 512, 2.5: 409,
    3.15: 323, 4.0: 253, 5.0: 202, 6.3: 160, 8.0: 125, 10.0: 100, 12.5: 80.1, 16.0: 62.5,
    20.0: 50.0, 25.0: 39.9, 31.5: 31.6, 40.0: 24.7, 50.0: 19.4, 63.0: 14.8, 80.0: 10.5,
}


def test_we_matches_iso_table4_and_the_section_product():
    from models.weighting import WE
    f = np.array(list(ISO_TABLE4_WE))
    ref = np.array(list(ISO_TABLE4_WE.values())) / 1000.0
    A, B, C, D = wk_state_space(WE)
    assert A.shape == (6, 6) and np.linalg.eigvals(A).real.max() < 0
    assert np.abs(np.abs(ss_response(A, B, C, D, f)) / ref - 1).max() < 0.02
    w = 2 * np.pi * np.logspace(-1, 2, 200)
    q = 1 / math.sqrt(2)
    w1, w2, w4 = 2 * math.pi * 0.4, 2 * math.pi * 100.0, 2 * math.pi * 1.0
    H = np.ones_like(w, dtype=complex)
    for tf in (sig.TransferFunction([1, 0, 0], [1, w1 / q, w1 ** 2]),
               sig.TransferFunction([w2 ** 2], [1, w2 / q, w2 ** 2]),
               sig.TransferFunction([1 / w4, 1], [1 / w4 ** 2, 1 / (0.63 * w4), 1])):
        H *= sig.freqresp(tf, w)[1]
    np.testing.assert_allclose(ss_response(A, B, C, D, w / (2 * np.pi)), H, rtol=1e-9)
    with pytest.raises(ValueError, match="all None"):
        WkSections(f5=None)

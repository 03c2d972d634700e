"""Design-code allowances: the formulas as printed in the codes, and their range limits."""

import numpy as np
from numpy.testing import assert_allclose

from vbi.codes import AASHTO_IM, code_amplifications, jtg_d60_impact_factor


def test_jtg_d60_formula_and_its_limits():
    assert_allclose(jtg_d60_impact_factor(4.78), 0.1767 * np.log(4.78) - 0.0157)
    assert_allclose(jtg_d60_impact_factor([1.0, 1.5, 14.0, 20.0]), [0.05, 0.0559, 0.4506, 0.45], atol=5e-5)


def test_code_amplifications_are_one_plus_allowance():
    values = code_amplifications(4.78)
    assert_allclose(values["AASHTO LRFD (IM = 33%)"], 1.0 + AASHTO_IM)
    jtg = next(v for k, v in values.items() if k.startswith("JTG"))
    assert_allclose(jtg, 1.0 + 0.1767 * np.log(4.78) - 0.0157)

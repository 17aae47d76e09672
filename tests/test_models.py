"""Parameter conversions against the values the papers print (with their sources)."""

from __future__ import annotations

import pytest

from balancecli import models


@pytest.mark.parametrize("preset, a, b, rel", [
    ("asai2009", 0.0784, 0.013, 0.03),      # 2013 table 1 (b printed to 2 digits: 0.0133)
    ("loram-mean", 0.0535, 0.0126, 0.006),  # 2013 table 2; a is 0.5 % above print
    ("loram-jr", 0.2877, 0.0149, 0.006),    # 2013 table 2; a is 0.4 % above print
])
def test_2013_dimensionless_parameters(preset, a, b, rel):
    v = models.form_values_from_physical("insperger2013", models.physical_from_preset(preset))
    assert v["a"] == pytest.approx(a, rel=rel)
    assert v["b"] == pytest.approx(b, rel=rel)


def test_2018_system_parameter_and_gains():
    """2018 section 3: a = 2.15 1/s^2 at point M, P = 20 1/s^2, D = 3.33 1/s."""
    v = models.form_values_from_physical("zhang2018", models.physical_from_preset("zhang2018"))
    assert v["a"] == pytest.approx(2.15, rel=1e-12)
    sc = models.to_scaled("physical", {**models.physical_from_preset("zhang2018"),
                                       "Kp": 1200.0, "Kd": 200.0, "Ka": 0.0})
    assert float(sc.p) / 0.2**2 == pytest.approx(20.0)
    assert float(sc.d) / 0.2 == pytest.approx(200 / 60)


def test_three_forms_agree():
    """One point given in each form gives the same scaled coefficients."""
    phys = {**models.physical_from_preset("loram-jr"), "Kp": 804.9, "Kd": 268.3, "Ka": 48.29}
    s_phys = models.to_scaled("physical", phys)
    z = {**models.form_values_from_physical("zhang2018", phys), "P": 804.9 / 53.66,
         "D": 268.3 / 53.66, "A": 48.29 / 53.66}
    i = {**models.form_values_from_physical("insperger2013", phys), "kp": float(s_phys.p),
         "kd": float(s_phys.d), "ka": float(s_phys.ka)}
    for other in (models.to_scaled("zhang2018", z), models.to_scaled("insperger2013", i)):
        for f in ("alpha", "beta", "p", "d", "ka"):
            assert float(getattr(other, f)) == pytest.approx(float(getattr(s_phys, f)), rel=1e-12)
    # 2013 table 3: the dimensionless gains 0.6, 1, 0.9 (printed to 1 digit)
    assert float(s_phys.p) == pytest.approx(0.6, abs=0.002)
    assert float(s_phys.d) == pytest.approx(1.0, abs=0.001)
    assert float(s_phys.ka) == pytest.approx(0.9, abs=0.001)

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


# -- the registry, the model key and the entry-point group ----------------------------

def test_registry_lists_the_models_and_names_the_valid_ones():
    import balancecli

    assert balancecli.models()[:4] == ["single-link", "ankle-hip", "ankle-knee-hip", "stick"]
    assert balancecli.models() == models.models()
    with pytest.raises(ValueError, match="model must be one of single-link, ankle-hip, "
                                         "ankle-knee-hip, stick"):
        balancecli.model("stik")
    with pytest.raises(ValueError, match="unknown parameter 'Kp'"):
        balancecli.model("stick", Kp=1.0)


def test_config_model_key(tmp_path):
    from click.testing import CliRunner

    from balancecli.cli import main

    cfg = tmp_path / "c.yaml"
    cfg.write_text("model: stik\nform: physical\nchart: {}\n")
    r = CliRunner().invoke(main, ["chart", str(cfg)], prog_name="balance")
    assert (r.exit_code, r.output.strip()) == (
        2, "Error: model: must be one of single-link, ankle-hip, ankle-knee-hip, stick (got "
           "'stik'); did you mean 'stick'?")
    cfg.write_text("model: stick\nform: physical\npreset: milton2016\nparameters: {Kp: 3}\n"
                   "chart: {x: {name: kp, start: 9, stop: 11, num: 5}, "
                   "y: {name: kd, start: 2, stop: 3, num: 5}}\n")
    r = CliRunner().invoke(main, ["chart", str(cfg)], prog_name="balance")
    assert r.output.strip().startswith("Error: parameters.Kp: unknown key (valid: l, g, kp, "
                                       "kd, ka, tau); did you mean 'kp'?")


def test_a_model_registered_through_an_entry_point(monkeypatch, tmp_path):
    """Another package's model (entry-point group balancecli.models) gets every analysis:
    here a stick with a viscous joint, declared in a few lines."""
    from importlib import metadata

    from click.testing import CliRunner

    from balancecli.cli import main
    from balancecli.models.base import Linear
    from balancecli.models.stick import Stick

    class DampedStick(Stick):
        name = "damped-stick"
        parameters = {**Stick.parameters, "c": models.Parameter("s-1", "damping rate", "$c$")}
        defaults = {**Stick.defaults, "c": 0.0}
        sweepable = (*Stick.sweepable, "c")

        def linear(self, v):
            lin = super().linear(v)
            return Linear(lin.a, lin.b + v.get("c", 0.0), *lin[2:])

        def rhs(self, v, geometric=True):
            f, c = super().rhs(v, geometric), v.get("c", 0.0)
            return lambda phi, dphi, u: f(phi, dphi, u) - c * dphi

    ep = metadata.EntryPoint("damped-stick", "tests:DampedStick", models.ENTRY_POINT_GROUP)
    monkeypatch.setattr(ep.__class__, "load", lambda self: DampedStick)
    original = models.metadata.entry_points

    def entry_points(**select):  # ours for the group; numba's and others' as they are
        return [ep] if select.get("group") == models.ENTRY_POINT_GROUP else original(**select)
    monkeypatch.setattr(models.metadata, "entry_points", entry_points)
    monkeypatch.delitem(models._REGISTRY, "damped-stick", raising=False)
    assert "damped-stick" in models.models()
    cfg = tmp_path / "c.yaml"
    cfg.write_text("model: damped-stick\npreset: milton2016\n"
                   "parameters: {kp: 10.2, kd: 2.5, ka: 0.1493, c: 0.5}\n"
                   "hopf: {sweep: {name: c, values: [0.0, 0.5]}}\n")
    r = CliRunner().invoke(main, ["hopf", str(cfg), "-o", str(tmp_path / "h.h5"), "-j", "1",
                                  "--no-plot"], prog_name="balance")
    assert r.exit_code == 0, r.output
    import balancecli

    plain = balancecli.model("stick", l=0.32, kp=10.2, kd=2.5, ka=0.1493, u_max=10.0).hopf()
    import h5py

    with h5py.File(tmp_path / "h.h5") as fh:
        assert fh.attrs["model"] == "damped-stick"
        assert fh["tau_c"][0] == pytest.approx(float(plain.tau_c), rel=1e-12)
        assert fh["tau_c"][1] > fh["tau_c"][0]  # damping delays the loss of stability
    models._REGISTRY.pop("damped-stick")

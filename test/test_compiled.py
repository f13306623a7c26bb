"""The compiled (C) CasADi functions give the same values and exact Jacobians as CasADi's
own evaluation, and are reused from the disk cache."""
import casadi as ca
import numpy as np

from ramp_planner.compiled import compile_function


def test_compiled_function_and_jacobian_match_casadi(tmp_path, monkeypatch):
    monkeypatch.setenv("RAMP_CACHE_DIR", str(tmp_path))
    x, y = ca.SX.sym("x", 3), ca.SX.sym("y", 2)
    out = ca.vertcat(ca.sin(x[0]) * y[1], ca.atan2(x[1], x[2]) + y[0] ** 3)
    f = ca.Function("ramp_test_f", [x, y], [out])
    fc = compile_function(f)
    assert fc is not f and len(list(tmp_path.glob("ramp_test_f_*.so"))) == 1
    rng = np.random.default_rng(5)
    for _ in range(5):
        a, b = rng.normal(size=3), rng.normal(size=2)
        assert np.allclose(np.array(fc(a, b)), np.array(f(a, b)), atol=1e-14)
        # Derivatives through the compiled function (its generated Jacobian), against
        # CasADi's AD of the symbolic function.
        mx, my = ca.MX.sym("x", 3), ca.MX.sym("y", 2)
        jc = ca.Function("jc", [mx, my], [ca.jacobian(fc(mx, my), mx)])
        js = ca.Function("js", [x, y], [ca.jacobian(f(x, y), x)])
        assert np.allclose(np.array(jc(a, b)), np.array(js(a, b)), atol=1e-12)
    again = compile_function(f)  # from the cache: no second library
    assert len(list(tmp_path.glob("*.so"))) == 1 and np.allclose(np.array(again(a, b)), np.array(f(a, b)))

"""Analysis refuses meaningless input (issue 16): ``force_sign`` is +1 or -1, tolerances are
finite and > 0; each refusal is a ValueError naming the argument and its value."""

import control
import numpy as np
import pytest

from analysis.frequency import minimal_poles, output_impedance

G = control.tf([2.0], [1.0, 3.0])  # velocity -> force of a damper behind a first-order lag


@pytest.mark.parametrize("bad", [2, 0, 0.5, -1.5, np.nan, np.inf, True, False, "1", None, [1]])
def test_force_sign_other_than_plus_or_minus_one_is_refused(bad):
    with pytest.raises(ValueError, match=r"output_impedance\(\): force_sign = .* is not allowed: "
                                         r"must be \+1 .* or -1"):
        output_impedance(G, force_sign=bad)
    with pytest.raises(ValueError, match="force_sign"):
        output_impedance(G, motion="velocity", force_sign=bad)


@pytest.mark.parametrize("sign", [1, -1, 1.0, -1.0, np.float64(-1.0), np.int64(1)])
def test_force_sign_plus_or_minus_one_scales_the_impedance(sign):
    Zv = output_impedance(G, motion="velocity", force_sign=sign)
    assert complex(control.evalfr(Zv, 0.0)) == pytest.approx(float(sign) * 2.0 / 3.0)
    Zx = output_impedance(G, motion="position", force_sign=sign)
    w = 2 * np.pi * 5.0
    assert complex(control.evalfr(Zx, 1j * w)) == \
        pytest.approx(float(sign) * 1j * w * 2.0 / (1j * w + 3.0))


@pytest.mark.parametrize("name", ["rtol", "atol"])
@pytest.mark.parametrize("bad", [0, 0.0, -1e-6, np.nan, np.inf, True, "1e-6", None])
def test_minimal_poles_tolerances_finite_and_positive(name, bad):
    with pytest.raises(ValueError, match=rf"minimal_poles\(\): {name} = .* is not allowed: must "
                                         r"be a finite number > 0"):
        minimal_poles(G, **{name: bad})


def test_minimal_poles_still_cancels_with_valid_tolerances():
    # (s + 1) / ((s + 1)(s + 4)): the pole at -1 is cancelled, -4 stays
    T = control.tf([1.0, 1.0], np.polymul([1.0, 1.0], [1.0, 4.0]))
    assert np.sort(minimal_poles(T).real) == pytest.approx([-4.0])
    assert np.sort(minimal_poles(T, rtol=1e-9, atol=1e-9).real) == pytest.approx([-4.0])


@pytest.mark.parametrize("bad", [0, -1.0, np.nan, np.inf, True, "small"])
def test_loop_transfer_tolerance_finite_and_positive(bad):
    from analysis.loop import loop_transfer
    with pytest.raises(ValueError, match=r"loop_transfer\(\): tol = .* is not allowed"):
        loop_transfer(None, at="voltage", tol=bad)  # refused before the diagram is looked at


# --- linearization points -----------------------------------------------------------------------

@pytest.fixture(scope="module")
def esea():
    from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA
    from diagrams.esea import build_esea
    return build_esea(LEAL_JUNIOR_2016_ESEA)


def test_a_nan_in_the_taylor_point_names_the_entry(esea):
    from analysis.linearization import find_equilibrium, linearize
    x = np.zeros(esea.CreateDefaultContext().num_continuous_states())
    x[3] = np.nan
    for equilibrium in ("taylor", "require"):
        with pytest.raises(ValueError, match=r"operating point: state entry 3 \(system 'arm', "
                                             r"local index 0\) = .*nan.* must be finite"):
            linearize(esea, "force_reference", "force", at={"state": x}, equilibrium=equilibrium)
    x[5] = np.inf
    with pytest.raises(ValueError, match=r"state entry 3 .*2 non-finite"):
        linearize(esea, "force_reference", "force", at={"state": x}, equilibrium="taylor")
    with pytest.raises(ValueError, match=r"at\['time'\] = nan \[s\] is not allowed"):
        linearize(esea, "force_reference", "force", at={"time": np.nan}, equilibrium="taylor")
    with pytest.raises(ValueError, match=r"input 'force_reference'.*finite"):
        linearize(esea, "force_reference", "force", at={"inputs": {"force_reference": np.nan}},
                  equilibrium="taylor")
    with pytest.raises(ValueError, match=r"find_equilibrium\(\): guess\[3\] = .*nan"):
        find_equilibrium(esea, guess=np.where(np.isfinite(x), x, np.nan))
    # a finite point still linearizes: the ESEA's open-loop force response has 7 states
    sys = linearize(esea, "force_reference", "force", at={"state": np.zeros(x.size)},
                    equilibrium="taylor")
    assert sys.A.shape == (x.size, x.size) and np.all(np.isfinite(sys.A))


@pytest.mark.parametrize("bad", [0, -1e-6, np.nan, np.inf, True, "1e-6"])
def test_linearize_and_find_equilibrium_tolerances_finite_and_positive(esea, bad):
    from analysis.linearization import find_equilibrium, linearize
    with pytest.raises(ValueError, match=r"linearize\(\): tol = .* is not allowed: must be a "
                                         r"finite number > 0"):
        linearize(esea, "force_reference", "force", tol=bad)
    with pytest.raises(ValueError, match=r"find_equilibrium\(\): tol = .* is not allowed"):
        find_equilibrium(esea, tol=bad)
    with pytest.raises(ValueError, match=r"find_equilibrium\(\): residual_tol = .* is not allowed"):
        find_equilibrium(esea, residual_tol=bad)

"""Frequency metrics refuse an unstable system instead of returning a number (issue 16: the
bandwidth of an unstable ESEA loop used to come out as 382.6 Hz)."""

import control
import pytest

from analysis.frequency import bandwidth


def test_bandwidth_of_a_stable_first_order_lag_is_its_corner():
    # |1/(s/a + 1)| = 1/sqrt(2) at w = a: the -3.0103 dB point
    assert bandwidth(control.tf([1], [1 / 20.0, 1]), drop_db=3.0103) == pytest.approx(
        20.0 / (2 * 3.141592653589793), rel=1e-4)


@pytest.mark.parametrize("g", [control.tf([1], [1, -1]),                 # pole at +1 1/s
                               control.tf([400], [1, -2, 400]),          # growing oscillation
                               control.tf([0.5], [1, -1.5], 0.01)])      # |z| = 1.5, discrete
def test_bandwidth_of_an_unstable_system_raises(g):
    with pytest.raises(ValueError, match="unstable"):
        bandwidth(g)


def test_a_pole_on_the_boundary_is_allowed():
    # an undamped resonance is not unstable: |G| = 100/|100 - w^2| falls 3 dB below its DC gain
    # above the resonance, at w^2 = 100 + 100 * 10^(3/20)
    import math
    w = math.sqrt(100 + 100 * 10 ** (3 / 20))
    assert bandwidth(control.tf([100], [1, 0, 100])) == pytest.approx(w / (2 * math.pi), rel=1e-4)

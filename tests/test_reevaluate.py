"""The re-evaluation's input: one element of travel per sample, checked from the recorded arc lengths."""

import numpy as np
import pytest

from contact.errors import InputError
from contact.reevaluate import SAMPLE_FIELDS, ReevaluationSettings, check_travel, reevaluate_sequence

ELEMENT = 1e-3


def test_whole_elements_of_travel_pass_and_gaps_count_their_elements():
    s = 195.0 + ELEMENT * np.array([0, 1, 2, 4, 5, 8]) + np.array([0, 2e-6, -3e-6, 1e-6, 0, 5e-6])
    np.testing.assert_array_equal(check_travel(s, ELEMENT), [1, 1, 2, 1, 3])


@pytest.mark.parametrize("travel", [0.911e-3, 0.98e-3, 1.02e-3, 1.5e-3, 0.0, -1e-3])
def test_a_travel_that_is_not_whole_elements_is_refused(travel):
    # 0.911 mm per sample: the reference car coasting at 27.3 km/h, sampled every 1.2e-4 s
    s = 195.0 + np.cumsum(np.r_[0.0, np.full(5, ELEMENT), travel, np.full(5, ELEMENT)])
    with pytest.raises(InputError, match="not a whole number of 1 mm elements within 1%"):
        check_travel(s, ELEMENT)


def test_the_kalker_sequence_refuses_samples_that_are_not_one_element_apart():
    settings = ReevaluationSettings(element_size=ELEMENT, half_length=0.012, half_width=0.018,
                                    shear_modulus=8.2e10, poisson_ratio=0.28, friction=0.6,
                                    nominal_radius=0.4125, inclination=0.025, tolerance=1e-6, spin_offset=0.0)
    n = 50
    samples = {k: np.zeros(n) for k in SAMPLE_FIELDS}
    samples["s"] = 195.0 + 0.911e-3 * np.arange(n)
    samples["contact_x"] = samples["s"].copy()
    samples["normal_force"][:] = 5e4
    with pytest.raises(InputError, match="once per element of travel"):
        reevaluate_sequence(samples, None, None, settings, lambda *a: None)
    del samples["s"]
    with pytest.raises(InputError, match="lack s"):
        reevaluate_sequence(samples, None, None, settings, lambda *a: None)


def test_the_re_evaluation_places_the_wheel_relative_to_its_rolled_rail():
    """The recorder keeps the wheel's roll against the track and the rail's roll on its pad; the contact
    problem handed to the Kalker solver takes the wheel's roll relative to its rail (older histories have no
    rail roll and keep theirs)."""
    import pandas as pd

    from corrsim.run.reevaluation import one_contact_per_sample

    rows = pd.DataFrame({"t": [0.0, 0.0, 1e-4], "normal_force": [30e3, 10e3, 40e3], "rail_u": [0.004, -0.03, 0.005],
                         "roll": [2e-3, 2e-3, 1e-3], "rail_roll": [5e-4, 5e-4, -2e-4], "yaw": [0.0, 0.0, 0.0]})
    out = one_contact_per_sample(rows, ("roll", "yaw", "rail_u"))
    np.testing.assert_allclose(out["roll"], [1.5e-3, 1.2e-3])
    np.testing.assert_allclose(out["normal_force"], [40e3, 40e3])
    old = one_contact_per_sample(rows.drop(columns="rail_roll"), ("roll", "yaw", "rail_u"))
    np.testing.assert_allclose(old["roll"], [2e-3, 1e-3])

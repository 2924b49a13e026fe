"""CC1200 -> WUR link budget (FWF Sec. 4.1)."""

import math

import pytest

from uwbloc.hardware.wakeup_radio import WakeUpLink, free_space_path_loss_db


def test_free_space_numbers_of_the_notes():
    link = WakeUpLink()
    free = 14.0 - 2.3 - 2.3 - free_space_path_loss_db(35.0, 868e6)
    assert free == pytest.approx(-52.7, abs=0.05)  # free space at 35 m
    assert link.extra_loss_db == pytest.approx(2.3, abs=0.05)  # the paper's 35 m implies it
    # Free-space limit at -55 dBm: 45.6 m.
    assert 14 - 4.6 - free_space_path_loss_db(45.6, 868e6) == pytest.approx(-55.0, abs=0.05)


def test_range_is_35_m():
    link = WakeUpLink()
    assert link.reaches(34.9)
    assert not link.reaches(35.1)
    assert link.received_power_dbm(35.0) == pytest.approx(-55.0, abs=1e-9)


def test_shadowing_spreads_the_range_and_is_seeded():
    import numpy as np

    link = WakeUpLink(shadowing_sigma_db=6.0)
    rng = np.random.default_rng(3)
    inside = np.mean([link.reaches(30.0, rng=rng) for _ in range(2000)])
    beyond = np.mean([link.reaches(40.0, rng=rng) for _ in range(2000)])
    # 30 m: 1.3 dB of margin -> mostly heard; 40 m: 1.2 dB short -> sometimes heard.
    # P(N(0, 6 dB) >= -1.3 dB) = 0.59 and P(>= +1.2 dB) = 0.42; 2000 draws: +-0.035 at 3 sigma.
    assert inside == pytest.approx(0.59, abs=0.05) and beyond == pytest.approx(0.42, abs=0.05)
    first, second = np.random.default_rng(4), np.random.default_rng(4)
    assert [link.reaches(33.0, rng=first) for _ in range(50)] == [
        link.reaches(33.0, rng=second) for _ in range(50)
    ]
    assert WakeUpLink().reaches(34.9, rng=rng)  # no shadowing: the hard 35 m threshold


def test_dipole_pattern_has_a_null_overhead():
    import math

    dipole = WakeUpLink(antenna_pattern="dipole")
    assert dipole.pattern_gain_db(0.0) == pytest.approx(0.0)
    assert dipole.pattern_gain_db(math.pi / 2) == pytest.approx(-60.0)  # floored null, both ends
    assert not dipole.reaches(16.0, elevation_rad=math.radians(70.0))  # drone almost overhead
    assert WakeUpLink().reaches(16.0, elevation_rad=math.radians(70.0))
    with pytest.raises(ValueError, match="`antenna_pattern`"):
        WakeUpLink(antenna_pattern="yagi")
    with pytest.raises(ValueError, match="`shadowing_sigma_db`"):
        WakeUpLink(shadowing_sigma_db=-1.0)


def test_ground_reach_isotropic_is_the_range_circle_and_dipole_a_ring():
    iso = WakeUpLink()
    assert iso.ground_reach_m(15.0) == (0.0, pytest.approx(math.sqrt(35.0**2 - 15.0**2)))
    dipole = WakeUpLink(antenna_pattern="dipole")
    inner, outer = dipole.ground_reach_m(5.0)
    assert 0.0 < inner < outer < iso.ground_reach_m(5.0)[1]
    for ground in (inner + 0.1, 0.5 * (inner + outer), outer - 0.1):
        elevation = math.atan2(5.0, ground)
        assert dipole.reaches(math.hypot(ground, 5.0), elevation)
    assert not dipole.reaches(math.hypot(inner - 0.5, 5.0), math.atan2(5.0, inner - 0.5))
    # At the paper's 15 m no ground distance reaches through the dipoles' pattern.
    assert dipole.ground_reach_m(15.0) is None
    assert iso.ground_reach_m(35.0) is None

"""The Wilson score interval behind eval.py's "95% CI" column and the exact McNemar test behind
bench/paired_success.py, against hand-computed cases."""
import pytest

from pushjax.evaluation.stats import mcnemar_exact, wilson_interval


def test_wilson_interval_matches_a_hand_computed_case():
    # 45 of 50: p = 0.9, z^2/n = 0.076832; centre 0.938416 / 1.076832, half 1.96 * 0.046735 / 1.076832
    lo, hi = wilson_interval(45, 50)
    assert lo == pytest.approx(0.7864, abs=5e-4) and hi == pytest.approx(0.9565, abs=5e-4)


def test_wilson_interval_stays_inside_zero_one_at_the_edges():
    lo, hi = wilson_interval(50, 50)
    assert hi == pytest.approx(1.0) and lo == pytest.approx(0.9287, abs=5e-4)   # 50 of 50 still allows 0.93
    lo, hi = wilson_interval(0, 50)
    assert lo == pytest.approx(0.0, abs=1e-12) and hi == pytest.approx(0.0713, abs=5e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_wilson_interval_narrows_with_more_episodes():
    small, large = wilson_interval(19, 20), wilson_interval(190, 200)
    assert small[0] < large[0] < 0.95 < large[1] < small[1]


def test_wilson_interval_refuses_more_successes_than_trials():
    with pytest.raises(ValueError, match="successes must be in"):
        wilson_interval(51, 50)


def test_mcnemar_is_one_without_discordant_episodes():
    assert mcnemar_exact(0, 0) == 1.0


def test_mcnemar_matches_a_hand_computed_binomial_tail():
    # 1 vs 6 discordant: 2 * (C(7,0) + C(7,1)) / 2^7 = 16 / 128
    assert mcnemar_exact(1, 6) == pytest.approx(0.125)
    assert mcnemar_exact(6, 1) == pytest.approx(0.125)


def test_mcnemar_is_capped_at_one_for_a_balanced_split():
    assert mcnemar_exact(5, 5) == 1.0


def test_mcnemar_rejects_negative_counts():
    with pytest.raises(ValueError):
        mcnemar_exact(-1, 3)

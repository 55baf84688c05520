from demoflow.eval.results import ResultRow, markdown_table, steps_to_fraction


def _curve(returns):
    return [{"env_steps": 100 * (k + 1), "true_return": r} for k, r in enumerate(returns)]


def test_steps_to_fraction_uses_a_trailing_window():
    curve = _curve([0.0] * 5 + [100.0] * 20)
    # the mean of the last 10 first reaches 95 once 10 of them are 100 (episode 15, step 1500)
    assert steps_to_fraction(curve, 95.0, window=10) == 1500
    assert steps_to_fraction(curve, 50.0, window=10) == 1000
    assert steps_to_fraction(_curve([1.0] * 30), 95.0) is None
    assert steps_to_fraction(_curve([100.0] * 5), 95.0) is None  # fewer episodes than the window


def test_markdown_table_reports_mean_std_and_percent_of_demo():
    row = ResultRow("InvertedPendulum-v5", "gail", "env", [1000.0, 800.0, 600.0], 1000.0, [5000, None, 9000], 100_000, [0, 1, 2])
    table = markdown_table([row])
    assert "| InvertedPendulum-v5 | gail | env | 800.0 ± 163.3 | 80.0 % | 5,000, —, 9,000 | 100,000 | 0, 1, 2 |" in table

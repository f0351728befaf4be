"""scripts/fall_rates.py's tables, from made-up episode summaries (no physics)."""

from script_modules import load_script

fall_rates = load_script("scripts/fall_rates.py")


def summary(terrain, outcome):
    return {"terrain": terrain, "speed_mps": 0.04, "outcome": outcome, "rough_steps": 10,
            "fell_in_window": outcome == "fall"}


def test_box_heights_are_pooled_only_when_more_than_one_ran(capsys):
    fall_rates.print_tables([summary("paper cushions", "fall")], [fall_rates.CUSHIONS], [0.04], 12)
    assert "all boxes" not in capsys.readouterr().out
    episodes = [summary("2-5 mm", "fall"), summary("4-8 mm", "goal")]
    fall_rates.print_tables(episodes, ["2-5 mm", "4-8 mm"], [0.04], 12)
    pooled = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| all boxes")]
    assert pooled == ["| all boxes | 5.0 [0.1, 27.9] per 100 of 20; 1/2 in 12 |"]

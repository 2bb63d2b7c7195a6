"""The signals of a leader and of a follower of the paper's Table 1 (tests' helper)."""

from pathlib import Path

from cosim_formation.scenario.kinds import signal_names
from cosim_formation.scenario.loader import read_toml, validate

TABLE1 = Path(__file__).resolve().parents[1] / "scenarios" / "paper-table1.toml"
_SCENARIO = validate(read_toml(TABLE1), source=TABLE1.name)
#: every signal of Table 1's leader and of a follower without delay compensation
LEADER_SIGNALS = signal_names(_SCENARIO, _SCENARIO.leader)
FOLLOWER_SIGNALS = signal_names(_SCENARIO, _SCENARIO.followers[0])

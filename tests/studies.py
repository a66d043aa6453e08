"""Study configurations shared by the tests (plain text, read as TOML)."""

# the short rigid study: a 0.3 m section run in from 182 m, one process; about 15 s per iteration
SMALL = """
[study]
flexible = false
[section]
start = 190.0
length = 0.3
run_in_start = 182.0
margin = 0.2
[mesh]
ramp_length = 0.05
transition_length = 0.5
[contact]
workers = 1
"""

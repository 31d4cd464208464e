"""Campaigns: a committed list of the toolkit's commands (runs, the paper, the benchmark, tables) that one command
runs in order and resumes anywhere, on any machine (`mjx-khepera campaign FILE.yaml`).

`plan` reads and checks a campaign file, `estimate` says how long each step takes from the rates measured, and
`execute` runs the steps, each in a process of its own, keeping their state in the campaign's campaign.json.
"""

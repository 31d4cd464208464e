"""Studies of finished runs: each script reads a run's folder (config.json, genomes.npz) named on its command line
and prints a Markdown table; `python -m analysis.NAME --help` for its flags."""

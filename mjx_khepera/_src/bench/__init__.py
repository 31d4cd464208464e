"""The throughput benchmark (`mjx-khepera bench`): MJX against the CPU version of the same arena."""

# The largest batch the benchmark takes: 10^6 worlds hold several GB of MJX state; larger asks are refused before
# anything is allocated (the benchmark's batches went to 100 000).
MAX_BATCH = 1_000_000

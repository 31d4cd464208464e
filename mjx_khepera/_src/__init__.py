"""The toolkit's inside: every module behind the public face (`mjx_khepera`'s `__all__`). Importable, documented,
and free to change between versions; code outside the toolkit imports `mjx_khepera` and `pde` instead. The layers,
bottom up, each importing only its own and those below: config -> sim -> tasks -> control -> episode ->
evolution, cpu -> reporting -> experiment -> bench, campaign -> cli (the commands)."""

"""Controllers: the paper's masked feed-forward network (`network`) and hand-wired Braitenberg vehicles in it."""

"""Running an experiment: load and check a config (`loading`), evolve, test and write everything (`pipeline`),
the paper's tests (`assess`), the files of a run (`records`) and replaying one (`replay`)."""

from mjx_khepera._src.experiment.load import check, load_experiment

__all__ = ["check", "load_experiment"]

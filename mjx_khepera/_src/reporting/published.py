"""The paper's published results (Chin & Teo 2008, Tables 2-8), for side-by-side reports."""

from __future__ import annotations

# Tables 2 and 3: global Pareto solutions, (fitness score, hidden neurons).
GLOBAL_FRONT = {
    "phototaxis": [(52.75, 1), (57.52, 3)],
    "rf_localization": [(151.81, 1), (235.58, 2), (244.92, 5)],
}

# Tables 4 and 5: per repeated run, (average success rate %, average time taken s); then the average row.
TESTS = {
    "phototaxis": [
        (100, 22.57),
        (100, 24.57),
        (100, 21.55),
        (74.07, 28.55),
        (97.53, 29.67),
        (100, 22.16),
        (100, 23.17),
        (100, 23.15),
        (87.65, 27.35),
        (100, 23.57),
    ],
    "rf_localization": [
        (86.67, 18.67),
        (100, 19.27),
        (100, 9.87),
        (43.33, 38.67),
        (37.67, 41.57),
        (100, 9.97),
        (100, 20.01),
        (100, 13.57),
        (89.67, 18.67),
        (100, 16.42),
    ],
}
TESTS_AVERAGE = {"phototaxis": (95.93, 24.63), "rf_localization": (85.73, 20.67)}

# Tables 6-8 (RF-localization only in the paper): (average success rate %, average time taken s).
START_POSITIONS = {
    "TL": (42.22, 41.16),
    "TR": (96.67, 12.79),
    "BL": (63.33, 30.06),
    "BR": (71.11, 25.04),
    "CO": (85.56, 18.56),
}
OBSTACLES = {
    "original": (51.11, 35.42),
    "X+0.05": (50.56, 35.34),
    "X-0.05": (50.55, 35.25),
    "Z+0.05": (67.78, 26.89),
    "Z-0.05": (34.45, 42.91),
}
MOVING_SOURCE = {
    "TL": (67.67, 35.93),
    "TR": (31.11, 109.62),
    "BR": (44.44, 168.74),
    "BL": (23.33, 233.49),
    "CO": (31.11, 290.36),
}
ROBUSTNESS = {"start_positions": START_POSITIONS, "obstacles": OBSTACLES, "moving_source": MOVING_SOURCE}
ROBUSTNESS_BEHAVIOURS = ("rf_localization",)

# Episodes behind each rate, read from the rates themselves (the paper states none): Table 4's are multiples of
# 1/81 or 1/27 (74.07 = 60/81, 97.53 = 79/81, 87.65 = 71/81), i.e. 27 or 9 controllers tested 3 times a run;
# Table 5's of 1/30 (86.67 = 26/30, 43.33 = 13/30), 10 controllers 3 times; Table 6's of 1/90 (42.22 = 38/90).
TEST_DENOMINATORS = {"phototaxis": (81, 27), "rf_localization": (30,)}

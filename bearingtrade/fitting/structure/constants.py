"""Thresholds of the residual-structure tests, in one place (each says what it bounds)."""

#: Columns with at most this many distinct values are grouped by value (Kruskal-Wallis),
#: and get one dummy per level as main effect in the interaction test; others are binned.
DISCRETE_LEVELS = 10
#: Kruskal-Wallis quantile bins for a column with more distinct values (as in the first release).
KRUSKAL_BINS = 10
#: Serial test: a sweep must hold this many distinct values of the ordering column to count.
SWEEP_MIN_POINTS = 3
#: Serial test: fewest lag-1 pairs, and fewest degrees of freedom, for a p-value to be given.
SERIAL_MIN_PAIRS = 10
SERIAL_MIN_DOF = 8
#: Periodogram: fewest distinct angles and fewest degrees of freedom of the null model.
PERIODOGRAM_MIN_ANGLES = 6
PERIODOGRAM_MIN_DOF = 6
#: Fewest cycles of a period inside the angle span for it to be claimed ("about two": a ripple twice per
#: turn sampled from 5 to 360 deg has 1.97; the search starts there).
PERIODOGRAM_MIN_CYCLES = 1.8
#: Below this many cycles in the span a period must also repeat (the same sinusoid on both halves of the span).
PERIODOGRAM_CHECK_CYCLES = 4.0
#: Degree of the smooth trend in the angle removed (with the sweep offsets) before the periodogram.
PERIODOGRAM_TREND_DEGREE = 2
#: Periodogram frequency grid: samples per peak width 1/span (5, the default of the frequency
#: heuristic of VanderPlas 2018), and the most angle bins used to evaluate it with FFTs.
OVERSAMPLING = 5
MAX_ANGLE_BINS = 2**16
#: Interaction test: columns with more distinct values are reduced to this many quantile bins
#: (each row takes its bin's mean value), so the cost is O(rows) whatever the row count.
INTERACTION_LEVELS = 50
#: Interaction test: fewest residual degrees of freedom of the full model.
INTERACTION_MIN_DOF = 4
#: Residuals whose range is below this fraction of their largest magnitude are constant.
CONSTANT_RTOL = 1e-12
#: 1.4826 x MAD estimates the standard deviation of Gaussian noise.
MAD_TO_SD = 1.482602218505602
#: Cap for statistics that a noise-free structure makes unbounded (JSON has no inf).
STATISTIC_CAP = 1e300

TESTS = ("kruskal", "serial", "periodogram", "interaction")

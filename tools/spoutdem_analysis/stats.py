"""Standard errors of the means the tools quote."""
import math


def mean_standard_error(series):
    """Standard error of the mean of a correlated series, and its integrated autocorrelation time
    in samples: sd sqrt(tau / n), tau = 1 + 2 sum rho(lag) summed up to the first negative rho (a
    slugging or spouting bed's series are correlated over many snapshots, so sd / sqrt(n) would
    understate it); nan for fewer than 4 values."""
    import numpy as np
    x = np.asarray(series, dtype=float)
    n = len(x)
    if n < 4:
        return float("nan"), float("nan")
    d = x - x.mean()
    var = float(np.dot(d, d))
    if var == 0.0:
        return 0.0, 1.0
    tau = 1.0
    for lag in range(1, n // 2):
        rho = float(np.dot(d[:-lag], d[lag:])) / var
        if rho < 0.0:
            break
        tau += 2.0 * rho
    return float(x.std() * np.sqrt(tau / n)), tau


def mean_se(values):
    """(mean, standard error of the mean) of independent samples, in plain Python: (nan, nan)
    without values, the standard error nan with one."""
    n = len(values)
    if n == 0:
        return float("nan"), float("nan")
    m = sum(values) / n
    if n < 2:
        return m, float("nan")
    var = sum((v - m) ** 2 for v in values) / (n - 1)
    return m, math.sqrt(var / n)

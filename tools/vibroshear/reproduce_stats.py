"""The small statistics under the verdicts of vibroshear.reproduce, without scipy: the
chi^2 survival function, the weighted fits mu = c/u and y = a + b x, and the dip test
and Sarle's coefficient of an H histogram's bimodality.
"""

import math

import numpy as np

def chi2_sf(chi2, dof):
    """P(X > chi2) for X chi^2-distributed with dof degrees of freedom: the regularized
    upper incomplete gamma function Q(dof/2, chi2/2) (series or continued fraction, as
    in Numerical Recipes), so that no scipy is needed."""
    a, x = 0.5 * dof, 0.5 * chi2
    if x <= 0:
        return 1.0
    lg = math.lgamma(a)
    if x < a + 1:
        term = total = 1.0 / a
        ap = a
        for _ in range(500):
            ap += 1
            term *= x / ap
            total += term
            if abs(term) < abs(total) * 1e-15:
                break
        return max(0.0, 1.0 - total * math.exp(-x + a * math.log(x) - lg))
    b = x + 1 - a
    c, d = 1e300, 1 / b
    h = d
    for i in range(1, 500):
        an = -i * (i - a)
        b += 2
        d = an * d + b
        d = 1e-300 if abs(d) < 1e-300 else d
        c = b + an / c
        c = 1e-300 if abs(c) < 1e-300 else c
        d = 1 / d
        h *= d * c
        if abs(d * c - 1) < 1e-15:
            break
    return math.exp(-x + a * math.log(x) - lg) * h


def fit_c_over_u(u, mu, err):
    """Weighted least squares of mu = c/u (weights 1/err^2): c, its error (scaled by
    sqrt(chi2/dof) when that exceeds 1), chi^2/dof, the rms of ln(mu u / c)."""
    w = 1.0 / err ** 2
    s = np.sum(w / u ** 2)
    c = float(np.sum(w * mu / u) / s)
    chi2 = float(np.sum(w * (mu - c / u) ** 2))
    dof = len(u) - 1
    red = chi2 / dof if dof > 0 else float("nan")
    c_err = 1.0 / math.sqrt(s) * (math.sqrt(red) if dof > 0 and red > 1 else 1.0)
    rms = float(np.sqrt(np.mean(np.log(mu * u / c) ** 2)))
    return dict(c=c, err=c_err, chi2_dof=red, dof=dof, rms_log=rms, n=len(u))


def weighted_line(x, y, err):
    """Weighted fit y = a + b x: (b, its error scaled by sqrt(chi2/dof) when > 1, chi2/dof)."""
    w = 1.0 / err ** 2
    S, Sx, Sy = w.sum(), (w * x).sum(), (w * y).sum()
    Sxx, Sxy = (w * x * x).sum(), (w * x * y).sum()
    det = S * Sxx - Sx ** 2
    b = (S * Sxy - Sx * Sy) / det
    a = (Sxx * Sy - Sx * Sxy) / det
    dof = len(x) - 2
    chi2 = float(np.sum(w * (y - a - b * x) ** 2))
    red = chi2 / dof if dof > 0 else float("nan")
    b_err = math.sqrt(S / det) * (math.sqrt(red) if dof > 0 and red > 1 else 1.0)
    return b, b_err, red


# ----------------------------------------------------------------------------------
# Bimodality of an H histogram
# ----------------------------------------------------------------------------------

def bimodality(counts, rules):
    """The dip test of `rules` on histogram counts: returns (bimodal, detail dict with the
    two maxima, the dip, the smaller side's mass). Counts are smoothed by a 3-bin moving
    sum, so that a one-bin wiggle is no mode; the Poisson error of the smoothed counts
    understates the noise of autocorrelated samples, hence 3 sigmas by default."""
    counts = np.asarray(counts, dtype=float)
    total = counts.sum()
    if total <= 0 or len(counts) < 5:
        return False, dict(reason="no samples")
    c = np.convolve(counts, np.ones(3), mode="same")
    padded = np.concatenate([[-1.0], c, [-1.0]])
    maxima = [i for i in range(len(c)) if padded[i + 1] > padded[i] and padded[i + 1] >= padded[i + 2]]
    top = int(np.argmax(c))
    best = None
    for m in maxima:
        if m == top:
            continue
        a, b = sorted((m, top))
        d = a + int(np.argmin(c[a:b + 1]))
        dip, small = c[d], c[m]
        side = counts[:d].sum() + 0.5 * counts[d] if m < top else counts[d + 1:].sum() + 0.5 * counts[d]
        ok = (dip <= rules.dip_fraction * small
              and small - dip > rules.dip_sigmas * math.sqrt(small + dip)
              and side >= rules.mode_mass * total and total - side >= rules.mode_mass * total)
        if ok and (best is None or small > best["small"]):
            best = dict(top=top, second=m, dip=float(dip), small=float(small), mass=float(side / total))
    return best is not None, best or {}


def sarle_coefficient(counts, centres):
    """Sarle's bimodality coefficient (g^2 + 1) / (k + 3 (n-1)^2 / ((n-2)(n-3))) of the
    binned samples (g skewness, k excess kurtosis); above 5/9 suggests bimodality.
    Reported beside the dip test, not used for the verdict."""
    w = np.asarray(counts, dtype=float)
    n = w.sum()
    if n < 4:
        return float("nan")
    m = np.sum(w * centres) / n
    d = centres - m
    m2, m3, m4 = (np.sum(w * d ** k) / n for k in (2, 3, 4))
    if m2 <= 0:
        return float("nan")
    g, k = m3 / m2 ** 1.5, m4 / m2 ** 2 - 3
    return float((g ** 2 + 1) / (k + 3 * (n - 1) ** 2 / ((n - 2) * (n - 3))))

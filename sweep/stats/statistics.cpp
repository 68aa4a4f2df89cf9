// Statistics of autocorrelated time series: the samples of mu(t) and H(t) of one
// production window are correlated over many sample intervals, so their error bars
// come from a stationary block bootstrap whose mean block length is chosen from the
// data, and steady state is tested by a trend whose error accounts for the correlation.
#include "sweep/stats/statistics.hpp"

#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace vibroshear {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// Every statistic here is meaningless on NaN or infinite samples: a job that produced
// them has failed, and must not reach the statistics.
void require_finite(std::span<const double> x, const char* what) {
    for (std::size_t i = 0; i < x.size(); ++i) {
        if (!std::isfinite(x[i])) {
            std::ostringstream msg;
            msg << what << ": sample " << i << " is " << x[i] << " (not finite)";
            throw std::invalid_argument(msg.str());
        }
    }
}

bool is_constant(std::span<const double> x) {
    return std::all_of(x.begin(), x.end(), [&](double v) { return v == x[0]; });
}

std::vector<double> centred(std::span<const double> x) {
    const double m = mean(x);
    std::vector<double> d(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) d[i] = x[i] - m;
    return d;
}

// Biased sample autocovariance at lag k of a centred series: (1/n) sum_t d_t d_{t+k}.
// The 1/n normalisation keeps the estimated autocovariance sequence positive definite.
double autocovariance(const std::vector<double>& d, std::size_t k) {
    double s = 0;
    for (std::size_t t = 0; t + k < d.size(); ++t) s += d[t] * d[t + k];
    return s / static_cast<double>(d.size());
}

// Flat-top lag window of Politis & Romano (1995), as in Politis & White (2004):
// lambda(s) = 1 for |s| <= 1/2, 2 (1 - |s|) for 1/2 < |s| <= 1, 0 beyond.
double flat_top(double s) {
    const double a = std::abs(s);
    if (a <= 0.5) return 1.0;
    if (a <= 1.0) return 2.0 * (1.0 - a);
    return 0.0;
}

// Sample quantile by linear interpolation between order statistics (Hyndman & Fan
// type 7, the default of R and numpy): h = (B - 1) q, x_(floor h) + frac(h) (next - it).
double quantile_sorted(const std::vector<double>& sorted, double q) {
    const double h = static_cast<double>(sorted.size() - 1) * q;
    const auto lo = static_cast<std::size_t>(std::floor(h));
    const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
    return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

}  // namespace

// ---------------------------------------------------------------------------------
// random numbers

std::uint64_t derive_seed(std::uint64_t base, std::uint64_t stream) {
    std::uint64_t s = base;
    const std::uint64_t mixed = splitmix64(s);
    s = mixed ^ (stream * 0xd1b54a32d192ed03ULL);
    return splitmix64(s);
}

// ---------------------------------------------------------------------------------
// moments

double mean(std::span<const double> x) {
    if (x.empty()) return nan;
    double s = 0;
    for (double v : x) s += v;
    return s / static_cast<double>(x.size());
}

double standard_deviation(std::span<const double> x) {
    if (x.size() < 2) return nan;
    const double m = mean(x);
    double s = 0;
    for (double v : x) s += (v - m) * (v - m);
    return std::sqrt(s / static_cast<double>(x.size() - 1));
}

// ---------------------------------------------------------------------------------
// autocorrelation

// tau_int(W) = 1/2 + sum_{k=1}^{W} rho(k), rho(k) = C(k)/C(0) from the biased
// autocovariance. Sokal's automatic window: the smallest W with W >= c tau_int(W),
// c = 5, which balances the bias of cutting the sum against the noise of the tail.
// If no window up to n - 1 qualifies, the whole sum is returned. A constant series
// has no fluctuation to correlate: tau_int = 1/2 (uncorrelated) by convention.
// The estimate is floored at 0: a variance of the mean cannot be negative.
double integrated_autocorrelation_time(std::span<const double> x) {
    require_finite(x, "integrated_autocorrelation_time");
    constexpr double c = 5.0;
    if (x.size() < 2 || is_constant(x)) return 0.5;
    const std::vector<double> d = centred(x);
    const double c0 = autocovariance(d, 0);
    if (!(c0 > 0)) return 0.5;
    double tau = 0.5;
    for (std::size_t w = 1; w < d.size(); ++w) {
        tau += autocovariance(d, w) / c0;
        if (static_cast<double>(w) >= c * tau) break;
    }
    return std::max(tau, 0.0);
}

// Politis & White (2004), corrected by Patton, Politis & White (2009):
//   rho(k), gamma(k): sample autocorrelation / autocovariance (1/n normalisation);
//   m-hat: the smallest m such that |rho(m + j)| < c sqrt(log10(n)/n) for
//          j = 1..K_N, with c = 2 and K_N = max(5, ceil(sqrt(log10 n)));
//          lags searched up to m_max = ceil(sqrt n) + K_N; if no such run of
//          insignificant correlations exists, m-hat = the largest significant lag;
//   M = min(2 m-hat, m_max);
//   G    = sum_{|k|<=M} lambda(k/M) |k| gamma(k)          (lambda: flat-top window)
//   g(0) = sum_{|k|<=M} lambda(k/M) gamma(k)              (long-run variance)
//   D_SB = 2 g(0)^2                                        (the 2009 correction)
//   b_opt = (2 G^2 / D_SB)^(1/3) n^(1/3), clamped to [1, n/2].
// M = 0 (no significant correlation) means b_opt = 1: the i.i.d. bootstrap; so does a
// series of fewer than 4 samples or a constant one (nothing to estimate from).
// b_opt is finally rounded to a multiple of 1/64 sample, so that a last-bit difference
// in a maths library's cbrt or log10 cannot change the resampling of another machine.
double optimal_block_length(std::span<const double> x) {
    require_finite(x, "optimal_block_length");
    const std::size_t n = x.size();
    if (n < 4 || is_constant(x)) return 1.0;
    const double nd = static_cast<double>(n);
    const double upper = nd / 2.0;

    const auto k_n = std::max<std::size_t>(5, static_cast<std::size_t>(std::ceil(std::sqrt(std::log10(nd)))));
    const std::size_t m_max = std::min(static_cast<std::size_t>(std::ceil(std::sqrt(nd))) + k_n, n - 1);
    const double threshold = 2.0 * std::sqrt(std::log10(nd) / nd);

    const std::vector<double> d = centred(x);
    std::vector<double> gamma(m_max + 1);
    for (std::size_t k = 0; k <= m_max; ++k) gamma[k] = autocovariance(d, k);
    if (!(gamma[0] > 0)) return 1.0;
    auto significant = [&](std::size_t k) { return std::abs(gamma[k] / gamma[0]) >= threshold; };

    std::size_t m_hat = 0;
    bool found = false;
    for (std::size_t m = 0; m + k_n <= m_max && !found; ++m) {
        bool all_small = true;
        for (std::size_t j = 1; j <= k_n && all_small; ++j) all_small = !significant(m + j);
        if (all_small) {
            m_hat = m;
            found = true;
        }
    }
    if (!found) {
        for (std::size_t k = 1; k <= m_max; ++k)
            if (significant(k)) m_hat = k;
    }
    const std::size_t M = std::min(2 * m_hat, m_max);
    if (M == 0) return 1.0;

    const double Md = static_cast<double>(M);
    double G = 0, g0 = gamma[0];
    for (std::size_t k = 1; k <= M; ++k) {
        const double kd = static_cast<double>(k);
        const double lam = flat_top(kd / Md);
        G += 2.0 * lam * kd * gamma[k];
        g0 += 2.0 * lam * gamma[k];
    }
    const double D_sb = 2.0 * g0 * g0;
    double b;
    if (D_sb > 0)
        b = std::cbrt(2.0 * G * G / D_sb) * std::cbrt(nd);
    else  // long-run variance estimated as zero: correlations cancel, no blocks needed
        b = 1.0;
    b = std::clamp(b, 1.0, std::max(1.0, upper));
    b = std::round(b * 64.0) / 64.0;
    return std::clamp(b, 1.0, std::max(1.0, upper));
}

// ---------------------------------------------------------------------------------
// bootstrap

// Stationary bootstrap (Politis & Romano 1994): a resampled series is a chain of
// blocks of the original, read circularly (after the last sample comes the first);
// each block starts at a uniform index and, at every step, ends with probability
// p = 1/b, so block lengths are geometric with mean b. The Bernoulli draw per sample
// (u < p) realises the geometric lengths without any logarithm, so the resampling is
// bitwise identical on every machine. The replicate statistics give the standard
// error (their standard deviation, n - 1) and the percentile interval at the requested
// confidence (quantiles alpha/2 and 1 - alpha/2, type-7 linear interpolation).
Estimate bootstrap(std::span<const double> x, const Statistic& statistic, const BootstrapOptions& options) {
    if (!statistic) throw std::invalid_argument("bootstrap: no statistic given");
    if (options.resamples < 2)
        throw std::invalid_argument("bootstrap: resamples = " + std::to_string(options.resamples) +
                                    " (need at least 2)");
    if (!(options.confidence > 0 && options.confidence < 1))
        throw std::invalid_argument("bootstrap: confidence = " + std::to_string(options.confidence) +
                                    " is outside (0, 1)");
    require_finite(x, "bootstrap");

    Estimate e;
    e.samples = x.size();
    e.value = statistic(x);
    e.naive_error = nan;
    if (x.size() < 2) {
        e.std_error = e.ci_low = e.ci_high = e.block_length = nan;
        return e;
    }
    const std::size_t n = x.size();
    e.block_length = optimal_block_length(x);
    const double p_new_block = 1.0 / e.block_length;

    Xoshiro256StarStar rng(options.seed);
    std::vector<double> resampled(n);
    std::vector<double> replicates(static_cast<std::size_t>(options.resamples));
    for (double& rep : replicates) {
        std::uint64_t i = rng.uniform_index(n);
        resampled[0] = x[i];
        for (std::size_t j = 1; j < n; ++j) {
            if (rng.uniform() < p_new_block) {
                i = rng.uniform_index(n);
            } else if (++i == n) {
                i = 0;
            }
            resampled[j] = x[i];
        }
        rep = statistic(resampled);
    }
    e.std_error = standard_deviation(replicates);
    std::sort(replicates.begin(), replicates.end());
    const double alpha = 1.0 - options.confidence;
    e.ci_low = quantile_sorted(replicates, alpha / 2.0);
    e.ci_high = quantile_sorted(replicates, 1.0 - alpha / 2.0);
    return e;
}

Estimate bootstrap_mean(std::span<const double> x, const BootstrapOptions& options) {
    Estimate e = bootstrap(x, [](std::span<const double> s) { return mean(s); }, options);
    e.naive_error = x.size() < 2 ? nan : standard_deviation(x) / std::sqrt(static_cast<double>(x.size()));
    return e;
}

std::optional<Estimate> period_batch_mean(std::span<const double> t, std::span<const double> x, double period,
                                          double confidence, std::size_t min_batches) {
    if (t.size() != x.size())
        throw std::invalid_argument("period_batch_mean: " + std::to_string(t.size()) + " times for " +
                                    std::to_string(x.size()) + " values");
    if (!(period > 0) || !std::isfinite(period))
        throw std::invalid_argument("period_batch_mean: period " + std::to_string(period) + " must be > 0");
    const std::size_t n = x.size();
    if (n < 2 * min_batches || n < 4) return std::nullopt;
    const double dt = t[1] - t[0];
    const double start = t[0] - dt;
    // The noise: the series less its mean profile over a period (phase bins of about a
    // sample, at least one).
    const auto bins = static_cast<std::size_t>(std::max(1.0, std::floor(period / dt)));
    std::vector<double> sum(bins, 0.0), count(bins, 0.0);
    std::vector<std::size_t> bin_of(n);
    for (std::size_t i = 0; i < n; ++i) {
        const double phase = std::fmod((t[i] - 0.5 * dt - start) / period, 1.0);
        bin_of[i] = std::min(bins - 1, static_cast<std::size_t>(phase * static_cast<double>(bins)));
        sum[bin_of[i]] += x[i];
        count[bin_of[i]] += 1.0;
    }
    std::vector<double> noise(n);
    for (std::size_t i = 0; i < n; ++i) noise[i] = x[i] - sum[bin_of[i]] / count[bin_of[i]];
    const double tau = integrated_autocorrelation_time(noise);
    const double least = std::max(period, 10.0 * (std::isfinite(tau) ? tau : 1.0) * dt);
    const double periods_per_batch = std::ceil(least / period - 1e-9);
    const double batch = periods_per_batch * period;
    const double window = t[n - 1] - start;
    const auto nb = static_cast<std::size_t>(std::floor(window / batch + 1e-6));
    if (nb < min_batches) return std::nullopt;
    std::vector<double> batch_sum(nb, 0.0), batch_count(nb, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(std::ceil((t[i] - start) / batch - 1e-9)) - 1;
        if (k < nb) batch_sum[k] += x[i], batch_count[k] += 1.0;
    }
    std::vector<double> means(nb);
    for (std::size_t k = 0; k < nb; ++k) {
        if (batch_count[k] == 0) return std::nullopt;  // a batch shorter than a sample
        means[k] = batch_sum[k] / batch_count[k];
    }
    Estimate e;
    e.samples = n;
    e.value = mean(x);
    e.std_error = standard_deviation(means) / std::sqrt(static_cast<double>(nb));
    const double half = student_t_quantile(0.5 + confidence / 2.0, static_cast<double>(nb - 1)) * e.std_error;
    e.ci_low = e.value - half;
    e.ci_high = e.value + half;
    e.block_length = batch / dt;
    e.batches = nb;
    e.naive_error = standard_deviation(x) / std::sqrt(static_cast<double>(n));
    return e;
}

// ---------------------------------------------------------------------------------
// replicas

double student_t_quantile(double probability, double dof) {
    if (!(probability > 0 && probability < 1))
        throw std::invalid_argument("student_t_quantile: probability " + std::to_string(probability) +
                                    " is outside (0, 1)");
    if (!(dof > 0)) throw std::invalid_argument("student_t_quantile: dof " + std::to_string(dof) + " must be > 0");
    return boost::math::quantile(boost::math::students_t_distribution<double>(dof), probability);
}

namespace {
double normal_quantile(double probability) {
    return boost::math::quantile(boost::math::normal_distribution<double>(), probability);
}
}  // namespace

Estimate widen_for_drift(const Estimate& e, const DriftCheck& d, double confidence) {
    if (!d.drifting || !std::isfinite(d.change) || !std::isfinite(e.std_error)) return e;
    Estimate w = e;
    const double trend = d.change / std::sqrt(12.0);
    w.std_error = std::sqrt(e.std_error * e.std_error + trend * trend);
    const double z = normal_quantile(0.5 + confidence / 2.0);
    w.ci_low = e.value - z * w.std_error;
    w.ci_high = e.value + z * w.std_error;
    return w;
}

EnsembleEstimate combine_runs(std::span<const Estimate> runs, double confidence) {
    if (!(confidence > 0 && confidence < 1))
        throw std::invalid_argument("combine_runs: confidence = " + std::to_string(confidence) + " is outside (0, 1)");
    std::vector<double> values;
    double within_sq = 0;
    const Estimate* only = nullptr;
    for (const Estimate& r : runs) {
        if (!std::isfinite(r.value)) continue;
        values.push_back(r.value);
        within_sq += std::isfinite(r.std_error) ? r.std_error * r.std_error : 0.0;
        only = &r;
    }
    EnsembleEstimate e;
    e.runs = static_cast<int>(values.size());
    if (values.empty()) {
        e.value = e.std_error = e.ci_low = e.ci_high = e.spread = e.within_error = nan;
        return e;
    }
    const double n = static_cast<double>(values.size());
    e.value = mean(values);
    e.within_error = std::sqrt(within_sq / n / n);
    if (values.size() == 1) {
        e.std_error = only->std_error;
        e.ci_low = only->ci_low;
        e.ci_high = only->ci_high;
        e.spread = nan;
        return e;
    }
    e.spread = standard_deviation(values);
    const double per_run = std::max(e.spread * e.spread, within_sq / n);
    e.std_error = std::sqrt(per_run / n);
    const double half = student_t_quantile(0.5 + confidence / 2.0, n - 1.0) * e.std_error;
    e.ci_low = e.value - half;
    e.ci_high = e.value + half;
    return e;
}

// ---------------------------------------------------------------------------------
// steady state

// Ordinary least squares x = a + slope t. For independent residuals the slope's
// variance is s^2 / S_tt (s^2 = residual sum of squares / (n - 2)); correlated
// residuals carry about 2 tau_int times less information, so the error is widened
// by sqrt(2 tau_int) of the residuals. Fewer than 3 samples leave no residual
// degree of freedom: the error is NaN and nothing is flagged.
DriftCheck check_drift(std::span<const double> t, std::span<const double> x, double threshold_sigmas) {
    if (t.size() != x.size())
        throw std::invalid_argument("check_drift: " + std::to_string(t.size()) + " times for " +
                                    std::to_string(x.size()) + " samples");
    if (!(threshold_sigmas > 0))
        throw std::invalid_argument("check_drift: threshold_sigmas = " + std::to_string(threshold_sigmas) +
                                    " (must be > 0)");
    require_finite(t, "check_drift (t)");
    require_finite(x, "check_drift (x)");
    DriftCheck c;
    const std::size_t n = x.size();
    if (n < 2) {
        c.slope = c.slope_error = c.change = c.sigmas = nan;
        return c;
    }
    const double tm = mean(t), xm = mean(x);
    double stt = 0, stx = 0;
    for (std::size_t i = 0; i < n; ++i) {
        stt += (t[i] - tm) * (t[i] - tm);
        stx += (t[i] - tm) * (x[i] - xm);
    }
    if (!(stt > 0)) throw std::invalid_argument("check_drift: all " + std::to_string(n) + " times are equal");
    c.slope = stx / stt;
    c.change = c.slope * (t[n - 1] - t[0]);
    c.mser_cut = mser_truncation(x);
    if (n < 3) {
        c.slope_error = c.sigmas = nan;
        return c;
    }
    std::vector<double> residual(n);
    double rss = 0;
    for (std::size_t i = 0; i < n; ++i) {
        residual[i] = x[i] - xm - c.slope * (t[i] - tm);
        rss += residual[i] * residual[i];
    }
    const double iid_error = std::sqrt(rss / static_cast<double>(n - 2) / stt);
    c.slope_error = iid_error * std::sqrt(2.0 * integrated_autocorrelation_time(residual));
    if (c.slope_error > 0)
        c.sigmas = std::abs(c.slope) / c.slope_error;
    else  // an exact line: any non-zero slope is infinitely significant
        c.sigmas = c.slope == 0 ? 0.0 : std::numeric_limits<double>::infinity();
    c.drifting = c.sigmas > threshold_sigmas;
    return c;
}

// MSER-5 (White 1997; Franklin & White 2008): the series is cut into k = floor(n/b)
// batch means Z_j (a remainder at the end is dropped); for each candidate truncation
// d = 0..floor(k/2) batches, MSER(d) = sum_{j>=d} (Z_j - mean_d)^2 / (k - d)^2, the
// squared standard error of the remaining mean up to a constant. The d with the
// smallest MSER (the first, on ties) is the truncation, returned in samples (d b).
std::size_t mser_truncation(std::span<const double> x, std::size_t batch) {
    if (batch == 0) throw std::invalid_argument("mser_truncation: batch = 0 (must be >= 1)");
    require_finite(x, "mser_truncation");
    const std::size_t k = x.size() / batch;
    if (k < 2) return 0;
    std::vector<double> z(k);
    for (std::size_t j = 0; j < k; ++j) z[j] = mean(x.subspan(j * batch, batch));
    // Centre on the overall batch mean so the running sums of squares do not cancel.
    const double zm = mean(z);
    for (double& v : z) v -= zm;
    // Suffix sums over j >= d.
    std::vector<double> s1(k + 1, 0.0), s2(k + 1, 0.0);
    for (std::size_t j = k; j-- > 0;) {
        s1[j] = s1[j + 1] + z[j];
        s2[j] = s2[j + 1] + z[j] * z[j];
    }
    std::size_t best_d = 0;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t d = 0; d <= k / 2; ++d) {
        const double m = static_cast<double>(k - d);
        const double ss = std::max(0.0, s2[d] - s1[d] * s1[d] / m);
        const double mser = ss / (m * m);
        if (mser < best) {
            best = mser;
            best_d = d;
        }
    }
    return best_d * batch;
}

std::vector<std::int64_t> histogram(std::span<const double> x, double lo, double hi, int bins) {
    if (bins < 1) throw std::invalid_argument("histogram: bins = " + std::to_string(bins) + " (must be >= 1)");
    if (!(std::isfinite(lo) && std::isfinite(hi) && hi > lo)) {
        std::ostringstream msg;
        msg << "histogram: range [" << lo << ", " << hi << "] is empty or not finite";
        throw std::invalid_argument(msg.str());
    }
    require_finite(x, "histogram");
    std::vector<std::int64_t> counts(static_cast<std::size_t>(bins), 0);
    const double scale = static_cast<double>(bins) / (hi - lo);
    for (double v : x) {
        const double pos = std::floor((v - lo) * scale);
        const double clamped = std::clamp(pos, 0.0, static_cast<double>(bins - 1));
        ++counts[static_cast<std::size_t>(clamped)];
    }
    return counts;
}

}  // namespace vibroshear

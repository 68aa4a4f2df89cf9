// Statistics of autocorrelated time series (docs/model.md §4): block bootstrap with a
// data-chosen block length, integrated autocorrelation time, steady-state checks.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "engine/random.hpp"

namespace vibroshear {

struct BootstrapOptions {
    int resamples = 1000;
    double confidence = 0.95;
    std::uint64_t seed = 1;
};

struct Estimate {
    double value = 0;       // the statistic on the full series
    double std_error = 0;   // bootstrap standard error
    double ci_low = 0;      // percentile interval at the requested confidence
    double ci_high = 0;
    double block_length = 1;  // mean block length used, in samples
    double naive_error = 0;   // i.i.d. error (std / sqrt(n)) for comparison, for means
    std::size_t samples = 0;
    std::size_t batches = 0;  // period_batch_mean: the whole-period batches; 0 for the bootstrap
};

// Integrated autocorrelation time tau_int = 1/2 + sum_k rho(k), in samples, with
// Sokal's automatic window (smallest W with W >= c tau_int(W), c = 5).
// The variance of the mean is about 2 tau_int sigma^2 / n.
double integrated_autocorrelation_time(std::span<const double> x);

// Politis & White (2004), with the Patton, Politis & White (2009) correction:
// the optimal mean block length of the stationary bootstrap, in samples, >= 1.
double optimal_block_length(std::span<const double> x);

// A statistic of a resampled series.
using Statistic = std::function<double(std::span<const double>)>;

// Stationary bootstrap (Politis & Romano 1994) of `statistic` on x, mean block length
// from optimal_block_length, reproducible from options.seed.
Estimate bootstrap(std::span<const double> x, const Statistic& statistic, const BootstrapOptions& options);

// The same for the mean (the common case), with naive_error filled in.
Estimate bootstrap_mean(std::span<const double> x, const BootstrapOptions& options);

// The mean of a vibrated run's series (every sample of its window, which spans whole
// periods), with the error of non-overlapping batch means whose batches are whole
// periods (docs/model.md (4.5)): the
// forced oscillation at the vibration's period averages out of every batch, so that it
// is not taken for noise, as a bootstrap that cuts the series anywhere would take it.
// x[i] is the mean over the sample interval that ends at t[i] (equal intervals dt,
// the window starting at t[0] - dt). A batch is m whole periods, m the fewest with
// m period >= max(period, 10 tau_int dt), tau_int that of the series less its mean
// profile over a period (the noise alone); batch k holds the samples that end in
// (t0 + k m period, t0 + (k + 1) m period]. std_error = sd(batch means) / sqrt(nb) over
// the nb whole batches, interval value +- t_{nb-1} std_error; block_length the batch in
// samples, batches nb. Returns nullopt with fewer than min_batches batches (a window of
// few periods, or noise that outlasts them): the caller then bootstraps.
std::optional<Estimate> period_batch_mean(std::span<const double> t, std::span<const double> x, double period,
                                          double confidence, std::size_t min_batches = 10);

double mean(std::span<const double> x);
double standard_deviation(std::span<const double> x);  // with n - 1

// Steady-state check over a production window.
struct DriftCheck {
    bool drifting = false;
    double slope = 0;          // least-squares trend, per unit of t
    double slope_error = 0;    // its standard error, corrected for autocorrelation
    double change = 0;         // slope * window length: the change the trend makes over the window
    double sigmas = 0;         // |slope| / slope_error
    std::size_t mser_cut = 0;  // MSER-5 truncation point (samples that look transient)
};

// Trend test: a least-squares line through (t, x); the slope's error is widened by
// the autocorrelation of the residuals (factor sqrt(2 tau_int)). Drifting when
// |slope| > threshold_sigmas * slope_error. Also reports the MSER-5 truncation point.
DriftCheck check_drift(std::span<const double> t, std::span<const double> x, double threshold_sigmas);

// --- several independent runs of one state point (replicas) ---

// Quantile of Student's t distribution with `dof` degrees of freedom (Boost.Math):
// the q with P(T <= q) = probability.
double student_t_quantile(double probability, double dof);

// The error of one run's mean, honest about what its window cannot see: the bootstrap
// estimate e, and where the run drifts (d.drifting) its error widened by the trend's
// own spread over the window, sqrt(std_error^2 + change^2 / 12) (a linear change c over
// the window has standard deviation c / sqrt 12 about its mean), with the symmetric
// normal interval value +- z sigma at the given confidence. A steady run is returned
// unchanged (percentile interval).
Estimate widen_for_drift(const Estimate& e, const DriftCheck& d, double confidence);

// A state point's mean from R independent runs (replicas), each with its own estimate.
struct EnsembleEstimate {
    double value = 0;         // mean of the runs' values
    double std_error = 0;     // honest standard error of value (see combine_runs)
    double ci_low = 0;        // interval at the requested confidence
    double ci_high = 0;
    double spread = 0;        // standard deviation between the runs' values (n - 1); NaN for R < 2
    double within_error = 0;  // the runs' own errors alone: sqrt(mean(std_error^2) / R)
    int runs = 0;             // R (runs with a finite value)
};

// Combines R runs (their value and std_error; runs with a NaN value are left out).
// R >= 2: per-run variance v = max(spread^2, mean(std_error^2)) (the spread between
//   runs sees the slow modes no single window does; with few runs it can come out
//   small by chance, and it cannot really be smaller than the runs' own noise),
//   std_error = sqrt(v / R), interval value +- t_{R-1} std_error with Student's
//   quantile for R - 1 degrees of freedom (wide for R = 2: t = 12.7 at 95 %).
// R = 1: the run's own estimate (value, std_error, ci_low, ci_high) as given.
// R = 0: NaN everywhere.
EnsembleEstimate combine_runs(std::span<const Estimate> runs, double confidence);

// MSER-5 (White 1997): batch means of 5, the truncation d that minimises the
// standard error of the remaining mean, searched over the first half. In samples.
std::size_t mser_truncation(std::span<const double> x, std::size_t batch = 5);

// Histogram of x over [lo, hi] in `bins` equal bins (values outside are clamped
// into the end bins). Returns counts; edges are lo + i (hi - lo) / bins.
std::vector<std::int64_t> histogram(std::span<const double> x, double lo, double hi, int bins);

// --- deterministic random numbers (bitwise the same on every machine) ---

// An independent seed for stream `stream` of a job seeded with `base`
// (e.g. one stream for the bootstrap of mu, one for H).
std::uint64_t derive_seed(std::uint64_t base, std::uint64_t stream);

// The generator of the bootstraps: the project's one (engine/random.hpp).
using Xoshiro256StarStar = Random;

}  // namespace vibroshear

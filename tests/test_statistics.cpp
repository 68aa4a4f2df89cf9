// Statistics of correlated series, checked against AR(1) processes whose error of the
// mean and autocorrelation time are known in closed form:
//   x_t = phi x_{t-1} + e_t, e_t ~ N(0, sigma_e^2):
//   var(mean) -> sigma_e^2 / ((1 - phi)^2 n),  tau_int = (1 + phi) / (2 (1 - phi)).
#include <doctest/doctest.h>

#include <cmath>
#include <ostream>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "sweep/stats/statistics.hpp"

#include "near.hpp"

using namespace vibroshear;
using vibroshear::testing::near;

namespace {


// Standard normal deviates by Box-Muller from the project's own generator.
class Gaussian {
public:
    explicit Gaussian(std::uint64_t seed) : rng_(seed) {}
    double operator()() {
        if (have_spare_) {
            have_spare_ = false;
            return spare_;
        }
        const double u1 = 1.0 - rng_.uniform();  // in (0, 1]: log is finite
        const double u2 = rng_.uniform();
        const double r = std::sqrt(-2.0 * std::log(u1));
        spare_ = r * std::sin(2.0 * std::numbers::pi * u2);
        have_spare_ = true;
        return r * std::cos(2.0 * std::numbers::pi * u2);
    }

private:
    Xoshiro256StarStar rng_;
    bool have_spare_ = false;
    double spare_ = 0;
};

// AR(1) with unit innovations, started from its stationary distribution.
std::vector<double> ar1(double phi, std::size_t n, std::uint64_t seed) {
    Gaussian g(seed);
    double x = g() / std::sqrt(1.0 - phi * phi);
    std::vector<double> v(n);
    for (double& e : v) {
        x = phi * x + g();
        e = x;
    }
    return v;
}

std::vector<double> times(std::size_t n, double dt) {
    std::vector<double> t(n);
    for (std::size_t i = 0; i < n; ++i) t[i] = dt * static_cast<double>(i + 1);
    return t;
}

}  // namespace

TEST_CASE("random numbers follow the published xoshiro256** and splitmix64 sequences") {
    std::uint64_t state = 0;
    CHECK(splitmix64(state) == 0xe220a8397b1dcdafULL);  // splitmix64 from state 0
    // xoshiro256** seeded by splitmix64(42), computed from the reference C algorithm.
    Xoshiro256StarStar rng(42);
    CHECK(rng.next() == 1546998764402558742ULL);
    CHECK(rng.next() == 6990951692964543102ULL);
    CHECK(rng.next() == 12544586762248559009ULL);
    Xoshiro256StarStar r2(7);
    for (int i = 0; i < 1000; ++i) {
        const double u = r2.uniform();
        REQUIRE(u >= 0.0);
        REQUIRE(u < 1.0);
        REQUIRE(r2.uniform_index(3) < 3);
    }
    CHECK_THROWS_AS(r2.uniform_index(0), std::invalid_argument);
    CHECK(derive_seed(5, 1) != derive_seed(5, 2));
    CHECK(derive_seed(5, 1) != derive_seed(6, 1));
}

TEST_CASE("integrated autocorrelation time of AR(1) is (1 + phi) / (2 (1 - phi))") {
    for (double phi : {0.5, 0.8, 0.9}) {
        CAPTURE(phi);
        const double expected = (1 + phi) / (2 * (1 - phi));  // 1.5, 4.5, 9.5
        const double tau = integrated_autocorrelation_time(ar1(phi, 100000, 11));
        CHECK(tau == near(expected, 0.15));
    }
    CHECK(integrated_autocorrelation_time(ar1(0.0, 50000, 12)) == near(0.5, 0.1));
    const std::vector<double> constant(100, 3.25);
    CHECK(integrated_autocorrelation_time(constant) == 0.5);
}

TEST_CASE("block bootstrap error of an AR(1) mean matches the long-run error - the naive one does not") {
    const std::size_t n = 20000;
    for (double phi : {0.5, 0.8, 0.9}) {
        const double analytic = 1.0 / (1.0 - phi) / std::sqrt(static_cast<double>(n));
        for (std::uint64_t seed : {1, 2, 3}) {
            CAPTURE(phi);
            CAPTURE(seed);
            const Estimate e = bootstrap_mean(ar1(phi, n, seed), {1000, 0.95, seed});
            CHECK(e.std_error == near(analytic, 0.15));
            // sigma_x / sqrt(n) = analytic (1 - phi) / sqrt(1 - phi^2): 0.58, 0.33, 0.23 of it
            CHECK(e.naive_error < 0.6 * analytic);
            CHECK(e.block_length > 5.0);
            CHECK(e.samples == n);
        }
    }
}

TEST_CASE("on white noise the bootstrap and the naive error agree, and the interval is +-1.96 se") {
    const std::size_t n = 20000;
    const double analytic = 1.0 / std::sqrt(static_cast<double>(n));
    for (std::uint64_t seed : {4, 5}) {
        CAPTURE(seed);
        const std::vector<double> x = ar1(0.0, n, seed);
        const Estimate e = bootstrap_mean(x, {1000, 0.95, seed});
        CHECK(e.std_error == near(analytic, 0.15));
        CHECK(e.naive_error == near(analytic, 0.15));
        CHECK(e.block_length < 2.0);
        CHECK(e.value == mean(x));
        CHECK(e.ci_high - e.ci_low == near(2 * 1.96 * analytic, 0.2));
        // each end at 1.96 of the bootstrap's own error (quantiles 0.025 and 0.975)
        CHECK(e.value - e.ci_low == near(1.96 * e.std_error, 0.12));
        CHECK(e.ci_high - e.value == near(1.96 * e.std_error, 0.12));
    }
}

TEST_CASE("optimal block length grows with the correlation as Politis-White predict") {
    // For AR(1): G/g(0) = 2 phi / (1 - phi^2), b_opt = (G/g(0))^(2/3) n^(1/3):
    // phi = 0.5: (1.333)^(2/3) * 27.14 = 32.9;  phi = 0.9: (9.474)^(2/3) * 27.14 = 121.7.
    CHECK(optimal_block_length(ar1(0.5, 20000, 21)) == near(32.9, 0.3));
    CHECK(optimal_block_length(ar1(0.9, 20000, 22)) == near(121.7, 0.3));
    CHECK(optimal_block_length(ar1(0.0, 20000, 23)) == 1.0);
    const std::vector<double> short_series{1.0, 2.0, 1.0};
    CHECK(optimal_block_length(short_series) >= 1.0);
    CHECK(optimal_block_length(short_series) <= 1.5);
}

TEST_CASE("bootstrap is reproducible from its seed and nothing else") {
    const std::vector<double> x = ar1(0.7, 3000, 31);
    std::vector<double> reps_a, reps_b, reps_c;
    auto recorder = [](std::vector<double>& out) {
        return [&out](std::span<const double> s) {
            out.push_back(mean(s));
            return out.back();
        };
    };
    const Estimate a = bootstrap(x, recorder(reps_a), {200, 0.9, 99});
    const Estimate b = bootstrap(x, recorder(reps_b), {200, 0.9, 99});
    const Estimate c = bootstrap(x, recorder(reps_c), {200, 0.9, 100});
    CHECK(reps_a == reps_b);
    CHECK(a.std_error == b.std_error);
    CHECK(a.ci_low == b.ci_low);
    CHECK(a.ci_high == b.ci_high);
    CHECK(reps_a.size() == 201);  // the full series, then 200 replicates
    CHECK(reps_a != reps_c);
    CHECK(a.std_error != c.std_error);

    // A series made with basic IEEE arithmetic only (no library maths): its bits, and so
    // the bootstrap's, are the same on every machine. These values pin them.
    Xoshiro256StarStar rng(5);
    std::vector<double> y(500);
    double level = 0;
    for (double& v : y) {
        level = 0.75 * level + (rng.uniform() - 0.5);
        v = level;
    }
    const Estimate g = bootstrap_mean(y, {100, 0.95, 3});
    CHECK(g.block_length == 0x1.4ccp+4);  // 20.796875, on the 1/64 grid
    CHECK(g.value == -0x1.376f0e03d6801p-4);
    CHECK(g.std_error == 0x1.b44c30af84cdfp-5);
    CHECK(g.ci_low == -0x1.4c6f79d36d25ep-3);
    CHECK(g.ci_high == 0x1.600ff818297f7p-6);
}

TEST_CASE("bootstrap edge cases: short, constant and non-finite series, bad options") {
    const std::vector<double> one{2.5};
    const Estimate e = bootstrap_mean(one, {});
    CHECK(e.value == 2.5);
    CHECK(std::isnan(e.std_error));
    CHECK(std::isnan(e.ci_low));
    CHECK(std::isnan(e.naive_error));
    const Estimate none = bootstrap_mean(std::vector<double>{}, {});
    CHECK(std::isnan(none.value));

    const std::vector<double> flat(50, 1.5);
    const Estimate f = bootstrap_mean(flat, {50, 0.95, 1});
    CHECK(f.value == 1.5);
    CHECK(f.std_error == 0.0);
    CHECK(f.ci_low == 1.5);
    CHECK(f.ci_high == 1.5);

    std::vector<double> bad{1.0, 2.0, std::nan(""), 3.0};
    CHECK_THROWS_AS(bootstrap_mean(bad, {}), std::invalid_argument);
    bad[2] = INFINITY;
    CHECK_THROWS_AS(integrated_autocorrelation_time(bad), std::invalid_argument);
    const std::vector<double> ok{1.0, 2.0, 3.0};
    CHECK_THROWS_AS(bootstrap_mean(ok, {1, 0.95, 1}), std::invalid_argument);
    CHECK_THROWS_AS(bootstrap_mean(ok, {100, 1.0, 1}), std::invalid_argument);
}

TEST_CASE("drift check fires on a trend in AR(1) noise and is calibrated on stationary noise") {
    const std::size_t n = 6000;  // 300 d/V sampled every 0.05
    const std::vector<double> t = times(n, 0.05);
    // Trend 0.01 per unit t: a change of 3 over the window against AR(0.8) noise of
    // long-run standard deviation 5, i.e. a slope error near 7e-4 (about 13 sigma).
    for (std::uint64_t seed : {41, 42, 43}) {
        std::vector<double> x = ar1(0.8, n, seed);
        for (std::size_t i = 0; i < n; ++i) x[i] += 0.01 * t[i];
        const DriftCheck d = check_drift(t, x, 3.0);
        CHECK(d.drifting);
        CHECK(d.slope == near(0.01, 0.2));
        CHECK(std::abs(d.slope - 0.01) < 3 * d.slope_error);
        CHECK(d.change == near(d.slope * (t.back() - t.front()), 1e-9));
        CHECK(d.sigmas > 5.0);
    }
    // Stationary: few false alarms, and the reported error matches the scatter of slopes.
    int alarms = 0;
    double sum = 0, sum2 = 0, err = 0;
    const int runs = 40;
    for (int r = 0; r < runs; ++r) {
        const DriftCheck d = check_drift(t, ar1(0.8, n, 1000 + static_cast<std::uint64_t>(r)), 3.0);
        alarms += d.drifting ? 1 : 0;
        sum += d.slope;
        sum2 += d.slope * d.slope;
        err += d.slope_error;
    }
    const double scatter = std::sqrt(sum2 / runs - (sum / runs) * (sum / runs));
    CHECK(alarms <= 2);
    CHECK(err / runs / scatter > 0.75);
    CHECK(err / runs / scatter < 1.33);

    CHECK_THROWS_AS(check_drift(t, std::vector<double>(10, 0.0), 3.0), std::invalid_argument);
}

TEST_CASE("MSER-5 cuts a decaying start and leaves a stationary series alone") {
    for (std::uint64_t seed : {51, 52, 53, 54, 55}) {
        CAPTURE(seed);
        std::vector<double> x = ar1(0.5, 5000, seed);
        CHECK(mser_truncation(x) < 250);  // under 5 % of the series
        // A transient 5 exp(-i/100) on noise of standard deviation 1.15: still 1.8 at
        // i = 100 and below 0.1 of the noise beyond i ~ 400.
        for (std::size_t i = 0; i < x.size(); ++i) x[i] += 5.0 * std::exp(-static_cast<double>(i) / 100.0);
        const std::size_t cut = mser_truncation(x);
        CHECK(cut >= 100);
        CHECK(cut <= 1000);
        CHECK(cut % 5 == 0);
    }
    CHECK(mser_truncation(std::vector<double>{1.0, 2.0, 3.0}) == 0);
    CHECK_THROWS_AS(mser_truncation(std::vector<double>{1.0}, 0), std::invalid_argument);
}

TEST_CASE("histogram counts, clamps the ends and rejects a bad range") {
    const std::vector<double> x{0.0, 0.24, 0.25, 0.5, 0.99, 1.0, -3.0, 7.0};
    // bins of width 0.25 over [0, 1]: [0, .25) gets 0, .24, and -3 (clamped);
    // [.25, .5) gets .25; [.5, .75) gets .5; [.75, 1] gets .99, 1.0 and 7 (clamped).
    const auto h = histogram(x, 0.0, 1.0, 4);
    REQUIRE(h.size() == 4);
    CHECK(h[0] == 3);
    CHECK(h[1] == 1);
    CHECK(h[2] == 1);
    CHECK(h[3] == 3);
    CHECK_THROWS_AS(histogram(x, 1.0, 1.0, 4), std::invalid_argument);
    CHECK_THROWS_AS(histogram(x, 0.0, 1.0, 0), std::invalid_argument);
}

TEST_CASE("moments") {
    const std::vector<double> x{1.0, 2.0, 3.0, 4.0};
    CHECK(mean(x) == 2.5);
    CHECK(standard_deviation(x) == near(std::sqrt(5.0 / 3.0), 1e-9));  // sum of squares 5, n - 1 = 3
    CHECK(std::isnan(standard_deviation(std::vector<double>{1.0})));
}

// --- replicas: an honest error for a series with a slow mode longer than the window ---

namespace {

// A standard normal from two uniforms (Box-Muller).
double gaussian(Xoshiro256StarStar& rng) {
    return std::sqrt(-2 * std::log(1 - rng.uniform())) * std::cos(2 * std::numbers::pi * rng.uniform());
}

// One run's window of n samples with true mean 0: fast AR(1) noise (phi 0.5, unit
// innovations) plus a slow Ornstein-Uhlenbeck mode of standard deviation 1 whose
// correlation time (2n samples) is twice the window, started from its stationary
// distribution, as the dense layer's slow modes are longer than its 300 d/V window.
std::vector<double> slow_mode_run(std::size_t n, Xoshiro256StarStar& rng) {
    const double phi_slow = std::exp(-1.0 / (2.0 * static_cast<double>(n)));
    double slow = gaussian(rng), fast = 0;
    std::vector<double> x(n);
    for (double& v : x) {
        slow = phi_slow * slow + std::sqrt(1 - phi_slow * phi_slow) * gaussian(rng);
        fast = 0.5 * fast + gaussian(rng);
        v = slow + fast;
    }
    return x;
}

struct Coverage {
    double ensemble = 0;  // fraction of ensembles whose combined interval holds the true mean 0
    double single = 0;    // fraction of single runs whose own bootstrap interval holds it
};

Coverage coverage(int replicas, int draws, std::uint64_t seed) {
    Xoshiro256StarStar rng(seed);
    int ensemble_hits = 0, single_hits = 0, singles = 0;
    for (int d = 0; d < draws; ++d) {
        std::vector<Estimate> runs;
        for (int r = 0; r < replicas; ++r) {
            const auto x = slow_mode_run(400, rng);
            runs.push_back(bootstrap_mean(x, {100, 0.95, rng.next()}));
            single_hits += runs.back().ci_low <= 0 && 0 <= runs.back().ci_high;
            ++singles;
        }
        const EnsembleEstimate e = combine_runs(runs, 0.95);
        ensemble_hits += e.ci_low <= 0 && 0 <= e.ci_high;
    }
    return {static_cast<double>(ensemble_hits) / draws, static_cast<double>(single_hits) / singles};
}

}  // namespace

TEST_CASE("replicas: with a slow mode longer than the window the combined 95 % interval covers the mean in 95 % of draws, one run's bootstrap does not") {
    // Binomial standard deviation of a 95 % coverage over 300 draws: 1.3 %; the bounds
    // are about 3 of those.
    for (const int replicas : {2, 4, 8}) {
        CAPTURE(replicas);
        const Coverage c = coverage(replicas, replicas == 8 ? 200 : 300, 1234 + replicas);
        MESSAGE("R = " << replicas << ": combined interval covers " << c.ensemble << ", one run's bootstrap " << c.single);
        CHECK(c.ensemble > 0.91);
        CHECK(c.ensemble < 0.99);
        // the single run's block bootstrap sees only the fast noise and a part of the slow mode
        CHECK(c.single < 0.6);
    }
}

TEST_CASE("replicas: combine_runs by hand") {
    auto run = [](double value, double error) {
        Estimate e;
        e.value = value;
        e.std_error = error;
        e.ci_low = value - 2 * error;
        e.ci_high = value + 3 * error;  // asymmetric, as a percentile interval can be
        return e;
    };
    // spread larger than the runs' errors: it decides
    const std::vector<Estimate> a{run(1.0, 0.01), run(2.0, 0.01), run(3.0, 0.01), run(4.0, 0.01)};
    const EnsembleEstimate e = combine_runs(a, 0.95);
    CHECK(e.runs == 4);
    CHECK(e.value == near(2.5, 1e-15));
    CHECK(e.spread == near(std::sqrt(5.0 / 3.0), 1e-12));
    CHECK(e.std_error == near(std::sqrt(5.0 / 3.0 / 4.0), 1e-12));
    CHECK(e.within_error == near(0.005, 1e-12));
    CHECK(e.ci_high - e.value == near(3.182446 * e.std_error, 1e-6));  // t(0.975, 3)
    CHECK(e.value - e.ci_low == near(e.ci_high - e.value, 1e-12));
    // runs that agree by chance better than their own errors allow: the errors decide
    const std::vector<Estimate> b{run(1.0, 0.5), run(1.001, 0.5)};
    const EnsembleEstimate f = combine_runs(b, 0.95);
    CHECK(f.std_error == near(0.5 / std::sqrt(2.0), 1e-12));
    CHECK(f.spread == near(0.001 / std::sqrt(2.0), 1e-9));
    // one run: its own estimate, interval as given
    const std::vector<Estimate> one{run(0.2, 0.01)};
    const EnsembleEstimate g = combine_runs(one, 0.95);
    CHECK(g.value == 0.2);
    CHECK(g.std_error == 0.01);
    CHECK(g.ci_low == near(0.18, 1e-15));
    CHECK(g.ci_high == near(0.23, 1e-15));
    CHECK(std::isnan(g.spread));
    // runs without a value (failed) are left out; none left: NaN
    const std::vector<Estimate> none{run(std::nan(""), 0.1)};
    CHECK(combine_runs(none, 0.95).runs == 0);
    CHECK(std::isnan(combine_runs(none, 0.95).value));
    CHECK(std::isnan(combine_runs(none, 0.95).ci_high));
    CHECK_THROWS_AS(combine_runs(a, 1.0), std::invalid_argument);
    CHECK(student_t_quantile(0.975, 1) == near(12.706205, 1e-6));
    CHECK(student_t_quantile(0.975, 1e6) == near(1.959966, 1e-5));
}

TEST_CASE("replicas: a drifting run's error is widened by its trend, a steady one is not") {
    Estimate e;
    e.value = 0.2;
    e.std_error = 0.003;
    e.ci_low = 0.195;
    e.ci_high = 0.206;
    DriftCheck d;
    d.change = 0.03;
    d.drifting = false;
    const Estimate same = widen_for_drift(e, d, 0.95);
    CHECK(same.std_error == e.std_error);
    CHECK(same.ci_low == e.ci_low);
    d.drifting = true;
    const Estimate w = widen_for_drift(e, d, 0.95);
    CHECK(w.std_error == near(std::sqrt(0.003 * 0.003 + 0.03 * 0.03 / 12), 1e-12));
    CHECK(w.ci_high - w.value == near(1.959964 * w.std_error, 1e-6));
    CHECK(w.value - w.ci_low == near(1.959964 * w.std_error, 1e-6));
}

namespace {

// A vibrated run's series: a forced oscillation of amplitude `swing` at `period` (d/V),
// sampled every 0.05, on AR(1) noise of correlation phi (true mean 0).
std::vector<double> forced(std::size_t n, double period, double swing, double phi, std::uint64_t seed) {
    std::vector<double> x = ar1(phi, n, seed);
    for (std::size_t i = 0; i < n; ++i) {
        // the mean over the sample interval ((i) 0.05, (i + 1) 0.05] of swing sin(2 pi t / period)
        const double a = 0.05 * static_cast<double>(i), b = a + 0.05, w = 2 * std::numbers::pi / period;
        x[i] += swing * (std::cos(w * a) - std::cos(w * b)) / (w * 0.05);
    }
    return x;
}

}  // namespace

TEST_CASE("period batches: a forced oscillation is not noise - 95 % intervals cover the mean in 95 % of runs") {
    // 300 d/V sampled every 0.05 (6000 samples). Two cases: a period of 1.6 d/V on AR(1)
    // noise of phi 0.9 (tau_int 9.5 samples), and a period of 10 d/V, swing 3 on noise of
    // phi 0.5, where the bootstrap takes the swing for noise.
    struct Case {
        double period, swing, phi;
    };
    const std::size_t n = 6000;
    const auto t = times(n, 0.05);
    for (const Case c : {Case{1.6, 3.0, 0.9}, Case{10.0, 3.0, 0.5}}) {
        CAPTURE(c.period);
        int covered = 0, bootstrap_covered = 0, runs = 0;
        double batch_err = 0, boot_err = 0, means_sq = 0;
        for (std::uint64_t seed = 1; seed <= 300; ++seed) {
            const auto x = forced(n, c.period, c.swing, c.phi, 7000 + seed);
            const auto e = period_batch_mean(t, x, c.period, 0.95);
            REQUIRE(e.has_value());
            CHECK(e->batches >= 10);
            CHECK(e->block_length >= c.period / 0.05 - 1e-9);  // at least a period
            covered += e->ci_low <= 0 && 0 <= e->ci_high;
            batch_err += e->std_error;
            means_sq += e->value * e->value;
            const Estimate b = bootstrap_mean(x, {200, 0.95, seed});
            bootstrap_covered += b.ci_low <= 0 && 0 <= b.ci_high;
            boot_err += b.std_error;
            ++runs;
        }
        const double spread = std::sqrt(means_sq / runs);  // the true error of one run's mean
        MESSAGE("period " << c.period << ": period batches cover " << static_cast<double>(covered) / runs
                << ", mean error " << batch_err / runs << "; bootstrap covers "
                << static_cast<double>(bootstrap_covered) / runs << ", mean error " << boot_err / runs
                << "; spread of the means " << spread);
        // Binomial sd of a 95 % coverage over 300 runs: 1.3 %.
        CHECK(static_cast<double>(covered) / runs > 0.90);
        CHECK(static_cast<double>(covered) / runs < 0.985);
        CHECK(batch_err / runs == doctest::Approx(spread).epsilon(0.15));
        // With a slow swing the bootstrap's error is several times the true one.
        if (c.period == 10.0) CHECK(boot_err / runs > 3 * spread);
    }
}

TEST_CASE("period batches: too few whole periods, or noise that outlasts them, leave the bootstrap to it") {
    const auto t = times(6000, 0.05);
    // f = 0.01: three periods in the window.
    CHECK_FALSE(period_batch_mean(t, forced(6000, 100, 1.0, 0.5, 3), 100, 0.95).has_value());
    // noise correlated over ~ 2000 samples: 10 tau_int is longer than the window
    CHECK_FALSE(period_batch_mean(t, ar1(0.999, 6000, 4), 1.0, 0.95).has_value());
    CHECK_THROWS_AS(period_batch_mean(t, forced(6000, 1.0, 1.0, 0.5, 5), 0.0, 0.95), std::invalid_argument);
    CHECK_THROWS_AS(period_batch_mean(times(5, 0.05), std::vector<double>(6, 0.0), 1.0, 0.95), std::invalid_argument);
}

// Writes the hand-built sample sweep of sample_results.hpp as a results file, for the
// Python checks of tests/results_tests.cmake (vibroshear.validate, xarray).
// Usage: make_sample_results OUT.h5 [--no-series]
#include <cstdio>
#include <cstring>
#include <exception>

#include "sample_results.hpp"
#include "sweep/io/results_file.hpp"

int main(int argc, char** argv) {
    if (argc < 2 || argc > 3 || (argc == 3 && std::strcmp(argv[2], "--no-series") != 0)) {
        std::fprintf(stderr, "usage: %s OUT.h5 [--no-series]\n", argv[0]);
        return 2;
    }
    try {
        const auto sample = vibroshear::testing::make_sample_sweep(argc == 2);
        vibroshear::write_results(argv[1], sample.config, sample.summary, sample.outcomes);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "make_sample_results: %s\n", e.what());
        return 1;
    }
    return 0;
}

// What a results file records of the process that wrote it, beside the time of writing,
// the host and the build (root attributes, results_schema/README.md): a value the command
// line makes (sweep/cli/main.cpp) and hands to what writes results files (write_results,
// SweepOptions, merge_shards, rewindow), so that no library code keeps process state.
#pragma once

#include <string>

namespace vibroshear {

struct Provenance {
    std::string command_line;  // root attribute command_line: the command as typed, argv joined by spaces
    int threads = 0;           // root attribute threads: the threads the sweep runs (0 when unknown)
    // Root attribute derived_from (absent when empty): for a file computed from another
    // sweep's records instead of run (`vibroshear rewindow`), the source and how.
    std::string derived_from;
};

// This machine's host name (gethostname; "unknown" when it has none).
std::string host_name();

// The time now in UTC, as "2026-12-16T17:50:03Z".
std::string utc_now();

}  // namespace vibroshear

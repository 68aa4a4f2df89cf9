// Snapshots of a job in extended XYZ, which OVITO and ParaView open: the flowing
// spheres and the wall spheres of both planes (species grain, top, bottom).
#pragma once

#include <cstdint>
#include <filesystem>

#include "engine/system.hpp"

namespace vibroshear {

std::filesystem::path snapshot_folder(const std::filesystem::path& results);  // FILE.h5.snapshots/
std::filesystem::path snapshot_path(const std::filesystem::path& results, std::uint64_t job_id, double t);
// Writes the snapshot (atomically). t: time from the start of production, d/V.
void write_snapshot(const std::filesystem::path& path, const System& system, double t);

}  // namespace vibroshear

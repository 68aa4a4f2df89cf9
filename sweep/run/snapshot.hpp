// Snapshots of a job: one extended XYZ trajectory per job (results_schema/README.md,
// "Snapshots"), which ASE, OVITO and ParaView read: one frame per snapshot time, the
// flowing spheres and the wall spheres of both planes as element-like species
// (Si grains, B the vibrating bottom plane, Ti the shearing top plane; the comment line
// says so), with the box as Lattice and Origin. Per sphere its radius, velocity (velo,
// as OVITO names it), mass (masses) and momentum (momenta: ASE's names, so that
// get_masses() and get_velocities() of ase.io.read return them); the comment line has
// the time of the frame (Time, the step it was taken at) and the time asked for
// (Time_requested).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "engine/system.hpp"
#include "sweep/config/config.hpp"
#include "sweep/config/job.hpp"

namespace vibroshear {

// Species of the three roles.
inline constexpr const char* grain_species = "Si";
inline constexpr const char* bottom_species = "B";
inline constexpr const char* top_species = "Ti";

std::filesystem::path snapshot_folder(const std::filesystem::path& results);  // FILE.h5.snapshots/
// FILE.h5.snapshots/p1_f0.3_A1_r0.xyz: the job's point and replica; with setting axes
// (`with_settings`) also its settings, _N150_k1000_dt0.02_w300 (particles, stiffness,
// dt_fraction, production), so that no two jobs share a name.
std::filesystem::path snapshot_path(const std::filesystem::path& results, const JobSpec& job, bool with_settings);
// Adds the frame at production time t, asked for as `requested` (the output.snapshots
// entry; t is the nearest whole time step to it), to the trajectory at `path`
// (atomically: the file holds its frames before t, then this one; a frame at t or later,
// left by a run that was killed and resumed from an earlier checkpoint, is replaced).
void write_snapshot(const std::filesystem::path& path, const System& system, const JobSpec& job,
                    double requested, double t);

// Refuses (ConfigError naming output.snapshots[i] and its value) a snapshot time past the
// production window of some job (the window rounded to whole periods; with adaptive
// production the cap's): no frame would ever be written.
void check_snapshot_times(const SweepConfig& config, const std::vector<JobSpec>& jobs);

}  // namespace vibroshear

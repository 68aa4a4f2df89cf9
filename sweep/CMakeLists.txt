# Everything around the engine: config, statistics, the plan of jobs, HDF5, running
# sweeps, shards and MPI, the CLI. One folder per library, in layers:
#
#   config < stats < plan < io < run < cluster < cli
#
# A file includes headers of its own folder, of the folders to its left and of engine/,
# never of a folder to its right (sweep/cli/ is the executable and includes anything).
# Includes are written from the project root: #include "sweep/config/config.hpp".

# JSON config parsed once into typed structs: SweepConfig, JobSpec and their fields.
add_library(vibroshear_config STATIC config/config.cpp config/json_checks.cpp config/sections.cpp config/physics_checks.cpp
            config/setting_axes.cpp config/resolved.cpp)
target_include_directories(vibroshear_config PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vibroshear_config PUBLIC vibroshear_engine nlohmann_json::nlohmann_json
                      PRIVATE vibroshear_warnings)

# Statistics and derived physics: pure functions on numbers.
add_library(vibroshear_stats STATIC stats/statistics.cpp stats/analysis.cpp stats/summary.cpp stats/boundaries.cpp)
target_include_directories(vibroshear_stats PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vibroshear_stats PUBLIC vibroshear_config vibroshear_engine Eigen3::Eigen nlohmann_json::nlohmann_json
                      PRIVATE Boost::headers vibroshear_warnings)
# Bitwise-reproducible bootstrap across machines: no fused multiply-adds.
target_compile_options(vibroshear_stats PRIVATE -ffp-contract=off)

# The jobs of a sweep: the grid with stable ids, adaptive rounds, each job's step plan and
# cost, the shares of shards.
add_library(vibroshear_plan STATIC plan/grid.cpp plan/adaptive.cpp plan/job_plan.cpp plan/shards.cpp)
target_include_directories(vibroshear_plan PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vibroshear_plan PUBLIC vibroshear_config vibroshear_stats vibroshear_engine
                      PRIVATE vibroshear_warnings)

# HDF5: RAII wrappers, the results file, job records of the journal, CSV export.
add_library(vibroshear_io STATIC io/h5.cpp io/h5_data.cpp io/results_file.cpp io/results_jobs.cpp io/results_points.cpp
            io/results_phase_diagram.cpp io/provenance.cpp io/job_record.cpp io/export.cpp io/io_error.cpp)
target_include_directories(vibroshear_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vibroshear_io PUBLIC vibroshear_plan vibroshear_config vibroshear_stats hdf5::hdf5 hdf5::hdf5_hl
                      PRIVATE vibroshear_warnings)
target_link_libraries(vibroshear_io PRIVATE vibroshear_version_info)
# The build, recorded in every results file (root attribute build).
if(VIBROSHEAR_ARCH)
  set(_vibroshear_march "-march=${VIBROSHEAR_ARCH}")
elseif(VIBROSHEAR_NATIVE)
  set(_vibroshear_march "-march=native")
else()
  set(_vibroshear_march "no -march")
endif()
target_compile_definitions(vibroshear_io PRIVATE
  VIBROSHEAR_BUILD="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}, ${CMAKE_BUILD_TYPE}, ${_vibroshear_march}, MPI ${VIBROSHEAR_MPI}")
add_dependencies(vibroshear_io vibroshear_version)

# Running jobs: one job with checkpoints, the journal, the OpenMP scheduler, progress, and
# the commands that read a journal (status, rewindow).
add_library(vibroshear_run STATIC run/job_runner.cpp run/checkpoint.cpp run/journal.cpp run/sweep.cpp run/progress.cpp
            run/snapshot.cpp run/bench.cpp run/preflight.cpp run/status.cpp run/rewindow.cpp)
target_include_directories(vibroshear_run PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vibroshear_run PUBLIC vibroshear_io vibroshear_engine OpenMP::OpenMP_CXX
                      PRIVATE vibroshear_warnings vibroshear_arch)

# Beyond one workstation: the MPI farm and the merge of shards (docs/cluster.md).
add_library(vibroshear_cluster STATIC cluster/distributed.cpp cluster/merge.cpp)
target_include_directories(vibroshear_cluster PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vibroshear_cluster PUBLIC vibroshear_run
                      PRIVATE vibroshear_warnings vibroshear_arch)
if(VIBROSHEAR_MPI)
  # The farm (rank 0), the workers and their messages: the files that include mpi.h.
  target_sources(vibroshear_cluster PRIVATE cluster/mpi_wire.cpp cluster/mpi_farm.cpp cluster/mpi_worker.cpp)
  target_link_libraries(vibroshear_cluster PUBLIC MPI::MPI_C)
  # The C API only (OpenMPI's mpi.h would pull in the removed C++ bindings).
  set_source_files_properties(cluster/distributed.cpp cluster/mpi_wire.cpp cluster/mpi_farm.cpp cluster/mpi_worker.cpp
                              PROPERTIES COMPILE_DEFINITIONS "VIBROSHEAR_HAVE_MPI=1;OMPI_SKIP_MPICXX=1;MPICH_SKIP_MPICXX=1")
endif()

# The command line: main (the app, exit statuses, dispatch) and the subcommands by group.
add_executable(vibroshear cli/main.cpp cli/cli_support.cpp cli/sweep_commands.cpp cli/results_commands.cpp
               cli/check_commands.cpp)
target_link_libraries(vibroshear PRIVATE vibroshear_cluster CLI11::CLI11 vibroshear_warnings)
target_link_libraries(vibroshear PRIVATE vibroshear_version_info)
add_dependencies(vibroshear vibroshear_version)
set_target_properties(vibroshear PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

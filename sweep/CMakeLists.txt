# Everything around the engine: config, grid, statistics, HDF5, resume, CLI.

# Statistics and derived physics: pure functions on numbers.
add_library(vibroshear_stats STATIC statistics.cpp analysis.cpp summary.cpp)
target_include_directories(vibroshear_stats PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vibroshear_stats PUBLIC vibroshear_engine Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE Boost::headers vibroshear_warnings)
# Bitwise-reproducible bootstrap across machines: no fused multiply-adds.
target_compile_options(vibroshear_stats PRIVATE -ffp-contract=off)

# JSON config parsed once into typed structs, and its expansion into jobs.
add_library(vibroshear_config STATIC config.cpp grid.cpp adaptive.cpp)
target_include_directories(vibroshear_config PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vibroshear_config PUBLIC vibroshear_engine vibroshear_stats nlohmann_json::nlohmann_json
                      PRIVATE vibroshear_warnings)

# HDF5: RAII wrappers, the results file, job records of the journal, CSV export.
add_library(vibroshear_results STATIC h5.cpp results_file.cpp job_record.cpp export.cpp io_error.cpp)
target_include_directories(vibroshear_results PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vibroshear_results PUBLIC vibroshear_config vibroshear_stats hdf5::hdf5 hdf5::hdf5_hl
                      PRIVATE vibroshear_warnings)
target_link_libraries(vibroshear_results PRIVATE vibroshear_version_info)
# The build, recorded in every results file (root attribute build).
if(VIBROSHEAR_ARCH)
  set(_vibroshear_march "-march=${VIBROSHEAR_ARCH}")
elseif(VIBROSHEAR_NATIVE)
  set(_vibroshear_march "-march=native")
else()
  set(_vibroshear_march "no -march")
endif()
target_compile_definitions(vibroshear_results PRIVATE
  VIBROSHEAR_BUILD="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}, ${CMAKE_BUILD_TYPE}, ${_vibroshear_march}, MPI ${VIBROSHEAR_MPI}")
add_dependencies(vibroshear_results vibroshear_version)

# Running jobs: one job with checkpoints, the journal, the OpenMP scheduler, progress.
add_library(vibroshear_sweep STATIC job_runner.cpp checkpoint.cpp journal.cpp sweep.cpp progress.cpp snapshot.cpp bench.cpp
            preflight.cpp)
target_include_directories(vibroshear_sweep PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vibroshear_sweep PUBLIC vibroshear_results vibroshear_engine OpenMP::OpenMP_CXX
                      PRIVATE vibroshear_warnings vibroshear_arch)
# Shards, their merge and the MPI farm (docs/cluster.md).
target_sources(vibroshear_sweep PRIVATE distributed.cpp merge.cpp status.cpp rewindow.cpp)
if(VIBROSHEAR_MPI)
  target_link_libraries(vibroshear_sweep PUBLIC MPI::MPI_C)
  # The C API only (OpenMPI's mpi.h would pull in the removed C++ bindings).
  set_source_files_properties(distributed.cpp PROPERTIES COMPILE_DEFINITIONS
                              "VIBROSHEAR_HAVE_MPI=1;OMPI_SKIP_MPICXX=1;MPICH_SKIP_MPICXX=1")
endif()

add_executable(vibroshear main.cpp)
target_link_libraries(vibroshear PRIVATE vibroshear_sweep CLI11::CLI11 vibroshear_warnings)
target_link_libraries(vibroshear PRIVATE vibroshear_version_info)
add_dependencies(vibroshear vibroshear_version)
set_target_properties(vibroshear PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

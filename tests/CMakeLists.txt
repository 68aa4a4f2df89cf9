find_package(doctest REQUIRED)
include(doctest)

add_library(vibroshear_test_main OBJECT test_main.cpp)
target_link_libraries(vibroshear_test_main PUBLIC doctest::doctest)

# One executable per tier/module; each test case is its own ctest test.
function(vibroshear_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  # ctest splits a discovered test name at ';' and then runs no case for it, yet reports
  # it passed: refuse such names.
  foreach(source ${T_SOURCES})
    file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/${source} cases REGEX "TEST_CASE\\(\"[^\"]*;")
    if(cases)
      message(FATAL_ERROR "${source}: a TEST_CASE name with ';' (ctest would never run it): ${cases}")
    endif()
  endforeach()
  add_executable(${name} ${T_SOURCES} $<TARGET_OBJECTS:vibroshear_test_main>)
  target_link_libraries(${name} PRIVATE doctest::doctest ${T_LIBS} vibroshear_arch)
  target_compile_definitions(${name} PRIVATE
    VIBROSHEAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}" VIBROSHEAR_BINARY_DIR="${PROJECT_BINARY_DIR}"
    VIBROSHEAR_PYTHON="${VIBROSHEAR_PYTHON}")
  doctest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

# The git commit baked into results files: "-dirty" only for changes to the program's source.
add_test(NAME build.git_version
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_git_version.sh ${PROJECT_SOURCE_DIR} ${CMAKE_COMMAND})

set(VIBROSHEAR_PYTHON "/usr/bin/python3" CACHE FILEPATH "Python with numpy, h5py, matplotlib (Debian's)")
include(${CMAKE_CURRENT_SOURCE_DIR}/config_tests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/tools_tests.cmake)

vibroshear_test(test_engine
  SOURCES engine/test_contact.cpp engine/test_neighbours.cpp engine/test_forces.cpp engine/test_conservation.cpp
          engine/test_planes.cpp engine/test_scene.cpp engine/test_checkpoint.cpp engine/test_energy.cpp
          engine/test_friction.cpp
          engine/test_hertz.cpp engine/test_dispersity.cpp
  LIBS vibroshear_engine)
vibroshear_test(test_stats
  SOURCES test_statistics.cpp test_analysis.cpp test_summary.cpp
  LIBS vibroshear_stats)
# The statistics tests pin exact bootstrap values: their synthetic series must not
# depend on whether the compiler fuses multiply-adds (as the library itself).
target_compile_options(test_stats PRIVATE -ffp-contract=off)
vibroshear_test(test_config
  SOURCES test_config.cpp test_config_axes.cpp test_config_files.cpp test_grid.cpp test_adaptive.cpp
  LIBS vibroshear_plan)
vibroshear_test(test_results
  SOURCES test_h5.cpp test_job_record.cpp test_results_file.cpp test_export.cpp
  LIBS vibroshear_io)
include(${CMAKE_CURRENT_SOURCE_DIR}/results_tests.cmake)
# The Python checks of results_tests.cmake import the package from the checkout, as the
# tools' tests do (tools_tests.cmake).
set_property(TEST results_validate results_validate_no_series results_validator_rejects_broken_files
                  results_xarray_phase_diagram APPEND PROPERTY ENVIRONMENT "${VIBROSHEAR_PYTHONPATH}")
vibroshear_test(test_sweep
  SOURCES test_sweep_end_to_end.cpp test_sweep_resume.cpp test_sweep_checkpoint.cpp test_sweep_adaptive.cpp
          test_sweep_reports.cpp test_sweep_corners.cpp test_sweep_bench.cpp
  LIBS vibroshear_cluster)
# Faults a new user meets (docs/reliability.md), end to end through the executable.
vibroshear_test(test_faults
  SOURCES test_faults_journal.cpp test_faults_input.cpp test_faults_cli.cpp
  LIBS vibroshear_cluster)
add_dependencies(test_faults vibroshear)
# A sweep's results over a later, shorter window of its jobs (vibroshear rewindow).
vibroshear_test(test_rewindow
  SOURCES test_rewindow.cpp
  LIBS vibroshear_cluster)
add_dependencies(test_rewindow vibroshear)
# Shards, merge and the MPI farm (the MPI cases skip, with a message, without MPI or mpirun).
vibroshear_test(test_distributed
  SOURCES test_distributed.cpp
  LIBS vibroshear_cluster)

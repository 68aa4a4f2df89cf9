# Tests of the Python package vibroshear (tools/vibroshear/: the loader, plot, reproduce,
# render_snapshot, ...), each test case class one ctest test, tools.<class>. Included from
# tests/CMakeLists.txt; needs VIBROSHEAR_PYTHON (a python3 with numpy, h5py and
# matplotlib). CMAKE_CURRENT_LIST_DIR is this file's directory (tests/), wherever it is
# included from. The tests import the package from the checkout (PYTHONPATH=tools, as
# docs/python.md describes); tools.PackageInstall installs it into a fresh venv instead.
set(VIBROSHEAR_PYTHONPATH "PYTHONPATH=${CMAKE_CURRENT_LIST_DIR}/../tools")
# A test file run whole as the ctest test tools.<name>: labelled tools, within `timeout`
# seconds, from the build tree, the package on PYTHONPATH and the environment entries
# given after the timeout (MPLBACKEND=Agg, VIBROSHEAR_BIN=...).
function(vibroshear_tool_test name file timeout)
  add_test(NAME tools.${name} COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/${file}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set(environment "${VIBROSHEAR_PYTHONPATH}" ${ARGN})
  set_tests_properties(tools.${name} PROPERTIES LABELS "tools" TIMEOUT ${timeout} ENVIRONMENT "${environment}")
endfunction()
# The loader (test_loader.py), the figures (test_plot.py) and render_snapshot
# (test_render_snapshot.py) on synthetic files (tests/synthetic_results.py: with replicas
# and of the layout before /points).
foreach(file_case test_loader.py:LoaderTest test_plot.py:PlotResultsTest test_plot.py:PlotLogicTest
                  test_plot.py:PlotPointsTest test_plot.py:PlotFlagsTest test_plot.py:PlotErrorTest test_render_snapshot.py:RenderSnapshotTest)
  string(REPLACE ":" ";" file_case ${file_case})
  list(GET file_case 0 py_file)
  list(GET file_case 1 case)
  add_test(NAME tools.${case}
           COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/${py_file} -v ${case}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(tools.${case} PROPERTIES LABELS "tools" TIMEOUT 600
                       ENVIRONMENT "${VIBROSHEAR_PYTHONPATH};MPLBACKEND=Agg")
endforeach()
# The reader and the figures on files the C++ wrote: a tiny sweep with two replicas per
# point (run by the test, about a second) and make_sample_results's file
# (tests/results_tests.cmake makes it; fixture results_sample).
add_test(NAME tools.RealSweepTest
         COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_loader.py -v RealSweepTest
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tools.RealSweepTest PROPERTIES LABELS "tools" TIMEOUT 600
                     FIXTURES_REQUIRED results_sample
                     ENVIRONMENT "${VIBROSHEAR_PYTHONPATH};MPLBACKEND=Agg;VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>;VIBROSHEAR_SAMPLE_RESULTS=${CMAKE_CURRENT_BINARY_DIR}/sample_results.h5")
vibroshear_tool_test(AccuracyTool test_accuracy_tool.py 300)
# The CSV export read back with numpy.genfromtxt, pandas and the csv module, value by value
# against the results file (a tiny sweep run by the test; make_sample_results's file for a
# failure reason with a comma and quotes).
foreach(case TinySweepCsvTest SampleCsvTest)
  add_test(NAME tools.${case}
           COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_csv_export.py -v ${case}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(tools.${case} PROPERTIES LABELS "tools" TIMEOUT 600 FIXTURES_REQUIRED results_sample
                       ENVIRONMENT "${VIBROSHEAR_PYTHONPATH};VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>;VIBROSHEAR_SAMPLE_RESULTS=${CMAKE_CURRENT_BINARY_DIR}/sample_results.h5")
endforeach()
# vibroshear.snapshot_structure (layering, bond order, velocity profile) on synthetic
# snapshots with known answers (fcc, hcp, a dense disordered packing, shear profiles).
add_test(NAME tools.SnapshotStructure
         COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_snapshot_structure.py -v
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tools.SnapshotStructure PROPERTIES LABELS "tools" TIMEOUT 600 ENVIRONMENT "${VIBROSHEAR_PYTHONPATH};MPLBACKEND=Agg")
# A real sweep's snapshots read with ASE (skips, saying so, without python3-ase).
add_test(NAME tools.SnapshotAseTest
         COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_snapshots_ase.py -v
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tools.SnapshotAseTest PROPERTIES LABELS "tools" TIMEOUT 600
                     ENVIRONMENT "${VIBROSHEAR_PYTHONPATH};MPLBACKEND=Agg;VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>")
# vibroshear.compare_settings (numerical settings against a reference, as ensembles).
vibroshear_tool_test(CompareSettings test_compare_settings.py 120)
# vibroshear.reproduce (the study's claims against a results file): its helpers on
# constructed inputs (test_reproduce_helpers.py), the claims on synthetic files of known
# truth and on partial grids (test_reproduce_claims.py, tests/study_picture.py), files
# joined, the command line, and a tiny sweep through it (test_reproduce.py); the figures
# numbered as the study's, from time series, snapshots and polydisperse runs too
# (test_reproduce_figures.py).
foreach(file_case test_reproduce_helpers.py:HelpersTest test_reproduce_helpers.py:BimodalityTest
                  test_reproduce_helpers.py:BoundariesTest
                  test_reproduce_claims.py:StudyPictureTest test_reproduce_claims.py:BrokenPictureTest
                  test_reproduce_claims.py:PartialGridTest test_reproduce_claims.py:FairVerdictsTest
                  test_reproduce.py:StagesTest test_reproduce.py:CommandLineTest test_reproduce.py:RealSweepTest
                  test_reproduce_figures.py:FiguresTest)
  string(REPLACE ":" ";" file_case ${file_case})
  list(GET file_case 0 py_file)
  list(GET file_case 1 case)
  add_test(NAME tools.Reproduce${case}
           COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/${py_file} -v ${case}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(tools.Reproduce${case} PROPERTIES LABELS "tools" TIMEOUT 600
                       ENVIRONMENT "${VIBROSHEAR_PYTHONPATH};MPLBACKEND=Agg;VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>")
endforeach()
# vibroshear.compare_ensembles (vibroshear against LAMMPS, ensemble against ensemble).
vibroshear_tool_test(CompareEnsembles test_compare_ensembles.py 120)
# vibroshear.compare_windows (a rewindow file's shorter windows against the long ones, run by run).
vibroshear_tool_test(CompareWindows test_compare_windows.py 120)
# tools/lammps/reference.sh (one short LAMMPS run; skipped without lmp).
vibroshear_tool_test(LammpsReference test_lammps_reference.py 300)
# vibroshear.height_distribution (how H is distributed over an ensemble's runs, both programs).
vibroshear_tool_test(HeightDistribution test_height_distribution.py 300 "MPLBACKEND=Agg" "VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>")
# The package installed as docs/python.md says: a fresh venv in the build tree
# (--system-site-packages), pip install --no-build-isolation of tools/ offline, then
# import vibroshear, vibroshear.load and the console commands, without PYTHONPATH.
add_test(NAME tools.PackageInstall
         COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_package_install.py
                 ${CMAKE_CURRENT_BINARY_DIR}/sample_results.h5 ${CMAKE_CURRENT_BINARY_DIR}/package_install
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tools.PackageInstall PROPERTIES LABELS "tools" TIMEOUT 300 FIXTURES_REQUIRED results_sample)
# vibroshear.coverage (how often one run's and R replicas' intervals hold the others' mean).
vibroshear_tool_test(Coverage test_coverage.py 120 "VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>")
# vibroshear.validate on /boundaries (an adaptive tiny sweep, and copies broken on purpose).
vibroshear_tool_test(ValidateBoundaries test_validate_boundaries.py 120 "VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>")
# vibroshear.overlaps (peak overlaps against the bound and eq. (10.2); the fit).
vibroshear_tool_test(Overlaps test_overlaps.py 120 "VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>")
# vibroshear.cost (a sweep's particle-steps and hours per pressure and part; an adaptive tiny sweep).
vibroshear_tool_test(Cost test_cost.py 120 "VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>")
# Every test case class (class ...Test) of the files run case by case above is a ctest
# test: a class left out would never run.
foreach(py_file test_loader.py test_plot.py test_render_snapshot.py test_reproduce_helpers.py
                test_reproduce_claims.py test_reproduce.py test_reproduce_figures.py)
  file(STRINGS ${CMAKE_CURRENT_LIST_DIR}/${py_file} classes REGEX "^class [A-Za-z0-9_]+Test\\(")
  foreach(line ${classes})
    string(REGEX REPLACE "^class ([A-Za-z0-9_]+Test)\\(.*" "\\1" case "${line}")
    if(NOT TEST tools.${case} AND NOT TEST tools.Reproduce${case})
      message(FATAL_ERROR "tests/${py_file}: test case ${case} is not a ctest test (tests/tools_tests.cmake)")
    endif()
  endforeach()
endforeach()
# vibroshear.generality (a variant scene against the base one: mu0, c and the onsets).
vibroshear_tool_test(Generality test_generality.py 120 "VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>")
# vibroshear.hysteresis (runs started dense against runs started dilated).
vibroshear_tool_test(Hysteresis test_hysteresis.py 120 "MPLBACKEND=Agg" "VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>")
# vibroshear.branches (stays on the dense and dilated branches from H(t)).
vibroshear_tool_test(Branches test_branches.py 120 "VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>")

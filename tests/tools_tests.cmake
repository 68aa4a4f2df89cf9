# Tests of the Python package vibroshear (tools/vibroshear/: the loader, plot, reproduce,
# render_snapshot, ...), each test case class one ctest test, tools.<class>. Included from
# tests/CMakeLists.txt; needs VIBROSHEAR_PYTHON (a python3 with numpy, h5py and
# matplotlib). CMAKE_CURRENT_LIST_DIR is this file's directory (tests/), wherever it is
# included from. The tests import the package from the checkout (PYTHONPATH=tools, as
# docs/python.md describes); tools.PackageInstall installs it into a fresh venv instead.
set(VIBROSHEAR_PYTHONPATH "PYTHONPATH=${CMAKE_CURRENT_LIST_DIR}/../tools")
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
add_test(NAME tools.AccuracyTool COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_accuracy_tool.py WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tools.AccuracyTool PROPERTIES LABELS "tools" TIMEOUT 300 ENVIRONMENT "${VIBROSHEAR_PYTHONPATH}")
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
add_test(NAME tools.CompareSettings COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_compare_settings.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tools.CompareSettings PROPERTIES LABELS "tools" TIMEOUT 120 ENVIRONMENT "${VIBROSHEAR_PYTHONPATH}")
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
add_test(NAME tools.CompareEnsembles COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_compare_ensembles.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tools.CompareEnsembles PROPERTIES LABELS "tools" TIMEOUT 120 ENVIRONMENT "${VIBROSHEAR_PYTHONPATH}")
# vibroshear.compare_windows (a rewindow file's shorter windows against the long ones, run by run).
add_test(NAME tools.CompareWindows COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_compare_windows.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tools.CompareWindows PROPERTIES LABELS "tools" TIMEOUT 120 ENVIRONMENT "${VIBROSHEAR_PYTHONPATH}")
# tools/lammps/reference.sh (one short LAMMPS run; skipped without lmp).
add_test(NAME tools.LammpsReference COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_lammps_reference.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tools.LammpsReference PROPERTIES LABELS "tools" TIMEOUT 300 ENVIRONMENT "${VIBROSHEAR_PYTHONPATH}")
# vibroshear.height_distribution (how H is distributed over an ensemble's runs, both programs).
add_test(NAME tools.HeightDistribution COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_height_distribution.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tools.HeightDistribution PROPERTIES LABELS "tools" TIMEOUT 300
                     ENVIRONMENT "${VIBROSHEAR_PYTHONPATH};MPLBACKEND=Agg;VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>")
# The package installed as docs/python.md says: a fresh venv in the build tree
# (--system-site-packages), pip install --no-build-isolation of tools/ offline, then
# import vibroshear, vibroshear.load and the console commands, without PYTHONPATH.
add_test(NAME tools.PackageInstall
         COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_package_install.py
                 ${CMAKE_CURRENT_BINARY_DIR}/sample_results.h5 ${CMAKE_CURRENT_BINARY_DIR}/package_install
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tools.PackageInstall PROPERTIES LABELS "tools" TIMEOUT 300 FIXTURES_REQUIRED results_sample)
# vibroshear.coverage (how often one run's and R replicas' intervals hold the others' mean).
add_test(NAME tools.Coverage COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_coverage.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tools.Coverage PROPERTIES LABELS "tools" TIMEOUT 120
                     ENVIRONMENT "${VIBROSHEAR_PYTHONPATH};VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>")
# vibroshear.validate on /boundaries (an adaptive tiny sweep, and copies broken on purpose).
add_test(NAME tools.ValidateBoundaries COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_validate_boundaries.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tools.ValidateBoundaries PROPERTIES LABELS "tools" TIMEOUT 120
                     ENVIRONMENT "${VIBROSHEAR_PYTHONPATH};VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>")
# vibroshear.overlaps (peak overlaps against the bound and eq. (10.2); the fit).
add_test(NAME tools.Overlaps COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_overlaps.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tools.Overlaps PROPERTIES LABELS "tools" TIMEOUT 120
                     ENVIRONMENT "${VIBROSHEAR_PYTHONPATH};VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>")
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
add_test(NAME tools.Generality COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_generality.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tools.Generality PROPERTIES LABELS "tools" TIMEOUT 120
                     ENVIRONMENT "${VIBROSHEAR_PYTHONPATH};VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>")
# vibroshear.hysteresis (runs started dense against runs started dilated).
add_test(NAME tools.Hysteresis COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_hysteresis.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tools.Hysteresis PROPERTIES LABELS "tools" TIMEOUT 120
                     ENVIRONMENT "${VIBROSHEAR_PYTHONPATH};MPLBACKEND=Agg;VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>")
# vibroshear.branches (stays on the dense and dilated branches from H(t)).
add_test(NAME tools.Branches COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_branches.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tools.Branches PROPERTIES LABELS "tools" TIMEOUT 120
                     ENVIRONMENT "${VIBROSHEAR_PYTHONPATH};VIBROSHEAR_BIN=$<TARGET_FILE:vibroshear>")

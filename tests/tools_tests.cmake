# Tests of the figure tools (tools/plot_results.py, tools/render_snapshot.py).
# Included from tests/CMakeLists.txt; needs VIBROSHEAR_PYTHON (a python3 with numpy,
# h5py and matplotlib). Each test case class is one ctest test. CMAKE_CURRENT_LIST_DIR
# is this file's directory (tests/), wherever it is included from.
foreach(case PlotResultsTest PlotLogicTest PlotErrorTest RenderSnapshotTest)
  add_test(NAME tools.${case}
           COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/test_tools.py -v ${case}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(tools.${case} PROPERTIES LABELS "tools" TIMEOUT 600
                       ENVIRONMENT "MPLBACKEND=Agg")
endforeach()

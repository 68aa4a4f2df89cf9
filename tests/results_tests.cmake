# The results file seen from Python: make_sample_results writes the hand-built sweep of
# sample_results.hpp (with and without time series), then vibroshear.validate must
# accept both and reject broken copies, and xarray (engine h5netcdf) must open
# /phase_diagram as a grid labelled by p, f, A. Included from tests/CMakeLists.txt.
add_executable(make_sample_results ${CMAKE_CURRENT_LIST_DIR}/make_sample_results.cpp)
target_include_directories(make_sample_results PRIVATE ${CMAKE_CURRENT_LIST_DIR})
target_compile_features(make_sample_results PRIVATE cxx_std_20)
target_link_libraries(make_sample_results PRIVATE vibroshear_io vibroshear_warnings)

set(VIBROSHEAR_SAMPLE_RESULTS ${CMAKE_CURRENT_BINARY_DIR}/sample_results.h5)
set(VIBROSHEAR_SAMPLE_RESULTS_NO_SERIES ${CMAKE_CURRENT_BINARY_DIR}/sample_results_no_series.h5)
set(_results_py ${CMAKE_CURRENT_LIST_DIR}/test_results_python.py)

add_test(NAME results_sample_file COMMAND make_sample_results ${VIBROSHEAR_SAMPLE_RESULTS})
add_test(NAME results_sample_file_no_series
         COMMAND make_sample_results ${VIBROSHEAR_SAMPLE_RESULTS_NO_SERIES} --no-series)
set_tests_properties(results_sample_file results_sample_file_no_series PROPERTIES FIXTURES_SETUP results_sample)

add_test(NAME results_validate
         COMMAND ${VIBROSHEAR_PYTHON} -m vibroshear.validate ${VIBROSHEAR_SAMPLE_RESULTS})
add_test(NAME results_validate_no_series
         COMMAND ${VIBROSHEAR_PYTHON} -m vibroshear.validate ${VIBROSHEAR_SAMPLE_RESULTS_NO_SERIES})
add_test(NAME results_validator_rejects_broken_files
         COMMAND ${VIBROSHEAR_PYTHON} ${_results_py} ${VIBROSHEAR_SAMPLE_RESULTS}
                 ${VIBROSHEAR_SAMPLE_RESULTS_NO_SERIES} ValidateTests)
add_test(NAME results_xarray_phase_diagram
         COMMAND ${VIBROSHEAR_PYTHON} ${_results_py} ${VIBROSHEAR_SAMPLE_RESULTS}
                 ${VIBROSHEAR_SAMPLE_RESULTS_NO_SERIES} XarrayTests)
set_tests_properties(results_validate results_validate_no_series results_validator_rejects_broken_files
                     results_xarray_phase_diagram PROPERTIES FIXTURES_REQUIRED results_sample)

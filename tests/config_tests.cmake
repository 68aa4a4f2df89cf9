# The config schema check: results_schema/config.schema.json is a valid schema, every
# configs/*.json passes it, and known-bad configs are rejected. Included from tests/CMakeLists.txt.
add_test(NAME config_schema
         COMMAND ${VIBROSHEAR_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_config_schema.py ${PROJECT_SOURCE_DIR})

# One GoogleTest binary for every unit, property and CLI test, registered with CTest. The folders
# mirror lib/ (a module's tests) and cmd/ (the command line's, run on real files); support/
# holds what they share.
file(GLOB_RECURSE LENSMAP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(lensmap_tests ${LENSMAP_TEST_SOURCES})
target_include_directories(lensmap_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(lensmap_tests PRIVATE lensmap_lib GTest::gtest GTest::gtest_main
  nlohmann_json::nlohmann_json PkgConfig::OIIO PkgConfig::PNG draco::draco meshoptimizer::meshoptimizer)
# The paths the tests run from reach support/test_paths.cpp alone.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/support/test_paths.cpp PROPERTIES
  COMPILE_DEFINITIONS "LENSMAP_TEST_EXE=\"$<TARGET_FILE:lensmap>\";LENSMAP_TEST_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
add_dependencies(lensmap_tests lensmap)
include(GoogleTest)
gtest_discover_tests(lensmap_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "LENSMAP_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp")

# Plain CLI checks on usage and exit codes.
add_test(NAME cli.help COMMAND lensmap --help)
set_tests_properties(cli.help PROPERTIES PASS_REGULAR_EXPRESSION "trace.*stability")
add_test(NAME cli.unknown_subcommand COMMAND lensmap frobnicate)
set_tests_properties(cli.unknown_subcommand PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.version COMMAND lensmap --version)
set_tests_properties(cli.version PROPERTIES PASS_REGULAR_EXPRESSION "lensmap ${PROJECT_VERSION}")

# data/scene.schema.json against every bundled scene and the cases of scenefile/schema_cases.json
# (the loader is held to the same cases by scenefile/schema_cases_test.cpp), with Debian's
# python3-jsonschema (scripts/bootstrap.sh installs it).
find_program(LENSMAP_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(LENSMAP_SYSTEM_PYTHON3)
  add_test(NAME scene.schema COMMAND ${LENSMAP_SYSTEM_PYTHON3}
    ${CMAKE_CURRENT_SOURCE_DIR}/scenefile/schema_test.py ${PROJECT_SOURCE_DIR})
else()
  message(WARNING "/usr/bin/python3 not found: the scene.schema test is not registered")
endif()

# A smoke run of the seeded mutation campaign on the release build (the full campaign, 1500+
# cases, runs under the sanitizer build: CONTRIBUTING.md).
add_test(NAME mutation.smoke
  COMMAND ${LENSMAP_SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/cmd/mutation_campaign.py
          --exe $<TARGET_FILE:lensmap> --cases 120 --seed 11 --jobs 1 --timeout 120)
set_tests_properties(mutation.smoke PROPERTIES TIMEOUT 1200)

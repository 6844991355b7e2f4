# Google Benchmark executables: built with the project, never run by the tests.
file(GLOB LENSMAP_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${LENSMAP_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  # (build_note.cpp: the build type said at start, Debian's libbenchmark claiming DEBUG.)
  add_executable(${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/build_note.cpp)
  target_link_libraries(${name} PRIVATE lensmap_lib benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE LENSMAP_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
    LENSMAP_BUILD_TYPE="$<IF:$<CONFIG:>,none,$<CONFIG>>")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endforeach()

# The note at the start of every benchmark's output (build_note.cpp), checked on one of them.
if(LENSMAP_BUILD_TESTS)
  add_test(NAME bench.build_note COMMAND fit_bench --benchmark_filter=^none$)
  set_tests_properties(bench.build_note PROPERTIES PASS_REGULAR_EXPRESSION
    "lensmap bench: this benchmark and lensmap are built as [A-Za-z]+ \\(assertions off\\)")
endif()

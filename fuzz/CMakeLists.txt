# libFuzzer targets (clang only): build with `cmake --preset fuzz`, run with scripts/fuzz.
# The libraries are compiled with -fsanitize=fuzzer-no-link (coverage) and ASan + UBSan by the
# preset; only these executables link libFuzzer's main.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SAFEFORM_BUILD_FUZZERS needs clang (libFuzzer); use `cmake --preset fuzz`")
endif()

# safeform_add_fuzzer(NAME SOURCE LIBS...): fuzz target bin/NAME.
function(safeform_add_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} safeform_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

safeform_add_fuzzer(scenario_fuzz scenario_fuzz.cpp safeform::scenario)
safeform_add_fuzzer(tree_fuzz tree_fuzz.cpp safeform::control)
safeform_add_fuzzer(validate_fuzz validate_fuzz.cpp safeform::scenario)
target_compile_definitions(validate_fuzz PRIVATE SAFEFORM_TREES_DIR="${PROJECT_SOURCE_DIR}/trees")

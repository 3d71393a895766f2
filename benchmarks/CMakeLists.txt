find_package(benchmark REQUIRED)
find_package(ALGLIB REQUIRED)

add_library(safeform_bench_support INTERFACE)
target_include_directories(safeform_bench_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(qp_bench qp_bench.cpp)
target_include_directories(qp_bench PRIVATE ${ALGLIB_INCLUDE_DIRS})
target_link_libraries(qp_bench PRIVATE safeform::safeform safeform_bench_support ${ALGLIB_LIB}
                      benchmark::benchmark fmt::fmt safeform_warnings)

add_executable(geometry_bench geometry_bench.cpp)
target_link_libraries(geometry_bench PRIVATE safeform::safeform safeform_bench_support Boost::headers
                      benchmark::benchmark safeform_warnings)

add_executable(controller_bench controller_bench.cpp)
target_link_libraries(controller_bench PRIVATE safeform::safeform safeform_bench_support
                      benchmark::benchmark safeform_warnings)

add_executable(perception_bench perception_bench.cpp)
target_link_libraries(perception_bench PRIVATE safeform::safeform safeform_bench_support
                      benchmark::benchmark safeform_warnings)
target_compile_definitions(perception_bench
                           PRIVATE SAFEFORM_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")

add_executable(planning_bench planning_bench.cpp)
target_link_libraries(planning_bench PRIVATE safeform::safeform benchmark::benchmark
                      safeform_warnings)

add_executable(scale_bench scale_bench.cpp)
target_link_libraries(scale_bench PRIVATE safeform::safeform benchmark::benchmark safeform_warnings)

# ORCA side by side (benchmarks/orca_bench.cpp): built only from an RVO2 checkout that you give,
# -DSAFEFORM_RVO2_DIR=/path/to/RVO2 (https://github.com/snape/RVO2; nothing of it is in this
# repository).
set(SAFEFORM_RVO2_DIR "" CACHE PATH "An RVO2 checkout, for the ORCA benchmark (optional)")
if(SAFEFORM_RVO2_DIR)
  file(GLOB rvo2_sources "${SAFEFORM_RVO2_DIR}/src/*.cc")
  if(NOT rvo2_sources OR NOT EXISTS "${SAFEFORM_RVO2_DIR}/src/RVO.h")
    message(FATAL_ERROR "SAFEFORM_RVO2_DIR=${SAFEFORM_RVO2_DIR} is not an RVO2 checkout "
                        "(no src/RVO.h and src/*.cc)")
  endif()
  add_executable(orca_bench orca_bench.cpp ${rvo2_sources})
  target_include_directories(orca_bench SYSTEM PRIVATE "${SAFEFORM_RVO2_DIR}/src")
  target_link_libraries(orca_bench PRIVATE benchmark::benchmark)
  target_compile_features(orca_bench PRIVATE cxx_std_20)
endif()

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

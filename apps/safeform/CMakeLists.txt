find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
add_executable(safeform_cli main.cpp campaign.cpp demo.cpp run.cpp staged_folder.cpp svg.cpp table1.cpp
                            tree.cpp)
set_target_properties(safeform_cli PROPERTIES OUTPUT_NAME safeform)
target_link_libraries(safeform_cli PRIVATE safeform::safeform CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json Threads::Threads safeform_warnings)
install(TARGETS safeform_cli)

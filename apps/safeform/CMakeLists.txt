find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
add_executable(safeform_cli main.cpp campaign.cpp demo.cpp python_tools.cpp run.cpp run_folder.cpp
                            staged_folder.cpp svg.cpp table1.cpp tree.cpp)
set_target_properties(safeform_cli PROPERTIES OUTPUT_NAME safeform)
target_link_libraries(safeform_cli PRIVATE safeform::safeform CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json Threads::Threads safeform_warnings)
install(TARGETS safeform_cli)
# `safeform plot` and `safeform replay` run the Python package's tools with this interpreter, and
# find the package in this build tree when the build has it (docs/python.md).
if(Python_EXECUTABLE)
  set(SAFEFORM_PYTHON "${Python_EXECUTABLE}")
else()
  set(SAFEFORM_PYTHON python3)
endif()
target_compile_definitions(safeform_cli PRIVATE SAFEFORM_PYTHON="${SAFEFORM_PYTHON}")
if(SAFEFORM_BUILD_PYTHON)
  target_compile_definitions(safeform_cli PRIVATE
    SAFEFORM_PYTHON_BUILD_DIR="${PROJECT_BINARY_DIR}/python")
endif()

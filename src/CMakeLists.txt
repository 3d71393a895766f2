find_package(Threads REQUIRED)

# One library per module; see docs/architecture.md for the layering (checked by scripts/check-layering).
safeform_add_module(core
  SOURCES core/angles.cpp core/random.cpp core/parallel.cpp core/text_file.cpp
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS Threads::Threads)

safeform_add_module(geometry
  SOURCES geometry/polygon.cpp geometry/signed_distance.cpp geometry/raycast.cpp
          geometry/convex_hull.cpp geometry/lattice_index.cpp geometry/neighbor_grid.cpp
  PUBLIC_DEPS safeform::core
  PRIVATE_DEPS fmt::fmt)

safeform_add_module(qp
  SOURCES qp/dense_qp.cpp qp/planar_qp.cpp
  PUBLIC_DEPS safeform::core
  PRIVATE_DEPS fmt::fmt)

safeform_add_module(barrier
  SOURCES barrier/barrier.cpp
  PUBLIC_DEPS safeform::geometry)

safeform_add_module(perception
  SOURCES perception/lidar.cpp perception/clustering.cpp perception/tracker.cpp
  PUBLIC_DEPS safeform::geometry)

safeform_add_module(planning
  SOURCES planning/occupancy_grid.cpp planning/grid_search.cpp
  PUBLIC_DEPS safeform::geometry
  PRIVATE_DEPS fmt::fmt)

find_package(tinyxml2 REQUIRED)
safeform_add_module(behavior
  SOURCES behavior/blackboard.cpp behavior/tree_node.cpp behavior/builtin_nodes.cpp
          behavior/factory.cpp
  PUBLIC_DEPS safeform::core
  PRIVATE_DEPS fmt::fmt tinyxml2::tinyxml2)

# The default behavior tree is compiled in, so the controller works wherever it is installed.
file(READ ${PROJECT_SOURCE_DIR}/trees/formation.xml SAFEFORM_FORMATION_TREE_XML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/trees/formation.xml)
configure_file(control/default_tree.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/default_tree.cpp @ONLY)
safeform_add_module(control
  SOURCES control/agent_io.cpp control/registry.cpp control/distributed_cbf.cpp
          control/rigid_elastic.cpp control/distributed_mpc.cpp
          control/speed_limit.cpp
          control/composed.cpp control/composed_nodes.cpp ${CMAKE_CURRENT_BINARY_DIR}/default_tree.cpp
  PUBLIC_DEPS safeform::geometry safeform::qp safeform::barrier safeform::behavior
              safeform::planning
  PRIVATE_DEPS fmt::fmt)

safeform_add_module(comm
  SOURCES comm/network.cpp
  PUBLIC_DEPS safeform::control
  PRIVATE_DEPS fmt::fmt)

safeform_add_module(sim
  SOURCES sim/world.cpp sim/simulation.cpp
  PUBLIC_DEPS safeform::geometry safeform::perception safeform::control safeform::comm
  PRIVATE_DEPS fmt::fmt)

find_package(nlohmann_json 3 REQUIRED)
safeform_add_module(metrics
  SOURCES metrics/metrics.cpp
  PUBLIC_DEPS safeform::sim
  PRIVATE_DEPS nlohmann_json::nlohmann_json)

find_package(yaml-cpp REQUIRED)
safeform_add_module(scenario
  SOURCES scenario/scenario.cpp
  PUBLIC_DEPS safeform::sim safeform::control
  PRIVATE_DEPS fmt::fmt yaml-cpp)

find_package(SQLite3 REQUIRED)
safeform_add_module(campaign
  SOURCES campaign/generators.cpp campaign/campaign.cpp campaign/store.cpp
  PUBLIC_DEPS safeform::scenario safeform::metrics
  PRIVATE_DEPS fmt::fmt nlohmann_json::nlohmann_json SQLite::SQLite3)

# The shipped scenarios and pattern libraries are embedded in the library, so `interrap run` works
# from any directory without installed data.
set(embedded_paths
  domains/forks/scenarios/default.yaml domains/forks/scenarios/tiny.yaml domains/forks/scenarios/crowded.yaml
  domains/forks/patterns/common.pob domains/forks/patterns/grid.pob domains/forks/patterns/khepera.pob
  domains/forks/patterns/orders.pob domains/forks/patterns/plan.pob domains/forks/plans/forks.bindings
  domains/forks/plans/forks.hddl
  # The shipped broker configuration, which `interrap run --processes` starts mosquitto with.
  cooperation/mqtt/broker/mosquitto.conf cooperation/mqtt/broker/acl)
set(embedded_sources "")
foreach(relative ${embedded_paths})
  list(APPEND embedded_sources ${PROJECT_SOURCE_DIR}/${relative})
endforeach()
set(embedded_files ${CMAKE_CURRENT_BINARY_DIR}/generated/embedded_files.cpp)
string(REPLACE ";" "," embedded_list "${embedded_paths}")
add_custom_command(OUTPUT ${embedded_files}
  COMMAND ${CMAKE_COMMAND} -DFILES=${embedded_list} -DROOT=${PROJECT_SOURCE_DIR} -DOUTPUT=${embedded_files}
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
  DEPENDS ${embedded_sources} ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
  COMMENT "Embedding scenarios and pattern libraries" VERBATIM)

interrap_add_layer(domains
  SOURCES primitives.cpp scenario.cpp faults.cpp dock_state.cpp embedded.cpp simulation.cpp agent_runtime.cpp forks_problem.cpp ${embedded_files}
          yaml_tree.cpp
          grid/grid_world.cpp
          khepera/khepera_robot.cpp khepera/khepera_world.cpp khepera/khepera_interface.cpp world.cpp
          forks/dock_floor.cpp forks/forks_agent.cpp forks/forks_contractor.cpp forks/forks_cooperation.cpp order_feasibility.cpp
  DEPENDS interrap::reactor interrap::planner interrap::cooperation box2d::box2d fcl
  PRIVATE_DEPENDS yaml-cpp)
add_subdirectory(warehouse)
add_subdirectory(remote)

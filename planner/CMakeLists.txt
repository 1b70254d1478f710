interrap_add_layer(planner
  SOURCES hddl_parser.cpp hddl_checker.cpp htn_model.cpp htn_planner.cpp ipc_plan.cpp plan_verifier.cpp
          plan_compiler.cpp floor.cpp floor_geometry.cpp motion_planner.cpp planning_component.cpp
          binding_table.cpp
  DEPENDS interrap::kb interrap::reactor fcl ${OMPL_LIBRARIES})
# OMPL 1.5 exports variables, not a target (cmake/InterrapDependencies.cmake finds it). Its headers are
# system headers here so that -Wextra -Wpedantic judge only our code.
target_include_directories(interrap_planner SYSTEM PUBLIC ${OMPL_INCLUDE_DIRS})

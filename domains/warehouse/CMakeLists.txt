# The warehouse application's library: movingai map and scenario readers, the MAPF solution validator,
# LaCAM3's result format and the fleet of INTERRAP agents. It uses only the toolkit's public headers.
# Headers are included as "warehouse/...", the same path from the source tree as from an installed
# toolkit.
find_package(Threads REQUIRED)
interrap_add_layer(warehouse
  SOURCES movingai.cpp validator.cpp lacam_result.cpp route_planner.cpp agent_body.cpp
          step_negotiation.cpp guide_paths.cpp configuration_search.cpp fleet.cpp lifelong.cpp
          replay_svg.cpp replay_html.cpp
  DEPENDS interrap::kb interrap::reactor interrap::cooperation Threads::Threads)
target_include_directories(interrap_warehouse PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/domains>)

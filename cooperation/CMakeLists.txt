interrap_add_layer(cooperation
  SOURCES message.cpp transport.cpp contract_net.cpp wait_graph.cpp wait_probe.cpp
  DEPENDS interrap::kb interrap::planner)
add_subdirectory(mqtt)

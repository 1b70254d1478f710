add_executable(bbc_bench bbc_bench.cpp)
target_link_libraries(bbc_bench PRIVATE interrap::reactor benchmark::benchmark)

# The side-by-side comparison with BehaviorTree.CPP 4 (issue 16), only where it is installed: it is not
# a Debian package, and nothing else depends on it.
find_package(behaviortree_cpp 4 QUIET)
if(behaviortree_cpp_FOUND)
  add_executable(bbc_vs_behaviortree bbc_vs_behaviortree.cpp)
  target_link_libraries(bbc_vs_behaviortree PRIVATE interrap::reactor benchmark::benchmark BT::behaviortree_cpp)
  message(STATUS "BehaviorTree.CPP ${behaviortree_cpp_VERSION} found: building bench/bbc/bbc_vs_behaviortree")
else()
  message(STATUS "BehaviorTree.CPP 4 not found: bench/bbc/bbc_vs_behaviortree is not built")
endif()

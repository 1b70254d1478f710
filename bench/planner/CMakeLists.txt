add_executable(planner_bench hddl_bench.cpp)
target_link_libraries(planner_bench PRIVATE interrap::planner benchmark::benchmark)
target_compile_definitions(planner_bench PRIVATE INTERRAP_DATA_DIR="${INTERRAP_DATA_DIR}")

add_executable(compile_bench compile_bench.cpp)
target_link_libraries(compile_bench PRIVATE interrap::planner benchmark::benchmark)
target_compile_definitions(compile_bench PRIVATE INTERRAP_DATA_DIR="${INTERRAP_DATA_DIR}")

add_executable(motion_bench motion_bench.cpp)
target_link_libraries(motion_bench PRIVATE interrap::planner interrap::domains benchmark::benchmark)
# The OMPL benchmark log goes into the build tree by default, never the sources.
target_compile_definitions(motion_bench PRIVATE INTERRAP_MOTION_LOG="${CMAKE_CURRENT_BINARY_DIR}/motion_bench.log")

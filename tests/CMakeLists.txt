include(GoogleTest)

# interrap_add_test(NAME SOURCES... [LIBS ...] [LABELS ...]): one GoogleTest program, its tests
# registered with ctest. Label `tsan`: run under ThreadSanitizer by `scripts/quickstart.sh tsan`.
function(interrap_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    INTERRAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" INTERRAP_DATA_DIR="${INTERRAP_DATA_DIR}"
    INTERRAP_CLI="$<TARGET_FILE:interrap>")
  if(ARG_LABELS)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS "${ARG_LABELS}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  endif()
endfunction()

interrap_add_test(kb_test SOURCES kb/term_test.cpp kb/fact_base_test.cpp kb/query_test.cpp kb/parser_test.cpp
  kb/blackboard_test.cpp kb/input_file_test.cpp LIBS interrap::kb)
interrap_add_test(kb_term_ownership_test SOURCES kb/term_ownership_test.cpp LIBS interrap::kb LABELS tsan)
interrap_add_test(cli_test SOURCES cli/cli_test.cpp LIBS interrap::kb)
add_dependencies(cli_test interrap)

# The access rules of the blackboard are compile-time rules: a BehaviourView cannot name the mental
# model. The positive control proves the file compiles when it stays within its rights, so the
# negative test fails for the right reason only.
foreach(variant allowed forbidden_mental forbidden_social planning_writes_world)
  add_executable(kb_access_${variant} EXCLUDE_FROM_ALL compile_fail/blackboard_access.cpp)
  target_link_libraries(kb_access_${variant} PRIVATE interrap::kb)
  string(TOUPPER ${variant} define)
  target_compile_definitions(kb_access_${variant} PRIVATE ACCESS_${define})
  add_test(NAME kb_access_${variant}
    COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target kb_access_${variant})
  set_tests_properties(kb_access_${variant} PROPERTIES RESOURCE_LOCK build_tree)
  if(NOT variant STREQUAL "allowed")
    set_tests_properties(kb_access_${variant} PROPERTIES WILL_FAIL TRUE)
  endif()
endforeach()

# find_package(interrap) from a staged install, as another project would use the toolkit.
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer -DSANITIZE=${INTERRAP_SANITIZE} -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
set_tests_properties(install_consumer PROPERTIES RESOURCE_LOCK build_tree TIMEOUT 600)

interrap_add_test(reactor_test SOURCES reactor/fig6_episode_test.cpp LIBS interrap::reactor interrap::domains)
interrap_add_test(bbc_test SOURCES reactor/bbc_test.cpp LIBS interrap::reactor interrap::domains)
interrap_add_test(threaded_agents_test SOURCES reactor/threaded_agents_test.cpp LIBS interrap::reactor
  LABELS tsan)

interrap_add_test(pattern_corpus_test SOURCES reactor/pattern_corpus_test.cpp LIBS interrap::reactor interrap::domains)
add_dependencies(pattern_corpus_test interrap)
interrap_add_test(grid_world_test SOURCES domains/grid_world_test.cpp LIBS interrap::domains)

interrap_add_test(scenario_test SOURCES domains/scenario_test.cpp LIBS interrap::domains)
interrap_add_test(khepera_test SOURCES domains/khepera_test.cpp LIBS interrap::domains)

interrap_add_test(planner_test SOURCES planner/hddl_test.cpp LIBS interrap::planner)
interrap_add_test(forklift_test SOURCES domains/forklift_test.cpp domains/order_feasibility_test.cpp
  LIBS interrap::domains)
interrap_add_test(forks_plan_test SOURCES planner/forks_plan_test.cpp LIBS interrap::planner interrap::domains)
interrap_add_test(motion_test SOURCES planner/motion_test.cpp LIBS interrap::planner interrap::domains)

interrap_add_test(compile_test SOURCES planner/compile_test.cpp LIBS interrap::planner)
interrap_add_test(plan_execute_test SOURCES planner/plan_execute_test.cpp LIBS interrap::cooperation interrap::planner interrap::domains)
interrap_add_test(regression_test SOURCES reliability/regression_test.cpp LIBS interrap::domains)
interrap_add_test(cooperation_test SOURCES cooperation/message_test.cpp cooperation/transport_test.cpp
  cooperation/contract_net_test.cpp cooperation/contract_net_invariant_test.cpp cooperation/wait_graph_test.cpp
  cooperation/wait_probe_test.cpp
  LIBS interrap::cooperation)
# joint_plan_test runs `interrap run --trace` for its golden trace.
interrap_add_test(joint_plan_test SOURCES cooperation/joint_plan_test.cpp cooperation/cc_agent_test.cpp
  LIBS interrap::cooperation interrap::planner interrap::domains)
add_dependencies(joint_plan_test interrap)
interrap_add_test(fault_test SOURCES domains/fault_test.cpp LIBS interrap::domains)
# The synchronous step on several threads (RunOptions::agent_threads): also a ThreadSanitizer test.
interrap_add_test(synchronous_step_test SOURCES domains/synchronous_step_test.cpp
  LIBS interrap::cooperation interrap::planner interrap::domains LABELS tsan)

# tests/cli: the pictures, replay page, progress bar and benchmark report of the CLI (cli/render.h,
# cli/progress.h, cli/bench_report.h), called directly.
interrap_add_test(cli_render_test SOURCES cli/render_test.cpp
  LIBS interrap_cli_support interrap::domains nlohmann_json::nlohmann_json)
# cli_test runs `interrap bench`: whether the benchmarks are configured, and one to run.
if(INTERRAP_BUILD_BENCHMARKS)
  target_compile_definitions(cli_test PRIVATE INTERRAP_BENCHMARKS=1 INTERRAP_KB_BENCH="$<TARGET_FILE:kb_bench>")
else()
  target_compile_definitions(cli_test PRIVATE INTERRAP_BENCHMARKS=0 INTERRAP_KB_BENCH="")
endif()
# The replay page in headless Chromium; skips with a message where no chromium binary is found. The
# screenshot stays in the build tree (tests/artefacts/replay_tiny.png).
interrap_add_test(cli_browser_test SOURCES cli/browser_test.cpp LIBS interrap::kb)
add_dependencies(cli_browser_test interrap)
target_compile_definitions(cli_browser_test PRIVATE INTERRAP_TEST_ARTEFACTS="${CMAKE_CURRENT_BINARY_DIR}/artefacts")
interrap_add_test(fault_invariants_test SOURCES reliability/fault_invariants_test.cpp LIBS interrap::cooperation interrap::planner interrap::domains)
interrap_add_test(collect_run_test SOURCES reliability/collect_run_test.cpp LIBS interrap::cooperation interrap::planner interrap::domains)
# The soak run: 10,000 simulated seconds per world, memory flat (docs/reliability.md). Label `soak`, not
# in the default run: `ctest -L soak` runs it, the suite's invocations exclude it with -LE soak.
add_executable(soak_test reliability/soak_test.cpp)
target_link_libraries(soak_test PRIVATE interrap::cooperation interrap::planner interrap::domains GTest::gtest
                                        GTest::gtest_main)
target_compile_definitions(soak_test PRIVATE INTERRAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(soak_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 3600 LABELS soak)
# CompiledQuery against kb::solve: the same solutions in the same order (bench/bbc relies on it).
interrap_add_test(compiled_query_test SOURCES kb/compiled_query_test.cpp LIBS interrap::kb)
# interrap tune: the parameter file, a tiny tuning run on tiny.yaml, deterministic evaluations.
interrap_add_test(cli_tune_test SOURCES cli/tune_test.cpp LIBS interrap::reactor)
interrap_add_test(paired_comparison_test SOURCES cli/paired_comparison_test.cpp LIBS interrap_cli_support)
add_dependencies(cli_tune_test interrap)
interrap_add_test(movingai_test SOURCES domains/movingai_test.cpp LIBS interrap::warehouse)
# MqttTransport against a real mosquitto each test starts on a free loopback port (cooperation/mqtt/);
# skips only where no broker can start, and fails then under CI=true.
interrap_add_test(mqtt_transport_test SOURCES cooperation/mqtt_transport_test.cpp
  LIBS interrap::mqtt PkgConfig::MOSQUITTO)
# The fleet in processes (domains/remote/): the protocol, and `interrap run --processes` with a real
# broker and real processes against the run in one process; skips only where no mosquitto is installed.
interrap_add_test(remote_protocol_test SOURCES domains/remote_protocol_test.cpp LIBS interrap::remote)
interrap_add_test(processes_test SOURCES cooperation/processes_test.cpp LIBS interrap::mqtt interrap::remote)
add_dependencies(processes_test interrap)

# The warehouse fleet (issue 19): one-shot runs checked by the independent validator, and the CLI.
interrap_add_test(fleet_test SOURCES mapf/fleet_test.cpp LIBS interrap::warehouse)
interrap_add_test(route_planner_test SOURCES mapf/route_planner_test.cpp LIBS interrap::warehouse)
interrap_add_test(mapf_cli_test SOURCES mapf/mapf_cli_test.cpp LIBS interrap::warehouse)
interrap_add_test(step_negotiation_test SOURCES mapf/step_negotiation_test.cpp LIBS interrap::warehouse)
interrap_add_test(lifelong_test SOURCES mapf/lifelong_test.cpp LIBS interrap::warehouse)
interrap_add_test(mapf_threads_test SOURCES mapf/mapf_threads_test.cpp LIBS interrap::warehouse LABELS tsan)
# The lifelong fleet's memory over 5,000 steps: label soak, out of the default run (ctest -L soak).
interrap_add_test(lifelong_soak_test SOURCES mapf/lifelong_soak_test.cpp LIBS interrap::warehouse LABELS soak)
add_dependencies(mapf_cli_test interrap)

cmake_minimum_required(VERSION 3.25)
project(interrap_consumer LANGUAGES CXX)
find_package(interrap REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE interrap::kb)
# An agent with a BBC and a PBC over a world of its own, from the installed headers alone: the toolkit
# needs nothing of domains/.
add_executable(consumer_agent agent.cpp)
target_link_libraries(consumer_agent PRIVATE interrap::planner interrap::reactor interrap::kb)

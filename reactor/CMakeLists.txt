# The BBC layer. WorkerPool (worker_pool.h) runs agents' cycles on threads: Threads.
find_package(Threads REQUIRED)
interrap_add_layer(reactor
  SOURCES pattern.cpp pattern_parser.cpp pattern_checker.cpp pattern_printer.cpp pattern_library.cpp
          world_interface.cpp selection.cpp trace.cpp behaviour_component.cpp activation_index.cpp
          instance_lifecycle.cpp interpreter.cpp worker_pool.cpp
  DEPENDS interrap::kb Threads::Threads)

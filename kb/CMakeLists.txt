interrap_add_layer(kb
  SOURCES diagnostic.cpp term.cpp fact_base.cpp formula.cpp query.cpp compiled_query.cpp lexer.cpp parser.cpp printer.cpp spelling.cpp
          input_file.cpp)
# Functions on cache lines: the probes of fact_base.cpp are a dozen nanoseconds, and where the linker
# happened to place them moved BM_Contains/present by 10% when term.cpp alone changed.
target_compile_options(interrap_kb PRIVATE -falign-functions=64)

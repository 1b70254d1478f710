interrap_add_layer(kb
  SOURCES diagnostic.cpp term.cpp fact_base.cpp formula.cpp query.cpp compiled_query.cpp lexer.cpp parser.cpp printer.cpp spelling.cpp
          input_file.cpp)

#pragma once
// Canonical text for terms, expressions, formulas and fact bases: what the parser reads back to the
// same value (round trip), with the fewest parentheses the precedences allow.

#include <string>

#include "kb/fact_base.h"
#include "kb/formula.h"
#include "kb/term.h"

namespace interrap::kb {

/// A term; variables print with their names from `variables`, or as `_G<slot>` without a table.
std::string to_string(const Term& t, const VariableTable* variables = nullptr);
std::string to_string(const Expression& e, const VariableTable* variables = nullptr);
std::string to_string(const Formula& f, const VariableTable* variables = nullptr);
/// Every fact, sorted, one `fact.` per line.
std::string format_facts(const FactBase& facts);

/// A symbol as written in source: bare when it reads back as the same symbol, else 'quoted'.
std::string quote_symbol(std::string_view name, const VariableTable* variables = nullptr);
/// A string as written in source: in double quotes, with newline, tab, backslash and '"' escaped as
/// the lexer reads them back.
std::string quote_string(std::string_view text);

}  // namespace interrap::kb

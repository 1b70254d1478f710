#pragma once
// The binding table of a domain (docs/hddl.md): which WIF primitive or procedure pattern each HDDL
// action runs when the plan compiler (planner/plan_compiler.h) has turned a plan into patterns. One
// binding a line, `drive -> ex(goto(?to))`; actions the table does not name are simulated.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kb/diagnostic.h"
#include "kb/term.h"
#include "planner/hddl.h"

namespace interrap::planner {

/// An argument in a binding: a parameter of the bound action (`?to` or `$3`) or a kb constant.
struct BindingArgument {
  std::string parameter;        ///< `?to` as written, or empty
  std::int32_t position = -1;   ///< 0-based parameter index: `$3` gives 2; set for `?to` by resolve_bindings
  kb::Term constant;            ///< when the argument is no parameter: `5`, `left`, `"text"`
  kb::SourcePosition location;  ///< where the argument is written

  bool is_parameter() const { return position >= 0 || !parameter.empty(); }
};

/// `name(arguments)` on the right of a binding.
struct BindingCall {
  std::string name;
  std::vector<BindingArgument> arguments;
  kb::SourcePosition location;
};

/// What one HDDL primitive task (action) runs when its compiled pattern executes.
struct PrimitiveBinding {
  enum class Kind : std::uint8_t {
    simulate,   ///< assert and retract the action's effects (the default for unbound actions)
    primitive,  ///< ex(primitive(args)), optionally polling a durative primitive until it ends
    pattern,    ///< activate([pattern(args)]): a hand-written pattern does the work
    motion,     ///< motion(landmark(args)): a motion subplan, one activation of `landmark` per landmark
  };

  std::string action;  ///< the HDDL action, lower case as HDDL names are
  Kind kind = Kind::simulate;
  BindingCall call;  ///< primitive, pattern; motion: the landmark pattern and the planner's input
  std::optional<BindingCall> poll;  ///< primitive: `poll read_sensors` repeats it while the primitive runs
  kb::SourcePosition location;      ///< where the line starts
};

/// The binding table of one domain: HDDL actions to WIF primitives or procedure patterns. Actions it
/// does not name get the simulation binding.
struct BindingTable {
  std::string file;  ///< diagnostics name it
  std::vector<PrimitiveBinding> bindings;

  /// The binding of `action`, or null.
  const PrimitiveBinding* find(std::string_view action) const;
};

/// Reads a binding table (grammar in docs/hddl.md); every error goes to `diagnostics` with
/// `file:line:col`. Returned only when there is none.
std::optional<BindingTable> parse_binding_table(std::string_view text, const std::string& file,
                                                kb::Diagnostics& diagnostics);
/// Reads and parses a binding table file.
std::optional<BindingTable> load_binding_table(const std::string& path, kb::Diagnostics& diagnostics);

/// Resolves the table against `domain`: every bound name is an action, `?name` a parameter of it (its
/// position is filled in), `$k` in range, and no action is bound twice. False on any error.
bool resolve_bindings(const Domain& domain, BindingTable& table, kb::Diagnostics& diagnostics);
/// resolve_bindings that also gives the binding of every action of `domain` by action index (null: the
/// simulation binding); the pointers point into `table`.
bool resolve_bindings(const Domain& domain, BindingTable& table,
                      std::vector<const PrimitiveBinding*>& by_action, kb::Diagnostics& diagnostics);

namespace detail {
/// A kb identifier that reads back as a symbol: a lower-case letter first, then letters, digits, '_'.
/// Binding names must be one, and so must the plan compiler's name prefixes.
bool is_kb_identifier(std::string_view name);
}  // namespace detail

}  // namespace interrap::planner

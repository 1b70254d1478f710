#pragma once
// A set of patterns of behaviour loaded from one or more files and checked together: names of patterns
// and primitives resolved, arities matched, variables bound before use. Errors are found at load
// time, never at run time.

#include <deque>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "kb/diagnostic.h"
#include "reactor/pattern.h"
#include "reactor/world_interface.h"

namespace interrap::reactor {

/// The POBSET of Fig. 5. Patterns are never moved once added (a running BBC keeps pointers into them),
/// so a checked library can grow while agents run: extend() adds the patterns the PBC compiles.
class PatternLibrary {
 public:
  /// Parses `text` and adds its patterns; false when it had syntax errors (the good frames are kept).
  bool add_text(std::string_view text, const std::string& file, kb::Diagnostics& diagnostics);
  /// Reads and parses a file; false when it cannot be read or has syntax errors.
  bool add_file(const std::string& path, kb::Diagnostics& diagnostics);
  /// Adds one pattern built in code (the plan compiler's output).
  void add(Pattern pattern);

  /// Resolves and checks every pattern against each other and the primitives; false on any error.
  /// Warnings (a reactor without activation condition, ...) are reported but do not fail.
  bool check(std::span<const PrimitiveSignature> primitives, kb::Diagnostics& diagnostics);
  bool checked() const { return checked_; }

  /// Adds `more` to a checked library and checks them against it (the patterns already there are not
  /// checked again). On any error nothing is added and false is returned. A BehaviourComponent over
  /// this library sees the new patterns from its next cycle on.
  bool extend(std::vector<Pattern> more, kb::Diagnostics& diagnostics);

  /// Pins (kb::pin) every compound term of the library's patterns: their conditions, bodies and calls.
  /// For a library that BBCs on several threads share and that lives as long as the process (the
  /// thread contract, docs/knowledge-base.md): every cycle copies terms of its conditions (an
  /// activation's `msg(move_to(D))` with D unbound), and unpinned, each copy writes the term's count,
  /// one cache line all the threads write. Pinned terms are never freed: not for libraries that are
  /// made and dropped, or grown by extend(), in a long run.
  void pin_terms() const;
  /// Retires the named patterns (those of a plan that ended): their memory is freed, their names are
  /// unknown from now on, and later extend() calls reuse their slots, so that a long run's library
  /// stays as large as what runs at once. A retired slot holds an empty pattern with no valid name.
  /// A BehaviourComponent over the library must forget them first
  /// (BehaviourComponent::forget_patterns), which the planning component does. Unknown names are
  /// skipped; returns how many were retired.
  std::size_t retire(std::span<const kb::Symbol> names);
  /// Whether the slot `index` is retired and not yet reused.
  bool retired(std::size_t index) const { return index < retired_.size() && retired_[index] != 0; }
  /// Patterns in the library, not counting retired slots.
  std::size_t live_size() const { return patterns_.size() - free_slots_.size(); }
  /// Grows by one at every extend() that reused a retired slot: a BehaviourComponent indexes such
  /// slots again when it sees a new version.
  std::uint64_t version() const { return version_; }

  const std::deque<Pattern>& patterns() const { return patterns_; }
  const Pattern& pattern(std::size_t index) const { return patterns_[index]; }
  std::size_t size() const { return patterns_.size(); }
  /// The index of the pattern named `name`, or -1.
  std::int32_t find(kb::Symbol name) const;
  /// The primitives the library was checked against.
  std::span<const PrimitiveSignature> primitives() const { return primitives_; }
  /// Interned names of the primitives, parallel to primitives().
  std::span<const kb::Symbol> primitive_names() const { return primitive_names_; }

 private:
  std::deque<Pattern> patterns_;
  std::unordered_map<std::uint32_t, std::int32_t> by_name_;
  std::vector<std::uint8_t> retired_;     // per slot
  std::vector<std::int32_t> free_slots_;  // retired slots, reused last-retired first
  std::uint64_t version_ = 0;
  std::vector<PrimitiveSignature> primitives_;
  std::vector<kb::Symbol> primitive_names_;
  bool checked_ = false;
};

}  // namespace interrap::reactor

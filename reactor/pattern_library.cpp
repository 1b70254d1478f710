#include "reactor/pattern_library.h"

#include <fstream>
#include <sstream>

#include "kb/input_file.h"
#include "reactor/pattern_checker.h"
#include "reactor/pattern_parser.h"

namespace interrap::reactor {

namespace {

// Every pattern call of a program, nested blocks and branches included.
template <typename F>
void for_each_call(Program& program, F& f) {
  for (Statement& s : program.statements) {
    for (PatternCall& c : s.calls)
      f(c.pattern_index);
    for (Program& body : s.bodies)
      for_each_call(body, f);
  }
}

// Every pattern call of a pattern: its body, its clean-ups and its exception actions.
template <typename F>
void for_each_call(Pattern& p, F& f) {
  for_each_call(p.body, f);
  if (p.failure) for_each_call(p.failure->cleanup, f);
  if (p.success) for_each_call(p.success->cleanup, f);
  for (ExceptionHandler& e : p.exceptions)
    for_each_call(e.action, f);
}

void pin_terms(const Condition& c) {
  kb::pin_terms(c.formula);
}

void pin_terms(const Program& program) {
  for (const Statement& s : program.statements) {
    if (s.condition) pin_terms(*s.condition);
    kb::pin(s.term);
    for (const PatternCall& c : s.calls)
      for (const kb::Term& a : c.arguments)
        kb::pin(a);
    for (const Program& body : s.bodies)
      pin_terms(body);
  }
}

}  // namespace

void PatternLibrary::pin_terms() const {
  for (const Pattern& p : patterns_) {
    for (const std::optional<Condition>* c : {&p.activation, &p.monitor, &p.holding, &p.post})
      if (*c) reactor::pin_terms(**c);
    for (const std::optional<GuardSlot>* g : {&p.failure, &p.success}) {
      if (!*g) continue;
      reactor::pin_terms((*g)->condition);
      reactor::pin_terms((*g)->cleanup);
    }
    for (const ExceptionHandler& e : p.exceptions) {
      reactor::pin_terms(e.condition);
      reactor::pin_terms(e.action);
    }
    if (p.dos) {
      if (p.dos->given) reactor::pin_terms(*p.dos->given);
      kb::pin_terms(p.dos->value);
    }
    reactor::pin_terms(p.body);
  }
}

bool PatternLibrary::add_text(std::string_view text, const std::string& file, kb::Diagnostics& diagnostics) {
  const std::size_t before = diagnostics.error_count();
  for (auto& p : parse_patterns(text, file, diagnostics))
    add(std::move(p));
  return diagnostics.error_count() == before;
}

bool PatternLibrary::add_file(const std::string& path, kb::Diagnostics& diagnostics) {
  const std::optional<std::string> text = kb::read_input_file(path, diagnostics);
  return text && add_text(*text, path, diagnostics);
}

void PatternLibrary::add(Pattern pattern) {
  by_name_.try_emplace(pattern.name.id(), static_cast<std::int32_t>(patterns_.size()));
  patterns_.push_back(std::move(pattern));
  checked_ = false;
}

bool PatternLibrary::check(std::span<const PrimitiveSignature> primitives, kb::Diagnostics& diagnostics) {
  primitives_.assign(primitives.begin(), primitives.end());
  primitive_names_.clear();
  for (const auto& p : primitives_)
    primitive_names_.push_back(kb::Symbol::intern(p.name));
  checked_ = check_patterns(patterns_, primitives_, diagnostics);
  return checked_;
}

bool PatternLibrary::extend(std::vector<Pattern> more, kb::Diagnostics& diagnostics) {
  if (!checked_) {
    diagnostics.error("<library>", {}, "extend() needs a checked pattern library");
    return false;
  }
  const std::size_t first = patterns_.size();
  for (auto& p : more)
    patterns_.push_back(std::move(p));
  if (!check_patterns(patterns_, primitives_, diagnostics, first)) {
    patterns_.resize(first);
    return false;
  }
  // Checked where they were appended; now the last ones move into retired slots, so that what stays
  // appended is contiguous, and every call among the new patterns learns the new index.
  const std::size_t added = patterns_.size() - first;
  std::vector<std::int32_t> slot_of(added);
  for (std::size_t k = 0; k < added; ++k)
    slot_of[k] = static_cast<std::int32_t>(first + k);
  bool reused = false;
  for (std::size_t k = added; k-- > 0 && !free_slots_.empty();) {
    const std::int32_t slot = free_slots_.back();
    free_slots_.pop_back();
    patterns_[static_cast<std::size_t>(slot)] = std::move(patterns_.back());
    patterns_.pop_back();
    retired_[static_cast<std::size_t>(slot)] = 0;
    slot_of[k] = slot;
    reused = true;
  }
  retired_.resize(patterns_.size(), 0);
  auto remap = [&](std::int32_t& index) {
    if (index >= static_cast<std::int32_t>(first)) index = slot_of[static_cast<std::size_t>(index) - first];
  };
  for (std::int32_t slot : slot_of) {
    Pattern& p = patterns_[static_cast<std::size_t>(slot)];
    for_each_call(p, remap);
    by_name_.try_emplace(p.name.id(), slot);
  }
  if (reused) ++version_;
  return true;
}

std::size_t PatternLibrary::retire(std::span<const kb::Symbol> names) {
  std::size_t n = 0;
  retired_.resize(patterns_.size(), 0);
  for (const kb::Symbol name : names) {
    auto it = by_name_.find(name.id());
    if (it == by_name_.end()) continue;
    const std::int32_t slot = it->second;
    by_name_.erase(it);
    patterns_[static_cast<std::size_t>(slot)] = Pattern{};
    retired_[static_cast<std::size_t>(slot)] = 1;
    free_slots_.push_back(slot);
    ++n;
  }
  return n;
}

std::int32_t PatternLibrary::find(kb::Symbol name) const {
  auto it = by_name_.find(name.id());
  return it == by_name_.end() ? -1 : it->second;
}

}  // namespace interrap::reactor

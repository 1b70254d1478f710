#include "reactor/pattern_parser.h"

#include <algorithm>
#include <array>
#include <iterator>
#include <optional>
#include <span>

#include "kb/lexer.h"
#include "kb/parser.h"
#include "kb/spelling.h"

namespace interrap::reactor {
namespace {

using kb::TokenKind;

constexpr std::array<std::string_view, 13> kSlots{"name",    "type",    "class",    "args",    "activation",
                                                  "monitor", "failure", "success",  "holding", "exceptions",
                                                  "post",    "dos",     "exec_body"};

constexpr std::array<std::string_view, 18> kReserved{
    "while",  "do",      "od",     "if",  "then", "else", "fi", "ex", "call", "activate", "activate_parallel",
    "assert", "retract", "enable", "pbc", "and",  "or",   "not"};

// kMaxProgramNesting: blocks, loops and conditionals nest at most this deep; deeper input is an error
// rather than a stack overflow. No hand-written or compiled pattern comes near it.
constexpr int kMaxProgramNesting = 100;

std::string at_text(SourcePosition p) {
  return std::to_string(p.line) + ":" + std::to_string(p.column);
}

bool is_opening(TokenKind k) {
  return k == TokenKind::left_paren || k == TokenKind::left_bracket || k == TokenKind::left_brace;
}

// The opening bracket a closing one matches, or `end` for any other token.
TokenKind opener_of(TokenKind k) {
  switch (k) {
    case TokenKind::right_paren:
      return TokenKind::left_paren;
    case TokenKind::right_bracket:
      return TokenKind::left_bracket;
    case TokenKind::right_brace:
      return TokenKind::left_brace;
    default:
      return TokenKind::end;
  }
}

bool before(SourcePosition a, SourcePosition b) {
  return a.line < b.line || (a.line == b.line && a.column < b.column);
}

// The closest of `candidates` to `word`, or "" when none is close: at most two edits and fewer than one
// per two letters (so 'do' does not suggest 'ex'), or `word` cut off from it.
std::string closest(std::string_view word, std::span<const std::string_view> candidates) {
  kb::NearestName nearest(word, kb::NearestName::Prefixes::as_one_edit);
  for (auto candidate : candidates)
    nearest.consider(candidate);
  return nearest.best();
}

constexpr std::array<std::string_view, 9> kStatementWords{
    "while", "if", "ex", "call", "activate", "activate_parallel", "assert", "retract", "enable"};

constexpr std::string_view kExpectedStatement =
    "a statement (ex, call, activate, activate_parallel, assert, retract, enable, while, if or '{')";

class PatternParser {
 public:
  // Diagnostics are collected here and handed on in source order (the lexer reports the whole file
  // before the parser starts, and slots are parsed :args first).
  PatternParser(std::string_view text, const std::string& file)
      : tokens_(kb::tokenize(text, file, local_), file, local_), file_(file) {
    lexer_diagnostics_ = local_.all().size();
  }

  std::vector<Pattern> run(kb::Diagnostics& diagnostics) {
    std::vector<Pattern> out;
    while (!tokens_.at_end()) {
      if (!at_frame_start()) {
        if (tokens_.at(TokenKind::left_paren)) {
          const kb::Token& word = tokens_.peek(1);
          if (word.kind != TokenKind::error) {
            tokens_.error(word.position, "expected 'PoB' after '(' to start a pattern of behaviour, found " +
                                             word.describe());
          }
        } else if (is_pob_word(tokens_.peek())) {
          tokens_.error(tokens_.peek().position, "expected '(' before 'PoB' to start a pattern of behaviour");
        } else if (opener_of(tokens_.peek().kind) != TokenKind::end) {
          tokens_.error(tokens_.peek().position, "expected '(PoB' to start a pattern of behaviour, found " +
                                                     tokens_.peek().describe() + ", which closes nothing");
        } else {
          expected("'(PoB' to start a pattern of behaviour");
        }
        skip_to_frame_start();
        continue;
      }
      if (auto p = frame()) out.push_back(std::move(*p));
    }
    report_in_source_order(diagnostics);
    return out;
  }

 private:
  struct SlotRange {
    std::string_view name;
    SourcePosition position;
    std::size_t begin = 0;  // first token of the value
    std::size_t end = 0;    // one past the last token of the value
  };

  // Hands the diagnostics on sorted by position. An unterminated comment swallows the rest of the file
  // without leaving a token: a parser's "found end of input" after it follows from it and is dropped.
  void report_in_source_order(kb::Diagnostics& diagnostics) {
    std::size_t last = tokens_.position();  // the end token
    SourcePosition end_at = tokens_.peek().position;
    SourcePosition last_token_end{0, 0};
    if (last > 0) {
      tokens_.rewind(last - 1);
      const kb::Token& t = tokens_.peek();
      last_token_end = {t.position.line, t.position.column + static_cast<std::uint32_t>(t.text.size())};
      tokens_.rewind(last);
    }
    bool swallowed = false;
    for (std::size_t i = 0; i < lexer_diagnostics_; ++i) {
      if (!before(local_.all()[i].position, last_token_end)) swallowed = true;
    }
    std::vector<kb::Diagnostic> items;
    for (std::size_t i = 0; i < local_.all().size(); ++i) {
      const kb::Diagnostic& d = local_.all()[i];
      if (dropped(i) || (swallowed && i >= lexer_diagnostics_ && d.position == end_at)) continue;
      items.push_back(d);
    }
    std::stable_sort(items.begin(), items.end(), [](const kb::Diagnostic& a, const kb::Diagnostic& b) {
      return before(a.position, b.position);
    });
    for (auto& d : items)
      diagnostics.add(std::move(d));
  }

  // How a diagnostic names the next token: a slot as ':name', anything else as the lexer describes it.
  std::string describe_next() const {
    if (tokens_.at(TokenKind::colon) && tokens_.peek(1).kind == TokenKind::identifier) {
      return "':" + std::string(tokens_.peek(1).text) + "'";
    }
    return tokens_.peek().describe();
  }

  // Reports "expected WHAT, found X" at the next token, unless the lexer has reported that token (or
  // the slot name after a ':').
  void expected(std::string_view what) {
    if (tokens_.at(TokenKind::error)) return;
    if (tokens_.at(TokenKind::colon) && tokens_.peek(1).kind == TokenKind::error) return;
    tokens_.error(tokens_.peek().position, "expected " + std::string(what) + ", found " + describe_next());
  }
  bool expect(TokenKind kind, std::string_view what) {
    if (tokens_.accept(kind)) return true;
    expected(what);
    return false;
  }
  bool expect_word(std::string_view word, std::string_view what) {
    if (tokens_.accept_word(word)) return true;
    expected(what);
    return false;
  }

  bool is_pob_word(const kb::Token& t) const {
    return t.is_word("PoB") || t.is_word("POB") || t.is_word("pob");
  }
  bool at_frame_start() const { return tokens_.at(TokenKind::left_paren) && is_pob_word(tokens_.peek(1)); }
  // Where a frame ends at the latest: the next '(PoB', or, in column 1 where frames start, text that
  // reads as a frame header with its '(' or 'PoB' lost, misspelt or swallowed by a stray quote ('PoB
  // name', '(name :slot', '(PoBB name', '(x PoB', '"(PoB'), so that such a frame does not run into the
  // one before. None of these is valid inside a value.
  bool at_frame_boundary() const {
    if (at_frame_start()) return true;
    const kb::Token& t = tokens_.peek();
    if (t.position.column != 1) return false;
    const kb::Token& second = tokens_.peek(1);
    const kb::Token& third = tokens_.peek(2);
    if (is_pob_word(t))
      return second.kind == TokenKind::identifier || second.kind == TokenKind::quoted_symbol;
    if (t.kind == TokenKind::error) return t.text.find("PoB") != std::string_view::npos;  // '"(PoB ...'
    if (t.kind != TokenKind::left_paren) return false;
    if (second.kind == TokenKind::colon || second.kind == TokenKind::error || is_pob_word(third)) return true;
    const bool connective = third.is_word("and") || third.is_word("or");  // '(x and y)' is a condition
    return second.kind == TokenKind::identifier && !second.is_word("not") &&
           ((third.kind == TokenKind::identifier && !connective) || third.kind == TokenKind::quoted_symbol ||
            third.kind == TokenKind::colon);
  }

  void skip_to_frame_start() {
    tokens_.next();
    while (!tokens_.at_end() && !at_frame_boundary())
      tokens_.next();
  }

  // frame ::= '(' 'PoB' [ name ] { slot } ')'
  //
  // The frame is first split into slots, then each slot's value is parsed on its own, so that an error
  // in one slot leaves the others to be checked. ':' has no other use in the language, so ':name' starts
  // a slot even inside brackets when it names a slot: an unclosed bracket in a value is then reported
  // once, by that value's parser. The frame ends at the first ')' that closes no '(' if only more such
  // ')' follow it (one too many at the end), else at the last one before the next frame: an earlier one
  // is a stray inside a value, reported there, and does not cut the frame short.
  std::optional<Pattern> frame() {
    const kb::Token& open = tokens_.next();
    tokens_.next();  // PoB
    Pattern p;
    p.file = file_;
    p.position = open.position;
    const std::size_t errors_before = local_.error_count();
    const std::size_t diagnostics_before = local_.all().size();
    name_given_ = false;
    const std::size_t name_at = tokens_.position();
    if (tokens_.at(TokenKind::identifier) || tokens_.at(TokenKind::quoted_symbol)) {
      set_name(p, tokens_.next());
    } else if (tokens_.at(TokenKind::error)) {
      tokens_.next();  // a name the lexer rejected, such as an unterminated 'quoted name
      name_given_ = true;
    }
    std::vector<SlotRange> slots;
    std::vector<TokenKind> brackets;         // open in the current value
    std::optional<std::size_t> first_close;  // the first ')' that closes no '('
    std::optional<std::size_t> last_close;   // the last one
    bool only_closes_after_first = true;
    std::optional<std::size_t> stray;  // the first token before the first slot
    std::optional<SlotRange> current;
    auto finish_slot = [&] {
      if (current) {
        current->end = tokens_.position();
        slots.push_back(*current);
        current.reset();
      }
    };
    while (!tokens_.at_end() && !at_frame_boundary()) {
      const kb::Token& t = tokens_.peek();
      const kb::Token& after = tokens_.peek(1);
      const bool known_slot = after.kind == TokenKind::identifier &&
                              std::find(kSlots.begin(), kSlots.end(), after.text) != kSlots.end();
      // Inside brackets, only a known slot name ends the value: ':dodge' there is a stray in the value,
      // as is a ':' without a name, which the value's parser reports.
      if (t.kind == TokenKind::colon && after.kind == TokenKind::identifier &&
          (brackets.empty() || known_slot)) {
        if (first_close) only_closes_after_first = false;
        finish_slot();
        tokens_.next();
        current = SlotRange{tokens_.next().text, t.position, tokens_.position(), 0};
        brackets.clear();
        continue;
      }
      bool closes_nothing = false;
      if (is_opening(t.kind)) {
        brackets.push_back(t.kind);
      } else if (const TokenKind opener = opener_of(t.kind); opener != TokenKind::end) {
        auto it = std::find(brackets.rbegin(), brackets.rend(), opener);
        if (it != brackets.rend()) {
          brackets.erase(std::prev(it.base()), brackets.end());
        } else if (t.kind == TokenKind::right_paren) {
          closes_nothing = true;
          if (!first_close) first_close = tokens_.position();
          last_close = tokens_.position();
        }
      }
      if (first_close && !closes_nothing) only_closes_after_first = false;
      if (!current && !stray && !closes_nothing) stray = tokens_.position();
      tokens_.next();
    }
    finish_slot();
    const std::optional<std::size_t> close = only_closes_after_first ? first_close : last_close;
    std::size_t resume = tokens_.position();
    if (close) {
      // Slots after the closing ')' belong to no frame: the file loop reports them.
      std::erase_if(slots, [&](const SlotRange& s) { return s.begin > *close; });
      if (!slots.empty() && slots.back().end > *close) slots.back().end = *close;
      resume = *close + 1;
    }
    if (stray && (!close || *stray < *close)) {
      tokens_.rewind(*stray);
      if (!name_given_ && *stray == name_at) {
        // Text where the name belongs: that is the mistake, not a missing name besides.
        expected("a pattern name after '(PoB'");
        name_given_ = true;
      } else {
        expected("a slot such as ':type' or ')' to close '(PoB' at " + at_text(open.position));
      }
    }
    parse_slots(p, slots);
    // 'ex turn_left))' lacks a '(' rather than having a ')' too many: once the frame has an error, the
    // ')' after its end are taken as its own.
    if (close && close != last_close && local_.error_count() != errors_before) resume = *last_close + 1;
    tokens_.rewind(resume);
    if (!close) report_unclosed(open.position, diagnostics_before);
    // A frame cut off right after '(PoB' lacks more than its name: the unclosed frame says it.
    if (!name_given_ && (close || !slots.empty())) {
      tokens_.error(open.position, "pattern has no name: write '(PoB name ...' or give a ':name' slot");
    }
    // A lexical error inside the frame counts too: the lexer reported it before the frame was parsed.
    if (local_.error_count() != errors_before || has_errors(open.position, tokens_.peek().position)) {
      return std::nullopt;
    }
    return p;
  }

  // The frame opened at `open` ends at the next frame or at the end of input without its ')'. When the
  // frame already has an error (the lexer's or a value's) and its text ends with ')', that ')' closed a
  // bracket the error left open. At the end of input, an error already reported at the last token (a
  // value cut off there) or a last token the lexer rejected (a string running to the end) says the same
  // thing: the file stops early.
  void report_unclosed(SourcePosition open, std::size_t diagnostics_before) {
    const kb::Token& t = tokens_.peek();
    const std::size_t here = tokens_.position();
    const bool frame_has_errors = has_errors(open, t.position);
    tokens_.rewind(here - 1);  // here > 0: the frame has its '(' and 'PoB'
    const bool ends_with_paren = tokens_.at(TokenKind::right_paren);
    tokens_.rewind(here);
    if (frame_has_errors && ends_with_paren) return;
    if (reported_at(t.position, diagnostics_before)) return;  // a value found the next frame there
    if (!tokens_.at_end()) {
      tokens_.error(t.position, "expected ')' to close '(PoB' at " + at_text(open) + ", found the " +
                                    (at_frame_start() ? "'(PoB'" : "'('") + " of the next pattern");
      return;
    }
    tokens_.rewind(here - 1);
    const kb::Token& last = tokens_.peek();
    SourcePosition from = last.position;
    if (last.kind == TokenKind::identifier) {
      tokens_.rewind(here - 2);
      if (tokens_.at(TokenKind::colon)) from = tokens_.peek().position;  // a slot name cut off
    }
    tokens_.rewind(here);
    if (last.kind == TokenKind::error) return;
    for (std::size_t i = diagnostics_before; i < local_.all().size(); ++i) {
      if (!dropped(i) && !before(local_.all()[i].position, from)) return;
    }
    tokens_.error(t.position, "expected ')' to close '(PoB' at " + at_text(open) + ", found " + t.describe());
  }

  // Records the name even when it is rejected, so that no "pattern has no name" follows.
  void set_name(Pattern& p, const kb::Token& name) {
    name_given_ = true;
    const std::string_view text =
        name.kind == TokenKind::quoted_symbol ? std::string_view(name.value) : name.text;
    if (name.kind == TokenKind::identifier && is_reserved_word(text)) {
      tokens_.error(name.position,
                    "'" + std::string(text) + "' is a reserved word and cannot name a pattern");
      return;
    }
    if (p.name.valid()) {
      tokens_.error(name.position, "pattern is already named '" + std::string(p.name.name()) + "'");
      return;
    }
    p.name = kb::Symbol::intern(text);
  }

  void parse_slots(Pattern& p, const std::vector<SlotRange>& slots) {
    // Duplicate slots first; then :args, whose names every other slot may use; then the rest.
    std::vector<const SlotRange*> seen(kSlots.size(), nullptr);
    std::vector<const SlotRange*> ordered;
    std::vector<const SlotRange*> unknown;
    const std::size_t diagnostics_before = local_.all().size();
    for (const SlotRange& s : slots) {
      auto it = std::find(kSlots.begin(), kSlots.end(), s.name);
      if (it == kSlots.end()) {
        unknown.push_back(&s);
        continue;
      }
      const std::size_t index = static_cast<std::size_t>(it - kSlots.begin());
      if (seen[index] != nullptr) {
        tokens_.error(s.position, "duplicate slot ':" + std::string(s.name) + "' (first at " +
                                      at_text(seen[index]->position) + ")");
        continue;
      }
      seen[index] = &s;
      ordered.push_back(&s);
    }
    std::stable_partition(ordered.begin(), ordered.end(),
                          [](const SlotRange* s) { return s->name == "args"; });
    for (const SlotRange* s : ordered) {
      tokens_.rewind(s->begin);
      if (s->begin == s->end) {
        expected("a value for ':" + std::string(s->name) + "'");
        continue;
      }
      const std::size_t errors_before = local_.error_count();
      const std::size_t slot_diagnostics_before = local_.all().size();
      parse_slot(p, *s);
      if (local_.error_count() == errors_before && tokens_.position() != s->end) {
        const std::string after = "after the value of ':" + std::string(s->name) + "'";
        if (tokens_.at(TokenKind::colon)) {
          tokens_.next();  // a ':' without a name: the next slot's name is what is missing
          expected("a slot name after ':'");
        } else if (opener_of(tokens_.peek().kind) != TokenKind::end) {
          // A ')' here closes nothing: the frame ends at a later one.
          tokens_.error(tokens_.peek().position, "expected the next slot " + after + ", found " +
                                                     tokens_.peek().describe() + ", which closes nothing");
        } else {
          expected("the next slot or ')' " + after);
        }
      }
      if (tokens_.position() > s->end) {
        // The value ran on into the next frame (its own end is missing): what it found there is not
        // this frame's business, and the missing end is reported by the frame.
        tokens_.rewind(s->end);
        const SourcePosition boundary = tokens_.peek().position;
        for (std::size_t i = slot_diagnostics_before; i < local_.all().size(); ++i) {
          if (before(boundary, local_.all()[i].position)) dropped_.push_back(i);
        }
      }
    }
    // An unknown slot where a value's parser has already stopped ('and :neighbour(...)') is that
    // value's mistake; ':type :procedure' is the missing value of ':type'.
    for (const SlotRange* s : unknown) {
      if (reported_at(s->position, diagnostics_before)) continue;
      std::string message = "unknown slot ':" + std::string(s->name) + "'";
      const std::string best = closest(s->name, kSlots);
      if (!best.empty()) message += ": did you mean ':" + best + "'?";
      tokens_.error(s->position, message);
    }
  }

  // True when an error (the lexer's or the parser's) stands in [from, until).
  bool has_errors(SourcePosition from, SourcePosition until) const {
    for (std::size_t i = 0; i < local_.all().size(); ++i) {
      const kb::Diagnostic& d = local_.all()[i];
      if (!dropped(i) && d.severity == kb::Severity::error && !before(d.position, from) &&
          before(d.position, until)) {
        return true;
      }
    }
    return false;
  }

  bool dropped(std::size_t i) const {
    return std::find(dropped_.begin(), dropped_.end(), i) != dropped_.end();
  }

  // True when a diagnostic reported since `since` (and not dropped) stands at `at`.
  bool reported_at(SourcePosition at, std::size_t since) const {
    for (std::size_t i = since; i < local_.all().size(); ++i) {
      if (!dropped(i) && local_.all()[i].position == at) return true;
    }
    return false;
  }

  void parse_slot(Pattern& p, const SlotRange& s) {
    const std::string_view n = s.name;
    if (n == "name") {
      if (tokens_.at(TokenKind::identifier) || tokens_.at(TokenKind::quoted_symbol)) {
        set_name(p, tokens_.next());
      } else {
        expected("a pattern name after ':name'");
      }
    } else if (n == "type") {
      if (!tokens_.at(TokenKind::identifier))
        return expected("a pattern type (reactor, modifier, control, procedure)");
      const kb::Token& t = tokens_.next();
      if (auto type = parse_pattern_type(t.text)) {
        p.type = *type;
      } else {
        tokens_.error(t.position, "unknown pattern type '" + std::string(t.text) +
                                      "': expected reactor, modifier, control or procedure");
      }
    } else if (n == "class") {
      if (!tokens_.at(TokenKind::identifier))
        return expected("a Maslow class (physical, task, social, optimisation)");
      const kb::Token& t = tokens_.next();
      if (auto c = parse_maslow_class(t.text)) {
        p.maslow_class = *c;
        p.class_given = true;
      } else {
        tokens_.error(t.position, "unknown class '" + std::string(t.text) +
                                      "': expected physical, task, social or optimisation");
      }
    } else if (n == "args") {
      parse_args(p);
    } else if (n == "activation") {
      p.activation = condition(p, "':activation'");
      p.activation_given = p.activation.has_value();
    } else if (n == "monitor") {
      p.monitor = condition(p, "':monitor'");
    } else if (n == "holding") {
      p.holding = condition(p, "':holding'");
    } else if (n == "post") {
      p.post = condition(p, "':post'");
    } else if (n == "failure") {
      p.failure = guard(p, s, "':failure'");
    } else if (n == "success") {
      p.success = guard(p, s, "':success'");
    } else if (n == "exceptions") {
      parse_exceptions(p);
    } else if (n == "dos") {
      parse_dos(p, s);
    } else if (n == "exec_body") {
      if (auto body = program(p, 0)) {
        p.body = std::move(*body);
        p.body_given = true;
      }
    }
  }

  // ':args' '(' [ name { ',' name } ] ')'
  void parse_args(Pattern& p) {
    const SourcePosition open = tokens_.peek().position;
    std::vector<SourcePosition> declared_at;
    if (!expect(TokenKind::left_paren, "'(' to start the argument list")) return;
    if (tokens_.accept(TokenKind::right_paren)) return;
    for (;;) {
      if (!tokens_.at(TokenKind::identifier)) return expected("an argument name");
      const kb::Token& name = tokens_.next();
      if (is_reserved_word(name.text) || name.text == "true" || name.text == "false") {
        tokens_.error(name.position,
                      "'" + std::string(name.text) + "' is a reserved word and cannot name an argument");
        return;
      }
      if (auto slot = p.variables.find(name.text)) {
        tokens_.error(name.position, "argument '" + std::string(name.text) +
                                         "' is declared twice (first at " + at_text(declared_at[*slot]) +
                                         ")");
        return;
      }
      p.variables.declare(name.text);
      declared_at.push_back(name.position);
      ++p.arity;
      if (tokens_.accept(TokenKind::comma)) continue;
      if (tokens_.accept(TokenKind::right_paren)) return;
      expected("',' or ')' to close '(' at " + at_text(open));
      return;
    }
  }

  std::optional<Condition> condition(Pattern& p, std::string_view after) {
    const kb::Token& t = tokens_.peek();
    if (t.kind == TokenKind::identifier && is_reserved_word(t.text) && t.text != "not") {
      tokens_.error(t.position, "expected a condition after " + std::string(after) + ", found '" +
                                    std::string(t.text) + "'");
      return std::nullopt;
    }
    if (t.kind == TokenKind::end || t.kind == TokenKind::colon || t.kind == TokenKind::right_paren) {
      expected("a condition after " + std::string(after));
      return std::nullopt;
    }
    kb::FormulaParser parser(tokens_, p.variables);
    auto f = parser.formula();
    if (!f) return std::nullopt;
    return Condition{std::move(*f), {}};
  }

  // Index of the token closing the bracket that opens at `open`, or `limit` when it is not closed.
  std::size_t matching_close(std::size_t open, std::size_t limit) {
    int depth = 0;
    for (std::size_t i = open; i < limit; ++i) {
      tokens_.rewind(i);
      const TokenKind k = tokens_.peek().kind;
      if (k == TokenKind::left_paren || k == TokenKind::left_bracket || k == TokenKind::left_brace) ++depth;
      if (k == TokenKind::right_paren || k == TokenKind::right_bracket || k == TokenKind::right_brace) {
        if (--depth == 0) return i;
      }
    }
    return limit;
  }

  bool has_top_level(std::size_t begin, std::size_t end, TokenKind kind, int at_depth) {
    int depth = 0;
    for (std::size_t i = begin; i < end; ++i) {
      tokens_.rewind(i);
      const TokenKind k = tokens_.peek().kind;
      if (depth == at_depth && k == kind) return true;
      if (k == TokenKind::left_paren || k == TokenKind::left_bracket || k == TokenKind::left_brace) ++depth;
      if (k == TokenKind::right_paren || k == TokenKind::right_bracket || k == TokenKind::right_brace)
        --depth;
    }
    return false;
  }

  // guard ::= formula | '(' formula ',' program ')'
  std::optional<GuardSlot> guard(Pattern& p, const SlotRange& s, std::string_view after) {
    const bool tuple = tokens_.at(TokenKind::left_paren) && matching_close(s.begin, s.end) == s.end - 1 &&
                       has_top_level(s.begin, s.end, TokenKind::comma, 1);
    tokens_.rewind(s.begin);
    GuardSlot g;
    if (!tuple) {
      auto c = condition(p, after);
      if (!c) return std::nullopt;
      g.condition = std::move(*c);
      return g;
    }
    tokens_.next();
    auto c = condition(p, after);
    if (!c) return std::nullopt;
    g.condition = std::move(*c);
    if (!expect(TokenKind::comma, "',' between the condition and the clean-up")) return std::nullopt;
    auto cleanup = program(p, 0);
    if (!cleanup) return std::nullopt;
    g.cleanup = std::move(*cleanup);
    g.has_cleanup = true;
    if (!expect(TokenKind::right_paren, "')' after the clean-up")) return std::nullopt;
    return g;
  }

  // ':exceptions' '[' [ '(' formula ',' program ')' { ',' ... } ] ']'
  void parse_exceptions(Pattern& p) {
    const SourcePosition open = tokens_.peek().position;
    if (!expect(TokenKind::left_bracket, "'[' to start the list of exceptions")) return;
    if (tokens_.accept(TokenKind::right_bracket)) return;
    for (;;) {
      ExceptionHandler h;
      h.position = tokens_.peek().position;
      if (!expect(TokenKind::left_paren, "'(' to start an exception (Cond, Action)")) return;
      auto c = condition(p, "'(' of an exception");
      if (!c) return;
      h.condition = std::move(*c);
      if (!expect(TokenKind::comma, "',' between the condition and the action of an exception")) return;
      auto action = program(p, 0);
      if (!action) return;
      h.action = std::move(*action);
      if (!expect(TokenKind::right_paren, "')' to close the exception at " + at_text(h.position))) return;
      p.exceptions.push_back(std::move(h));
      if (tokens_.accept(TokenKind::comma)) continue;
      if (tokens_.accept(TokenKind::right_bracket)) return;
      expected("',' or ']' to close '[' at " + at_text(open));
      return;
    }
  }

  // ':dos' [ formula '=>' ] expression
  void parse_dos(Pattern& p, const SlotRange& s) {
    const bool given = has_top_level(s.begin, s.end, TokenKind::arrow, 0);
    tokens_.rewind(s.begin);
    DegreeOfSatisfaction d;
    if (given) {
      auto c = condition(p, "':dos'");
      if (!c) return;
      d.given = std::move(*c);
      if (!expect(TokenKind::arrow, "'=>' after the condition of ':dos'")) return;
    }
    kb::FormulaParser parser(tokens_, p.variables);
    auto e = parser.expression();
    if (!e) return;
    d.value = std::move(*e);
    p.dos = std::move(d);
  }

  bool at_program_end() const {
    const kb::Token& t = tokens_.peek();
    switch (t.kind) {
      case TokenKind::end:
      case TokenKind::right_brace:
      case TokenKind::right_paren:
      case TokenKind::right_bracket:
      case TokenKind::colon:
        return true;
      case TokenKind::identifier:
        return t.text == "od" || t.text == "fi" || t.text == "else";
      default:
        return false;
    }
  }

  // program ::= statement { ';' statement } [ ';' ]
  std::optional<Program> program(Pattern& p, int depth) {
    Program prog;
    prog.position = tokens_.peek().position;
    if (depth > kMaxProgramNesting) {
      tokens_.error(prog.position,
                    "statements nested deeper than " + std::to_string(kMaxProgramNesting) + " levels");
      return std::nullopt;
    }
    bool ok = true;
    for (;;) {
      if (at_program_end()) break;
      auto s = statement(p, depth);
      if (!s) return std::nullopt;
      prog.statements.push_back(std::move(*s));
      if (tokens_.accept(TokenKind::semicolon)) continue;
      if (!at_statement_start()) break;
      // Two statements without ';' between them: reported here, not as whatever the enclosing construct
      // expected next, and parsing goes on so that errors in the rest are found too.
      expected("';' between two statements");
      ok = false;
    }
    if (prog.statements.empty()) {
      expected(kExpectedStatement);
      return std::nullopt;
    }
    if (!ok) return std::nullopt;
    return prog;
  }

  bool at_statement_start() const {
    if (tokens_.at(TokenKind::left_brace)) return true;
    const kb::Token& t = tokens_.peek();
    return t.kind == TokenKind::identifier &&
           std::find(kStatementWords.begin(), kStatementWords.end(), t.text) != kStatementWords.end();
  }

  std::optional<Statement> statement(Pattern& p, int depth) {
    const kb::Token& t = tokens_.peek();
    Statement s;
    s.position = t.position;
    if (t.kind == TokenKind::left_brace) {
      tokens_.next();
      s.kind = Statement::Kind::block;
      auto body = program(p, depth + 1);
      if (!body) return std::nullopt;
      s.bodies.push_back(std::move(*body));
      if (!tokens_.accept(TokenKind::right_brace)) {
        expected("'}' to close '{' at " + at_text(s.position));
        return std::nullopt;
      }
      return s;
    }
    if (t.kind != TokenKind::identifier) {
      expected(kExpectedStatement);
      return std::nullopt;
    }
    const std::string_view word = t.text;
    if (word == "while") {
      tokens_.next();
      s.kind = Statement::Kind::while_loop;
      s.condition = condition(p, "'while'");
      if (!s.condition) return std::nullopt;
      if (!expect_word("do", "'do' after the condition of 'while' at " + at_text(s.position)))
        return std::nullopt;
      auto body = program(p, depth + 1);
      if (!body) return std::nullopt;
      s.bodies.push_back(std::move(*body));
      if (!expect_word("od", "'od' to close 'while' at " + at_text(s.position))) return std::nullopt;
      return s;
    }
    if (word == "if") {
      tokens_.next();
      s.kind = Statement::Kind::if_then_else;
      s.condition = condition(p, "'if'");
      if (!s.condition) return std::nullopt;
      if (!expect_word("then", "'then' after the condition of 'if' at " + at_text(s.position)))
        return std::nullopt;
      auto then_part = program(p, depth + 1);
      if (!then_part) return std::nullopt;
      s.bodies.push_back(std::move(*then_part));
      if (tokens_.accept_word("else")) {
        auto else_part = program(p, depth + 1);
        if (!else_part) return std::nullopt;
        s.bodies.push_back(std::move(*else_part));
      } else {
        s.bodies.emplace_back();
      }
      if (!expect_word("fi", "'fi' to close 'if' at " + at_text(s.position))) return std::nullopt;
      return s;
    }
    if (word == "ex") {
      tokens_.next();
      s.kind = Statement::Kind::execute;
      if (!expect(TokenKind::left_paren, "'(' after 'ex'")) return std::nullopt;
      auto term = callable_term(p, "a primitive action such as 'turn_left' or 'go(5)'");
      if (!term) return std::nullopt;
      s.term = *term;
      if (!expect(TokenKind::right_paren, "')' to close 'ex(' at " + at_text(s.position)))
        return std::nullopt;
      return s;
    }
    if (word == "call") {
      tokens_.next();
      s.kind = Statement::Kind::call_planner;
      if (!expect(TokenKind::left_paren, "'(' after 'call'")) return std::nullopt;
      if (!expect_word("pbc", "'pbc' (the only component a pattern can call)")) return std::nullopt;
      if (!expect(TokenKind::comma, "',' after 'pbc'")) return std::nullopt;
      if (!expect_word("do", "'do(goal)' as the request to the PBC")) return std::nullopt;
      if (!expect(TokenKind::left_paren, "'(' after 'do'")) return std::nullopt;
      auto goal = callable_term(p, "a goal such as 'deliver(order1)'");
      if (!goal) return std::nullopt;
      s.term = *goal;
      if (!expect(TokenKind::right_paren, "')' to close 'do('")) return std::nullopt;
      if (!expect(TokenKind::right_paren, "')' to close 'call(' at " + at_text(s.position)))
        return std::nullopt;
      return s;
    }
    if (word == "activate" || word == "activate_parallel") {
      tokens_.next();
      s.kind = word == "activate" ? Statement::Kind::activate : Statement::Kind::activate_parallel;
      if (!expect(TokenKind::left_paren, "'(' after '" + std::string(word) + "'")) return std::nullopt;
      if (tokens_.at(TokenKind::left_bracket)) {
        const SourcePosition open = tokens_.next().position;
        if (tokens_.at(TokenKind::right_bracket)) {
          expected("at least one pattern in the list of '" + std::string(word) + "'");
          return std::nullopt;
        }
        for (;;) {
          auto c = pattern_call(p);
          if (!c) return std::nullopt;
          s.calls.push_back(std::move(*c));
          if (tokens_.accept(TokenKind::comma)) continue;
          if (tokens_.accept(TokenKind::right_bracket)) break;
          expected("',' or ']' to close '[' at " + at_text(open));
          return std::nullopt;
        }
      } else {
        auto c = pattern_call(p);
        if (!c) return std::nullopt;
        s.calls.push_back(std::move(*c));
      }
      if (!expect(TokenKind::right_paren,
                  "')' to close '" + std::string(word) + "(' at " + at_text(s.position))) {
        return std::nullopt;
      }
      return s;
    }
    if (word == "assert" || word == "retract") {
      tokens_.next();
      s.kind = word == "assert" ? Statement::Kind::assert_fact : Statement::Kind::retract_fact;
      auto fact = callable_term(p, "a fact after '" + std::string(word) + "'");
      if (!fact) return std::nullopt;
      s.term = *fact;
      return s;
    }
    if (word == "enable") {
      tokens_.next();
      s.kind = Statement::Kind::enable;
      if (!expect(TokenKind::left_paren, "'(' after 'enable'")) return std::nullopt;
      auto c = pattern_call(p);
      if (!c) return std::nullopt;
      s.calls.push_back(std::move(*c));
      if (!expect(TokenKind::right_paren, "')' to close 'enable(' at " + at_text(s.position)))
        return std::nullopt;
      return s;
    }
    unknown_statement();
    return std::nullopt;
  }

  // A word in statement position that is no statement: a misspelt keyword gets a suggestion.
  void unknown_statement() {
    const kb::Token& t = tokens_.peek();
    if (t.kind == TokenKind::identifier) {
      const std::string best = closest(t.text, kStatementWords);
      if (!best.empty()) {
        tokens_.error(t.position,
                      "unknown statement '" + std::string(t.text) + "': did you mean '" + best + "'?");
        return;
      }
    }
    expected(kExpectedStatement);
  }

  std::optional<kb::Term> callable_term(Pattern& p, std::string_view what) {
    const kb::Token& t = tokens_.peek();
    if (t.kind != TokenKind::identifier && t.kind != TokenKind::quoted_symbol) {
      expected(what);
      return std::nullopt;
    }
    if (t.kind == TokenKind::identifier && p.variables.is_variable_name(t.text)) {
      tokens_.error(t.position,
                    "expected " + std::string(what) + ", found variable '" + std::string(t.text) + "'");
      return std::nullopt;
    }
    kb::FormulaParser parser(tokens_, p.variables);
    return parser.term();
  }

  // call ::= name [ '(' term { ',' term } ')' ]
  std::optional<PatternCall> pattern_call(Pattern& p) {
    const kb::Token& t = tokens_.peek();
    if (t.kind != TokenKind::identifier || is_reserved_word(t.text) || p.variables.is_variable_name(t.text)) {
      expected("a pattern name");
      return std::nullopt;
    }
    PatternCall c;
    c.position = t.position;
    auto term = callable_term(p, "a pattern name");
    if (!term) return std::nullopt;
    c.name = term->functor();
    auto args = term->arguments();
    c.arguments.assign(args.begin(), args.end());
    return c;
  }

  kb::Diagnostics local_;
  kb::TokenStream tokens_;
  std::string file_;
  std::size_t lexer_diagnostics_ = 0;
  std::vector<std::size_t> dropped_;  // indices into local_ of diagnostics not to hand on
  bool name_given_ = false;           // of the frame being parsed
};

}  // namespace

bool is_reserved_word(std::string_view word) {
  return std::find(kReserved.begin(), kReserved.end(), word) != kReserved.end();
}

std::vector<Pattern> parse_patterns(std::string_view text, const std::string& file,
                                    kb::Diagnostics& diagnostics) {
  return PatternParser(text, file).run(diagnostics);
}

}  // namespace interrap::reactor

#include "cooperation/message.h"

#include <array>
#include <charconv>
#include <cmath>

#include "kb/formula.h"
#include "kb/lexer.h"
#include "kb/parser.h"
#include "kb/printer.h"

namespace interrap::cooperation {
namespace {

constexpr std::array<std::string_view, kPerformativeCount> kPerformativeNames = {
    "cfp",     "propose", "refuse",  "accept-proposal", "reject-proposal", "inform-done",
    "failure", "cancel",  "request", "agree",           "inform",
};

void append_number(std::string& out, double value) {
  char buffer[64];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  std::string_view s(buffer, static_cast<std::size_t>(end - buffer));
  out += s;
  // An integral value reads back as an integer, which the parser accepts for reply-by as well; the
  // decimal point only keeps the text unambiguous for a reader.
  if (std::isfinite(value) && s.find_first_of(".e") == std::string_view::npos) out += ".0";
}

// True when token `b` starts right where token `a` ends: `accept-proposal` lexes as three tokens.
bool adjacent(const kb::Token& a, const kb::Token& b) {
  return a.position.line == b.position.line &&
         a.position.column + static_cast<std::uint32_t>(a.text.size()) == b.position.column;
}

// A hyphenated word such as `accept-proposal` or `conversation-id`: identifiers joined by '-' with no
// space between. Returns the empty string, having reported nothing, when the next token is no identifier.
std::string hyphenated_word(kb::TokenStream& tokens) {
  if (!tokens.at(kb::TokenKind::identifier)) return {};
  const kb::Token* last = &tokens.next();
  std::string word(last->text);
  while (tokens.at(kb::TokenKind::minus) && tokens.peek(1).kind == kb::TokenKind::identifier &&
         adjacent(*last, tokens.peek()) && adjacent(tokens.peek(), tokens.peek(1))) {
    tokens.next();
    last = &tokens.next();
    word += '-';
    word += last->text;
  }
  return word;
}

std::string performative_list() {
  std::string out;
  for (std::size_t i = 0; i < kPerformativeNames.size(); ++i) {
    if (i != 0) out += i + 1 == kPerformativeNames.size() ? " or " : ", ";
    out += '\'';
    out += kPerformativeNames[i];
    out += '\'';
  }
  return out;
}

// name ::= identifier | quoted-symbol
std::optional<std::string> agent_name(kb::TokenStream& tokens, std::string_view what) {
  if (tokens.at(kb::TokenKind::identifier)) return std::string(tokens.next().text);
  if (tokens.at(kb::TokenKind::quoted_symbol)) return tokens.next().value;
  tokens.error_expected(what);
  return std::nullopt;
}

enum class Parameter : std::uint8_t {
  sender,
  receiver,
  conversation_id,
  reply_with,
  in_reply_to,
  reply_by,
  content
};
constexpr std::array<std::string_view, 7> kParameterNames = {
    "sender", "receiver", "conversation-id", "reply-with", "in-reply-to", "reply-by", "content",
};

std::optional<Parameter> parse_parameter_name(std::string_view name) {
  for (std::size_t i = 0; i < kParameterNames.size(); ++i) {
    if (kParameterNames[i] == name) return static_cast<Parameter>(i);
  }
  return std::nullopt;
}

std::string parameter_list() {
  std::string out;
  for (std::size_t i = 0; i < kParameterNames.size(); ++i) {
    if (i != 0) out += ", ";
    out += ':';
    out += kParameterNames[i];
  }
  return out;
}

// Skips to the token after the ')' that closes the message whose '(' was consumed (`depth` 1), or to
// the end; used to recover after an error so the next message is read.
void skip_message(kb::TokenStream& tokens, int depth) {
  while (!tokens.at_end() && depth > 0) {
    const kb::Token& t = tokens.next();
    if (t.kind == kb::TokenKind::left_paren) ++depth;
    if (t.kind == kb::TokenKind::right_paren) --depth;
  }
}

// message ::= '(' performative { parameter } ')'
// Consumes the message, or on error everything up to its closing ')', so parsing can go on.
std::optional<Message> read_message(kb::TokenStream& tokens) {
  const kb::SourcePosition start = tokens.peek().position;
  if (!tokens.expect(kb::TokenKind::left_paren, "'(' to open a message")) {
    // Skip the stray token, and whatever follows up to the next '(' on a later message.
    while (!tokens.at_end() && !tokens.at(kb::TokenKind::left_paren))
      tokens.next();
    return std::nullopt;
  }
  const std::size_t errors_before = tokens.diagnostics().error_count();
  Message message;
  const kb::SourcePosition performative_at = tokens.peek().position;
  const std::string performative_text = hyphenated_word(tokens);
  if (performative_text.empty()) {
    tokens.error_expected("a performative");
    skip_message(tokens, 1);
    return std::nullopt;
  }
  if (auto p = parse_performative(performative_text)) {
    message.performative = *p;
  } else {
    tokens.error(performative_at,
                 "unknown performative '" + performative_text + "'; expected " + performative_list());
  }

  std::array<bool, kParameterNames.size()> seen{};
  bool closed = false;
  while (!tokens.at_end()) {
    if (tokens.accept(kb::TokenKind::right_paren)) {
      closed = true;
      break;
    }
    const kb::SourcePosition parameter_at = tokens.peek().position;
    if (!tokens.expect(kb::TokenKind::colon, "':' before a message parameter or ')' to close the message")) {
      skip_message(tokens, 1);
      return std::nullopt;
    }
    const std::string name = hyphenated_word(tokens);
    if (name.empty()) {
      tokens.error_expected("a parameter name after ':'");
      skip_message(tokens, 1);
      return std::nullopt;
    }
    const auto parameter = parse_parameter_name(name);
    if (!parameter) {
      tokens.error(parameter_at,
                   "unknown message parameter ':" + name + "'; expected one of " + parameter_list());
      skip_message(tokens, 1);
      return std::nullopt;
    }
    const auto index = static_cast<std::size_t>(*parameter);
    if (seen[index]) tokens.error(parameter_at, "duplicate parameter ':" + name + "'");
    seen[index] = true;

    bool ok = true;
    switch (*parameter) {
      case Parameter::sender: {
        auto n = agent_name(tokens, "an agent name after ':sender'");
        if (n) message.sender = std::move(*n);
        ok = n.has_value();
        break;
      }
      case Parameter::receiver: {
        if (!tokens.expect(kb::TokenKind::left_paren, "'(set' to open the receivers") ||
            !tokens.expect_word("set", "'set' after '(' of the receivers")) {
          ok = false;
          break;
        }
        message.receivers.clear();
        while (ok && !tokens.accept(kb::TokenKind::right_paren)) {
          auto n = agent_name(tokens, "an agent name or ')' to close the receivers");
          if (n) message.receivers.push_back(std::move(*n));
          ok = n.has_value();
        }
        break;
      }
      case Parameter::conversation_id:
      case Parameter::reply_with:
      case Parameter::in_reply_to: {
        if (!tokens.at(kb::TokenKind::string)) {
          tokens.error_expected("a string after ':" + name + "'");
          ok = false;
          break;
        }
        std::string value = tokens.next().value;
        if (*parameter == Parameter::conversation_id) message.conversation_id = std::move(value);
        if (*parameter == Parameter::reply_with) message.reply_with = std::move(value);
        if (*parameter == Parameter::in_reply_to) message.in_reply_to = std::move(value);
        break;
      }
      case Parameter::reply_by: {
        const bool negative = tokens.accept(kb::TokenKind::minus);
        if (tokens.at(kb::TokenKind::integer)) {
          message.reply_by = static_cast<double>(tokens.next().integer);
        } else if (tokens.at(kb::TokenKind::real)) {
          message.reply_by = tokens.next().real;
        } else {
          tokens.error_expected("a number of seconds after ':reply-by'");
          ok = false;
          break;
        }
        if (negative) message.reply_by = -*message.reply_by;
        break;
      }
      case Parameter::content: {
        const kb::SourcePosition content_at = tokens.peek().position;
        kb::VariableTable variables;
        auto term = kb::FormulaParser(tokens, variables).term();
        if (!term) {
          ok = false;
          break;
        }
        if (!term->is_ground()) {
          tokens.error(content_at, "message content must be ground: it contains a variable");
        }
        message.content = *term;
        break;
      }
    }
    if (!ok) {
      skip_message(tokens, 1);
      return std::nullopt;
    }
  }
  if (!closed) {
    tokens.error(tokens.peek().position, "expected ')' to close the message opened at " +
                                             std::to_string(start.line) + ":" + std::to_string(start.column) +
                                             ", found end of input");
    return std::nullopt;
  }
  if (!seen[static_cast<std::size_t>(Parameter::sender)]) {
    tokens.error(start, "message without ':sender'");
  }
  if (tokens.diagnostics().error_count() != errors_before) return std::nullopt;
  return message;
}

}  // namespace

std::string_view to_string(Performative performative) {
  return kPerformativeNames[static_cast<std::size_t>(performative)];
}

std::optional<Performative> parse_performative(std::string_view text) {
  for (std::size_t i = 0; i < kPerformativeNames.size(); ++i) {
    if (kPerformativeNames[i] == text) return static_cast<Performative>(i);
  }
  return std::nullopt;
}

Message make_reply(const Message& original, Performative performative, std::string sender, kb::Term content) {
  Message reply;
  reply.performative = performative;
  reply.sender = std::move(sender);
  reply.receivers.push_back(original.sender);
  reply.conversation_id = original.conversation_id;
  reply.in_reply_to = original.reply_with;
  reply.content = content;
  return reply;
}

std::string to_string(const Message& message) {
  std::string out = "(";
  out += to_string(message.performative);
  out += " :sender ";
  out += kb::quote_symbol(message.sender);
  out += " :receiver (set";
  for (const auto& r : message.receivers) {
    out += ' ';
    out += kb::quote_symbol(r);
  }
  out += ')';
  if (!message.conversation_id.empty()) {
    out += " :conversation-id ";
    out += kb::quote_string(message.conversation_id);
  }
  if (!message.reply_with.empty()) {
    out += " :reply-with ";
    out += kb::quote_string(message.reply_with);
  }
  if (!message.in_reply_to.empty()) {
    out += " :in-reply-to ";
    out += kb::quote_string(message.in_reply_to);
  }
  if (message.reply_by) {
    out += " :reply-by ";
    append_number(out, *message.reply_by);
  }
  if (!message.content.is_none()) {
    out += " :content ";
    out += kb::to_string(message.content);
  }
  out += ')';
  return out;
}

namespace {

// The ids as terms. A string is interned for the life of the process (kb/term.h), and a fleet makes
// new conversation ids and reply tags for every order, probe and joint plan: carried as strings, a
// run of weeks would grow the text table without bound (the soak run, docs/reliability.md). So an id
// travels as id(Chunk, ...), its bytes packed seven to a non-negative integer (the first byte lowest,
// the last chunk padded with zero bytes), a compound term the collector frees; the empty id is the
// symbol `id`. An id with a zero byte in it cannot be packed and stays a string; message_from_term
// reads strings too, as a hand-written message has them.
constexpr std::size_t kIdBytesPerChunk = 7;

kb::Term id_term(std::string_view id) {
  if (id.empty()) return kb::Term::symbol("id");
  if (id.find('\0') != std::string_view::npos) return kb::Term::string(id);
  std::vector<kb::Term> chunks;
  chunks.reserve((id.size() + kIdBytesPerChunk - 1) / kIdBytesPerChunk);
  for (std::size_t i = 0; i < id.size(); i += kIdBytesPerChunk) {
    std::uint64_t chunk = 0;
    for (std::size_t k = 0; k < kIdBytesPerChunk && i + k < id.size(); ++k)
      chunk |= std::uint64_t{static_cast<unsigned char>(id[i + k])} << (8 * k);
    chunks.push_back(kb::Term::integer(static_cast<std::int64_t>(chunk)));
  }
  return kb::Term::compound(kb::Symbol::intern("id"), chunks);
}

// The id an id_term (or a string) stands for; nullopt for any other shape, for a chunk out of range,
// and for padding anywhere but at the end of the last chunk.
std::optional<std::string> id_from_term(const kb::Term& term) {
  if (term.is_string()) return std::string(term.as_string());
  if (term.is_symbol()) {
    if (term.as_symbol().name() == "id") return std::string();
    return std::nullopt;
  }
  if (!term.is_compound() || term.functor().name() != "id") return std::nullopt;
  const auto chunks = term.arguments();
  std::string id;
  id.reserve(chunks.size() * kIdBytesPerChunk);
  for (std::size_t j = 0; j < chunks.size(); ++j) {
    if (!chunks[j].is_integer() || chunks[j].as_integer() <= 0 ||
        chunks[j].as_integer() >= (std::int64_t{1} << (8 * kIdBytesPerChunk)))
      return std::nullopt;
    std::uint64_t chunk = static_cast<std::uint64_t>(chunks[j].as_integer());
    std::size_t bytes = 0;
    for (; bytes < kIdBytesPerChunk && (chunk >> (8 * bytes)) != 0; ++bytes)
      if (((chunk >> (8 * bytes)) & 0xff) == 0) return std::nullopt;              // a zero byte inside
    if (bytes < kIdBytesPerChunk && j + 1 != chunks.size()) return std::nullopt;  // padding inside
    for (std::size_t k = 0; k < bytes; ++k)
      id += static_cast<char>((chunk >> (8 * k)) & 0xff);
  }
  return id;
}

}  // namespace

kb::Term to_term(const Message& message) {
  std::vector<kb::Term> receivers;
  receivers.reserve(message.receivers.size());
  for (const std::string& r : message.receivers)
    receivers.push_back(kb::Term::symbol(r));
  const std::array<kb::Term, 8> arguments = {
      kb::Term::symbol(to_string(message.performative)),
      kb::Term::symbol(message.sender),
      receivers.empty() ? kb::Term::symbol("to") : kb::Term::compound(kb::Symbol::intern("to"), receivers),
      id_term(message.conversation_id),
      id_term(message.reply_with),
      id_term(message.in_reply_to),
      message.reply_by ? kb::Term::compound("reply_by", {kb::Term::real(*message.reply_by)})
                       : kb::Term::symbol("no_reply_by"),
      message.content.is_none() ? kb::Term::symbol("no_content")
                                : kb::Term::compound("content", {message.content}),
  };
  return kb::Term::compound(kb::Symbol::intern("acl"), arguments);
}

std::optional<Message> message_from_term(const kb::Term& term) {
  if (!term.is_compound() || term.functor().name() != "acl" || term.arity() != 8) return std::nullopt;
  const auto a = term.arguments();
  if (!a[0].is_symbol() || !a[1].is_symbol()) return std::nullopt;
  std::optional<std::string> conversation_id = id_from_term(a[3]), reply_with = id_from_term(a[4]),
                             in_reply_to = id_from_term(a[5]);
  if (!conversation_id || !reply_with || !in_reply_to) return std::nullopt;
  const std::optional<Performative> performative = parse_performative(a[0].as_symbol().name());
  if (!performative) return std::nullopt;
  Message m;
  m.performative = *performative;
  m.sender = std::string(a[1].as_symbol().name());
  if (a[2].is_compound() && a[2].functor().name() == "to") {
    for (const kb::Term& r : a[2].arguments()) {
      if (!r.is_symbol()) return std::nullopt;
      m.receivers.emplace_back(r.as_symbol().name());
    }
  } else if (!(a[2].is_symbol() && a[2].as_symbol().name() == "to")) {
    return std::nullopt;
  }
  m.conversation_id = std::move(*conversation_id);
  m.reply_with = std::move(*reply_with);
  m.in_reply_to = std::move(*in_reply_to);
  if (a[6].is_compound() && a[6].functor().name() == "reply_by" && a[6].arity() == 1 &&
      a[6].arguments()[0].is_number() && std::isfinite(a[6].arguments()[0].as_number())) {
    m.reply_by = a[6].arguments()[0].as_number();
  } else if (!(a[6].is_symbol() && a[6].as_symbol().name() == "no_reply_by")) {
    return std::nullopt;
  }
  if (a[7].is_compound() && a[7].functor().name() == "content" && a[7].arity() == 1) {
    m.content = a[7].arguments()[0];
  } else if (!(a[7].is_symbol() && a[7].as_symbol().name() == "no_content")) {
    return std::nullopt;
  }
  return m;
}

std::optional<Message> parse_message(std::string_view text, kb::Diagnostics& diagnostics,
                                     const std::string& file) {
  const std::size_t errors_before = diagnostics.error_count();
  kb::TokenStream tokens(kb::tokenize(text, file, diagnostics), file, diagnostics);
  auto message = read_message(tokens);
  if (message && !tokens.at_end()) {
    tokens.error_expected("end of input after the message");
    message.reset();
  }
  if (diagnostics.error_count() != errors_before) return std::nullopt;
  return message;
}

std::vector<Message> parse_messages(std::string_view text, kb::Diagnostics& diagnostics,
                                    const std::string& file) {
  kb::TokenStream tokens(kb::tokenize(text, file, diagnostics), file, diagnostics);
  std::vector<Message> out;
  while (!tokens.at_end()) {
    if (auto m = read_message(tokens)) out.push_back(std::move(*m));
  }
  return out;
}

}  // namespace interrap::cooperation

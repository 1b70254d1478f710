#include "planner/hddl_parser.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <sstream>
#include <utility>
#include <vector>

#include "kb/input_file.h"
#include "planner/hddl_checker.h"

namespace interrap::planner {
namespace {

using kb::Diagnostics;

// kMaxNesting: lists nest at most this deep; deeper input is an error rather than a stack overflow.
// The IPC 2020 domains nest below 10.
constexpr int kMaxNesting = 200;

// kMaxTypes: the most types a domain may declare. The checker keeps the subtype relation as a matrix of
// bits, 12 MB at this size; the IPC 2020 domains declare fewer than 50 types.
constexpr std::size_t kMaxTypes = 10'000;

std::string items(std::size_t n) {
  return std::to_string(n) + (n == 1 ? " item" : " items");
}

std::string at_text(SourcePosition p) {
  return std::to_string(p.line) + ":" + std::to_string(p.column);
}

// Lexer ---------------------------------------------------------------------------------------------

enum class TokenKind : std::uint8_t { open, close, name, variable, keyword, dash, number, end };

struct Token {
  TokenKind kind = TokenKind::end;
  std::string text;  // in lower case
  SourcePosition position;
};

bool is_delimiter(char c) {
  return c == '(' || c == ')' || c == ';' || std::isspace(static_cast<unsigned char>(c));
}

bool is_name_character(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
}

// Symbols PDDL writes where a name could stand: comparison and arithmetic operators.
bool is_operator_word(std::string_view word) {
  return word == "=" || word == "<" || word == ">" || word == "<=" || word == ">=" || word == "+" ||
         word == "*" || word == "/";
}

// Words that start a compound formula or effect rather than an atom.
bool is_connective(std::string_view word) {
  return word == "and" || word == "or" || word == "not" || word == "imply" || word == "forall" ||
         word == "exists" || word == "when" || word == "increase" || word == "decrease" || word == "assign" ||
         word == "scale-up" || word == "scale-down" || is_operator_word(word);
}

// token ::= '(' | ')' | NAME | VARIABLE | KEYWORD | '-' | NUMBER
std::vector<Token> tokenize(std::string_view text, const std::string& file, Diagnostics& diagnostics) {
  std::vector<Token> tokens;
  std::uint32_t line = 1;
  std::uint32_t column = 1;
  std::size_t i = 0;
  auto advance = [&] {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
    ++i;
  };
  while (i < text.size()) {
    const char c = text[i];
    if (std::isspace(static_cast<unsigned char>(c))) {
      advance();
      continue;
    }
    if (c == ';') {
      while (i < text.size() && text[i] != '\n')
        advance();
      continue;
    }
    Token token;
    token.position = {line, column};
    if (c == '(' || c == ')') {
      token.kind = c == '(' ? TokenKind::open : TokenKind::close;
      token.text = std::string(1, c);
      advance();
      tokens.push_back(std::move(token));
      continue;
    }
    const std::size_t start = i;
    while (i < text.size() && !is_delimiter(text[i]))
      advance();
    std::string word(text.substr(start, i - start));
    for (char& ch : word)
      ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    token.text = word;
    const char first = word.front();
    std::string_view body = word;
    if (word == "-") {
      token.kind = TokenKind::dash;
    } else if (first == '?') {
      token.kind = TokenKind::variable;
      body.remove_prefix(1);
      if (body.empty() || !std::isalpha(static_cast<unsigned char>(body.front()))) {
        diagnostics.error(file, token.position, "expected a variable name after '?', found '" + word + "'");
        body = {};
      }
    } else if (first == ':') {
      token.kind = TokenKind::keyword;
      body.remove_prefix(1);
      if (body.empty()) {
        diagnostics.error(file, token.position, "expected a keyword after ':'");
      }
    } else if (std::isdigit(static_cast<unsigned char>(first)) ||
               ((first == '-' || first == '.') && word.size() > 1 &&
                std::isdigit(static_cast<unsigned char>(word[1])))) {
      token.kind = TokenKind::number;
      body = {};
    } else {
      token.kind = TokenKind::name;
      if (is_operator_word(word)) {
        body = {};
      } else if (!std::isalpha(static_cast<unsigned char>(first))) {
        diagnostics.error(file, token.position, "unexpected character '" + std::string(1, first) + "'");
        body = {};
      }
    }
    for (std::size_t k = 0; k < body.size(); ++k) {
      if (!is_name_character(body[k])) {
        const auto offset = static_cast<std::uint32_t>(word.size() - body.size() + k);
        diagnostics.error(file, {token.position.line, token.position.column + offset},
                          "unexpected character '" +
                              std::string(1, text[start + word.size() - body.size() + k]) + "' in '" +
                              std::string(text.substr(start, word.size())) + "'");
        break;
      }
    }
    tokens.push_back(std::move(token));
  }
  Token end;
  end.position = {line, column};
  tokens.push_back(end);
  return tokens;
}

// Reader: tokens to nested lists --------------------------------------------------------------------

struct Node {
  bool is_list = false;
  Token token;              // an atom; for a list, its '('
  std::vector<Node> items;  // a list
  SourcePosition close;     // a list: its ')', or the end of input when unclosed
  bool closed = true;

  SourcePosition position() const { return token.position; }
  bool is(TokenKind kind) const { return !is_list && token.kind == kind; }
  bool is_word(std::string_view word) const {
    return !is_list && (token.kind == TokenKind::name || token.kind == TokenKind::keyword) &&
           token.text == word;
  }
  // How the node is quoted in a diagnostic: its text, or '(' for a list.
  std::string describe() const { return is_list ? "'('" : "'" + token.text + "'"; }
};

class Reader {
 public:
  Reader(const std::vector<Token>& tokens, const std::string& file, Diagnostics& diagnostics)
      : tokens_(tokens), file_(file), diagnostics_(diagnostics) {}

  // file ::= { node }
  std::vector<Node> read_all() {
    std::vector<Node> nodes;
    while (tokens_[index_].kind != TokenKind::end) {
      if (tokens_[index_].kind == TokenKind::close) {
        diagnostics_.error(file_, tokens_[index_].position, "unexpected ')' that closes nothing");
        ++index_;
        continue;
      }
      nodes.push_back(read(0));
    }
    return nodes;
  }

  SourcePosition end_position() const { return tokens_.back().position; }

 private:
  // node ::= atom | '(' { node } ')'
  Node read(int depth) {
    Node node;
    node.token = tokens_[index_++];
    if (node.token.kind != TokenKind::open) return node;
    node.is_list = true;
    if (depth >= kMaxNesting) {
      diagnostics_.error(file_, node.token.position,
                         "lists nest deeper than " + std::to_string(kMaxNesting) + " levels");
      skip_to_close();
      return node;
    }
    while (true) {
      const Token& t = tokens_[index_];
      if (t.kind == TokenKind::end) {
        diagnostics_.error(
            file_, t.position,
            "expected ')' to close '(' at " + at_text(node.token.position) + ", found end of input");
        node.close = t.position;
        node.closed = false;
        return node;
      }
      if (t.kind == TokenKind::close) {
        node.close = t.position;
        ++index_;
        return node;
      }
      node.items.push_back(read(depth + 1));
    }
  }

  void skip_to_close() {
    int open = 1;
    while (tokens_[index_].kind != TokenKind::end && open > 0) {
      if (tokens_[index_].kind == TokenKind::open) ++open;
      if (tokens_[index_].kind == TokenKind::close) --open;
      ++index_;
    }
  }

  const std::vector<Token>& tokens_;
  std::size_t index_ = 0;
  const std::string& file_;
  Diagnostics& diagnostics_;
};

// Parser --------------------------------------------------------------------------------------------

// A position in the items of one list.
struct Cursor {
  const Node* list;
  std::size_t index = 0;

  bool at_end() const { return index >= list->items.size(); }
  const Node& peek() const { return list->items[index]; }
  const Node& next() { return list->items[index++]; }
  std::size_t remaining() const { return list->items.size() - index; }
};

// An ordering constraint `(< first second)` before it is resolved.
struct OrderPair {
  std::string first;
  std::string second;
  SourcePosition position;
  SourcePosition first_position;
  SourcePosition second_position;
};

// A network as written: subtasks and, for :subtasks, the ordering constraints.
struct WrittenNetwork {
  bool present = false;
  bool ordered = false;  // :ordered-subtasks
  std::vector<TaskCall> subtasks;
  bool has_ordering = false;
  std::vector<OrderPair> ordering;
  SourcePosition position;           // the :subtasks keyword
  SourcePosition ordering_position;  // the :ordering keyword
};

class Parser {
 public:
  Parser(const std::string& file, Diagnostics& diagnostics, SourcePosition end)
      : file_(file), diagnostics_(diagnostics), end_(end) {}

  // domain ::= '(' 'define' '(' 'domain' NAME ')' { domain-item } ')'
  std::optional<Domain> domain(const std::vector<Node>& nodes) {
    const Node* define = define_form(nodes, "domain");
    if (define == nullptr) return std::nullopt;
    Domain domain;
    domain.file = file_;
    domain.position = define->position();
    Cursor c{define, 1};
    if (!header(c, "domain", domain.name)) return std::nullopt;
    while (!c.at_end()) {
      const Node& item = c.next();
      domain_item(item, domain);
    }
    return domain;
  }

  // problem ::= '(' 'define' '(' 'problem' NAME ')' '(' ':domain' NAME ')' { problem-item } ')'
  std::optional<Problem> problem(const std::vector<Node>& nodes) {
    const Node* define = define_form(nodes, "problem");
    if (define == nullptr) return std::nullopt;
    Problem problem;
    problem.file = file_;
    problem.position = define->position();
    Cursor c{define, 1};
    if (!header(c, "problem", problem.name)) return std::nullopt;
    bool has_domain = false;
    bool has_init = false;
    while (!c.at_end()) {
      const Node& item = c.next();
      problem_item(item, problem, has_domain, has_init);
    }
    if (!has_domain) error(define->position(), "the problem has no (:domain NAME)");
    if (!problem.has_htn) {
      error(define->position(),
            "the problem has no :htn; goal-only (classical) problems are outside the supported HTN subset");
    }
    return problem;
  }

 private:
  void error(SourcePosition at, std::string message) { diagnostics_.error(file_, at, std::move(message)); }

  // Reports "expected WHAT, found X" at the next item of `c`, or at its ')' when there is none. Nothing
  // is reported at the end of an unclosed list: the reader has already said that it is unclosed.
  void expected(const Cursor& c, std::string_view what) {
    if (c.at_end()) {
      if (c.list->closed) error(c.list->close, "expected " + std::string(what) + ", found ')'");
      return;
    }
    error(c.peek().position(), "expected " + std::string(what) + ", found " + c.peek().describe());
  }

  void unsupported(SourcePosition at, const std::string& feature) {
    error(at, feature + " outside the supported total-order HDDL subset");
  }

  // The single top-level `(define ...)` of a file.
  const Node* define_form(const std::vector<Node>& nodes, std::string_view kind) {
    const std::string what = "'(define (" + std::string(kind) + " NAME) ...)'";
    if (nodes.empty()) {
      error(end_, "expected " + what + ", found end of input");
      return nullptr;
    }
    const Node& define = nodes.front();
    for (std::size_t i = 1; i < nodes.size(); ++i) {
      error(nodes[i].position(),
            "unexpected " + nodes[i].describe() + " after the end of the " + std::string(kind));
    }
    if (!define.is_list || define.items.empty() || !define.items.front().is_word("define")) {
      const std::string found = define.is_list
                                    ? (define.items.empty() ? "'()'" : define.items.front().describe())
                                    : define.describe();
      error(define.is_list && !define.items.empty() ? define.items.front().position() : define.position(),
            "expected " + what + ", found " + found);
      return nullptr;
    }
    return &define;
  }

  // header ::= '(' KIND NAME ')'
  bool header(Cursor& c, std::string_view kind, std::string& name) {
    if (c.at_end() || !c.peek().is_list) {
      expected(c, "'(" + std::string(kind) + " NAME)'");
      return false;
    }
    const Node& h = c.next();
    Cursor hc{&h};
    if (hc.at_end() || !hc.peek().is_word(kind)) {
      if (!hc.at_end() && (hc.peek().is_word("domain") || hc.peek().is_word("problem"))) {
        error(hc.peek().position(),
              "expected a " + std::string(kind) + " file, found a " + hc.peek().token.text);
      } else {
        expected(hc, "'" + std::string(kind) + "'");
      }
      return false;
    }
    hc.next();
    if (!name_token(hc, std::string(kind) + " name", name)) return false;
    extra_items(hc, "the " + std::string(kind) + " name");
    return true;
  }

  // Reports the items of `c` that are left over after `what`.
  void extra_items(const Cursor& c, std::string_view what) {
    if (!c.at_end()) {
      error(c.peek().position(), "unexpected " + c.peek().describe() + " after " + std::string(what));
    }
  }

  // NAME
  bool name_token(Cursor& c, std::string_view what, std::string& out, SourcePosition* position = nullptr) {
    if (c.at_end() || !c.peek().is(TokenKind::name) || is_operator_word(c.peek().token.text)) {
      expected(c, "a " + std::string(what));
      return false;
    }
    const Node& n = c.next();
    out = n.token.text;
    if (position != nullptr) *position = n.position();
    return true;
  }

  // domain-item ::= requirements | types | constants | predicates | task | method | action
  void domain_item(const Node& item, Domain& domain) {
    if (!item.is_list || item.items.empty() || !item.items.front().is(TokenKind::keyword)) {
      const Node& shown = item.is_list && !item.items.empty() ? item.items.front() : item;
      error(shown.position(),
            "expected a domain section such as '(:types' or '(:action', found " +
                (item.is_list && item.items.empty() ? std::string("'()'") : shown.describe()));
      return;
    }
    const std::string& key = item.items.front().token.text;
    const SourcePosition at = item.items.front().position();
    Cursor c{&item, 1};
    if (key == ":requirements") {
      requirements(c, domain.requirements);
    } else if (key == ":types") {
      types(c, domain);
    } else if (key == ":constants") {
      auto constants = typed_list(c, false, "a constant name");
      domain.constants.insert(domain.constants.end(), constants.begin(), constants.end());
    } else if (key == ":predicates") {
      predicates(c, domain);
    } else if (key == ":task") {
      task(c, item, domain);
    } else if (key == ":method") {
      method(c, item, domain);
    } else if (key == ":action") {
      action(c, item, domain);
    } else if (key == ":functions") {
      unsupported(at, "numeric fluents (:functions) are");
    } else if (key == ":durative-action") {
      unsupported(at, "durative actions (:durative-action) are");
    } else if (key == ":constraints") {
      unsupported(at, "constraints (:constraints) are");
    } else if (key == ":derived" || key == ":axiom") {
      unsupported(at, "derived predicates (" + key + ") are");
    } else {
      error(at, "unknown domain section '" + key +
                    "'; expected :requirements, :types, :constants, :predicates, :task, :method or :action");
    }
  }

  // requirements ::= '(' ':requirements' { KEYWORD } ')'
  void requirements(Cursor& c, std::vector<std::string>& out) {
    static const std::vector<std::string_view> kSupported{":strips",
                                                          ":typing",
                                                          ":negative-preconditions",
                                                          ":disjunctive-preconditions",
                                                          ":equality",
                                                          ":adl",
                                                          ":existential-preconditions",
                                                          ":universal-preconditions",
                                                          ":quantified-preconditions",
                                                          ":conditional-effects",
                                                          ":hierarchy",
                                                          ":method-preconditions"};
    static const std::map<std::string_view, std::string_view> kUnsupported{
        {":durative-actions", "durative actions"},
        {":duration-inequalities", "duration inequalities"},
        {":continuous-effects", "continuous effects"},
        {":numeric-fluents", "numeric fluents"},
        {":fluents", "numeric fluents"},
        {":object-fluents", "object fluents"},
        {":action-costs", "action costs"},
        {":timed-initial-literals", "timed initial literals"},
        {":derived-predicates", "derived predicates"},
        {":preferences", "preferences"},
        {":constraints", "constraints"},
        {":time", "time"},
    };
    while (!c.at_end()) {
      const Node& n = c.next();
      if (!n.is(TokenKind::keyword)) {
        error(n.position(), "expected a requirement such as ':typing', found " + n.describe());
        continue;
      }
      if (auto it = kUnsupported.find(n.token.text); it != kUnsupported.end()) {
        unsupported(n.position(),
                    "the requirement '" + n.token.text + "' (" + std::string(it->second) + ") is");
        continue;
      }
      if (std::find(kSupported.begin(), kSupported.end(), n.token.text) == kSupported.end()) {
        error(n.position(), "unknown requirement '" + n.token.text + "'");
        continue;
      }
      out.push_back(n.token.text);
    }
  }

  // types ::= '(' ':types' typed-list(NAME) ')'
  void types(Cursor& c, Domain& domain) {
    for (auto& t : typed_list(c, false, "a type name")) {
      if (domain.types.size() == kMaxTypes) {
        error(t.position, "more than " + std::to_string(kMaxTypes) + " types");
        return;
      }
      TypeDeclaration declaration{t.name, {}, t.position};
      if (t.type_position.known()) declaration.supertypes.push_back(t.type);
      domain.types.push_back(std::move(declaration));
    }
  }

  // predicates ::= '(' ':predicates' { '(' NAME typed-list(VARIABLE) ')' } ')'
  void predicates(Cursor& c, Domain& domain) {
    while (!c.at_end()) {
      const Node& n = c.next();
      if (!n.is_list) {
        error(n.position(), "expected '(' to start a predicate, found " + n.describe());
        continue;
      }
      Cursor pc{&n};
      Predicate predicate;
      predicate.position = n.position();
      if (!name_token(pc, "predicate name", predicate.name)) continue;
      predicate.parameters = typed_list(pc, true, "a variable");
      domain.predicates.push_back(std::move(predicate));
    }
  }

  // Reads `:keyword value` pairs of an item, one value each. Keywords outside `allowed` are errors.
  std::map<std::string, const Node*> keyword_values(Cursor& c, const std::vector<std::string_view>& allowed,
                                                    const std::string& owner) {
    std::map<std::string, const Node*> values;
    while (!c.at_end()) {
      const Node& key = c.next();
      if (!key.is(TokenKind::keyword)) {
        error(key.position(), "expected a keyword such as '" + std::string(allowed.front()) + "' in " +
                                  owner + ", found " + key.describe());
        continue;
      }
      if (c.at_end()) {
        if (c.list->closed) {
          error(c.list->close, "expected a value after '" + key.token.text + "', found ')'");
        }
        break;
      }
      const Node& value = c.next();
      if (std::find(allowed.begin(), allowed.end(), key.token.text) == allowed.end()) {
        std::string list;
        for (std::size_t i = 0; i < allowed.size(); ++i) {
          if (i != 0) list += i + 1 == allowed.size() ? " or " : ", ";
          list += allowed[i];
        }
        error(key.position(), "unexpected '" + key.token.text + "' in " + owner + "; expected " + list);
        continue;
      }
      if (auto it = values.find(key.token.text); it != values.end()) {
        error(key.position(), "'" + key.token.text + "' appears twice in " + owner);
        continue;
      }
      values[key.token.text] = &key;
      // The value is the node after the keyword; keep the keyword for positions.
      value_of_[&key] = &value;
    }
    return values;
  }

  const Node& value(const Node* key) { return *value_of_.at(key); }

  // parameters ::= '(' typed-list(VARIABLE) ')'
  std::vector<TypedName> parameters(const Node& n) {
    if (!n.is_list) {
      error(n.position(), "expected '(' to start the parameters, found " + n.describe());
      return {};
    }
    Cursor c{&n};
    return typed_list(c, true, "a variable");
  }

  // task ::= '(' ':task' NAME [ ':parameters' parameters ] ')'
  void task(Cursor& c, const Node& item, Domain& domain) {
    Task task;
    task.position = item.position();
    if (!name_token(c, "task name", task.name)) return;
    auto values = keyword_values(c, {":parameters"}, "task '" + task.name + "'");
    if (auto it = values.find(":parameters"); it != values.end())
      task.parameters = parameters(value(it->second));
    domain.tasks.push_back(std::move(task));
  }

  // action ::= '(' ':action' NAME [ ':parameters' parameters ] [ ':precondition' condition ]
  //                [ ':effect' effect ] ')'
  void action(Cursor& c, const Node& item, Domain& domain) {
    Action action;
    action.position = item.position();
    if (!name_token(c, "action name", action.name)) return;
    auto values =
        keyword_values(c, {":parameters", ":precondition", ":effect"}, "action '" + action.name + "'");
    if (auto it = values.find(":parameters"); it != values.end())
      action.parameters = parameters(value(it->second));
    if (auto it = values.find(":precondition"); it != values.end())
      action.precondition = condition(value(it->second), 0);
    if (auto it = values.find(":effect"); it != values.end()) action.effect = effect(value(it->second), 0);
    domain.actions.push_back(std::move(action));
  }

  // method ::= '(' ':method' NAME ':parameters' parameters ':task' task-call
  //                [ ':precondition' condition ] [ network ] [ ':constraints' condition ] ')'
  // HDDL's constraints are (in)equalities of variables; any condition is read and, like the
  // precondition, must hold when the method is chosen.
  void method(Cursor& c, const Node& item, Domain& domain) {
    Method method;
    method.position = item.position();
    if (!name_token(c, "method name", method.name)) return;
    const std::string owner = "method '" + method.name + "'";
    auto values = keyword_values(c,
                                 {":parameters", ":task", ":precondition", ":ordered-subtasks",
                                  ":ordered-tasks", ":subtasks", ":tasks", ":ordering", ":constraints"},
                                 owner);
    if (auto it = values.find(":parameters"); it != values.end())
      method.parameters = parameters(value(it->second));
    if (auto it = values.find(":task"); it != values.end()) {
      if (auto call = task_call(value(it->second))) method.task = std::move(*call);
    } else {
      error(item.position(), owner + " has no :task");
    }
    if (auto it = values.find(":precondition"); it != values.end())
      method.precondition = condition(value(it->second), 0);
    if (auto it = values.find(":constraints"); it != values.end())
      method.constraints = condition(value(it->second), 0);
    WrittenNetwork network = written_network(values, owner);
    method.subtasks = order_network(std::move(network), owner);
    domain.methods.push_back(std::move(method));
  }

  // network ::= ( ':ordered-subtasks' | ':ordered-tasks' ) task-list
  //           | ( ':subtasks' | ':tasks' ) task-list [ ':ordering' ordering ]
  WrittenNetwork written_network(const std::map<std::string, const Node*>& values, const std::string& owner) {
    WrittenNetwork network;
    const Node* ordered = nullptr;
    const Node* unordered = nullptr;
    for (auto key : {":ordered-subtasks", ":ordered-tasks"}) {
      if (auto it = values.find(key); it != values.end()) {
        if (ordered != nullptr) {
          error(it->second->position(), owner + " has both '" + ordered->token.text + "' and '" + key + "'");
        } else {
          ordered = it->second;
        }
      }
    }
    for (auto key : {":subtasks", ":tasks"}) {
      if (auto it = values.find(key); it != values.end()) {
        if (unordered != nullptr || ordered != nullptr) {
          error(it->second->position(), owner + " has both '" +
                                            (ordered != nullptr ? ordered : unordered)->token.text +
                                            "' and '" + key + "'");
        } else {
          unordered = it->second;
        }
      }
    }
    const Node* key = ordered != nullptr ? ordered : unordered;
    if (key != nullptr) {
      network.present = true;
      network.ordered = ordered != nullptr;
      network.position = key->position();
      network.subtasks = task_list(value(key));
    }
    if (auto it = values.find(":ordering"); it != values.end()) {
      if (ordered != nullptr) {
        error(it->second->position(), "':ordering' in " + owner + " goes with ':subtasks', not with '" +
                                          ordered->token.text + "', whose order is already total");
      } else {
        network.has_ordering = true;
        network.ordering_position = it->second->position();
        network.ordering = ordering(value(it->second));
      }
    }
    return network;
  }

  // task-list ::= '(' ')' | subtask | '(' 'and' { subtask } ')'
  std::vector<TaskCall> task_list(const Node& n) {
    std::vector<TaskCall> out;
    if (!n.is_list) {
      error(n.position(), "expected '(' to start the subtasks, found " + n.describe());
      return out;
    }
    if (n.items.empty()) return out;
    if (n.items.front().is_word("and")) {
      for (std::size_t i = 1; i < n.items.size(); ++i) {
        if (auto s = subtask(n.items[i])) out.push_back(std::move(*s));
      }
    } else if (auto s = subtask(n)) {
      out.push_back(std::move(*s));
    }
    return out;
  }

  // subtask ::= task-call | '(' NAME task-call ')'
  std::optional<TaskCall> subtask(const Node& n) {
    if (!n.is_list) {
      error(n.position(), "expected '(' to start a subtask, found " + n.describe());
      return std::nullopt;
    }
    if (n.items.size() >= 2 && n.items[1].is_list) {
      Cursor c{&n};
      std::string id;
      SourcePosition id_position;
      if (!name_token(c, "subtask id", id, &id_position)) return std::nullopt;
      auto call = task_call(c.next());
      extra_items(c, "the subtask");
      if (!call) return std::nullopt;
      call->id = id;
      call->position = n.position();
      return call;
    }
    return task_call(n);
  }

  // task-call ::= '(' NAME { term } ')'
  std::optional<TaskCall> task_call(const Node& n) {
    if (!n.is_list) {
      error(n.position(), "expected '(' to start a task, found " + n.describe());
      return std::nullopt;
    }
    Cursor c{&n};
    TaskCall call;
    call.position = n.position();
    if (!c.at_end()) call.task_position = c.peek().position();
    if (!name_token(c, "task name", call.task)) return std::nullopt;
    call.arguments = terms(c);
    return call;
  }

  // ordering ::= '(' ')' | order | '(' 'and' { order } ')'
  std::vector<OrderPair> ordering(const Node& n) {
    std::vector<OrderPair> out;
    if (!n.is_list) {
      error(n.position(), "expected '(' to start the ordering, found " + n.describe());
      return out;
    }
    if (n.items.empty()) return out;
    if (n.items.front().is_word("and")) {
      for (std::size_t i = 1; i < n.items.size(); ++i) {
        if (auto o = order(n.items[i])) out.push_back(std::move(*o));
      }
    } else if (auto o = order(n)) {
      out.push_back(std::move(*o));
    }
    return out;
  }

  // order ::= '(' '<' NAME NAME ')'
  std::optional<OrderPair> order(const Node& n) {
    if (!n.is_list) {
      error(n.position(), "expected '(<' to start an ordering constraint, found " + n.describe());
      return std::nullopt;
    }
    Cursor c{&n};
    if (c.at_end() || !c.peek().is_word("<")) {
      expected(c, "'<' in an ordering constraint");
      return std::nullopt;
    }
    c.next();
    OrderPair pair;
    pair.position = n.position();
    if (!name_token(c, "subtask id", pair.first, &pair.first_position)) return std::nullopt;
    if (!name_token(c, "subtask id", pair.second, &pair.second_position)) return std::nullopt;
    extra_items(c, "the two subtask ids");
    return pair;
  }

  // Puts the subtasks of a written network in its total order, or reports why the order is not total.
  std::vector<TaskCall> order_network(WrittenNetwork network, const std::string& owner) {
    if (!network.present) {
      if (network.has_ordering)
        error(network.ordering_position, "':ordering' in " + owner + " without ':subtasks'");
      return {};
    }
    std::vector<TaskCall>& subtasks = network.subtasks;
    std::map<std::string, std::size_t> index;
    bool ids_ok = true;
    for (std::size_t i = 0; i < subtasks.size(); ++i) {
      if (subtasks[i].id.empty()) continue;
      if (auto [it, fresh] = index.emplace(subtasks[i].id, i); !fresh) {
        error(subtasks[i].position, "duplicate subtask id '" + subtasks[i].id + "' in " + owner +
                                        " (first at " + at_text(subtasks[it->second].position) + ")");
        ids_ok = false;
      }
    }
    if (network.ordered) return subtasks;
    if (!network.has_ordering) {
      if (subtasks.size() <= 1) return subtasks;
      error(network.position, "partial order is outside the supported total-order HDDL subset: " + owner +
                                  " has " + std::to_string(subtasks.size()) +
                                  " :subtasks and no :ordering (use :ordered-subtasks)");
      return subtasks;
    }
    std::vector<std::vector<std::size_t>> successors(subtasks.size());
    std::vector<std::size_t> predecessors(subtasks.size(), 0);
    for (const auto& pair : network.ordering) {
      auto first = index.find(pair.first);
      auto second = index.find(pair.second);
      if (first == index.end()) {
        error(pair.first_position, "unknown subtask id '" + pair.first + "' in the :ordering of " + owner);
        ids_ok = false;
      }
      if (second == index.end()) {
        error(pair.second_position, "unknown subtask id '" + pair.second + "' in the :ordering of " + owner);
        ids_ok = false;
      }
      if (first == index.end() || second == index.end()) continue;
      successors[first->second].push_back(second->second);
      ++predecessors[second->second];
    }
    if (!ids_ok) return subtasks;
    for (const auto& s : subtasks) {
      if (s.id.empty()) {
        error(s.position, "a subtask of " + owner + " has no id, so the :ordering cannot place it");
        return subtasks;
      }
    }
    // Kahn's algorithm; the order is total exactly when one subtask is ready at every step.
    std::vector<TaskCall> ordered;
    std::vector<bool> taken(subtasks.size(), false);
    for (std::size_t step = 0; step < subtasks.size(); ++step) {
      std::vector<std::size_t> ready;
      for (std::size_t i = 0; i < subtasks.size(); ++i) {
        if (!taken[i] && predecessors[i] == 0) ready.push_back(i);
      }
      if (ready.empty()) {
        std::size_t on_cycle = 0;
        while (taken[on_cycle])
          ++on_cycle;
        error(network.ordering_position,
              "the :ordering of " + owner + " has a cycle through '" + subtasks[on_cycle].id + "'");
        return subtasks;
      }
      if (ready.size() > 1) {
        error(network.ordering_position,
              "partial order is outside the supported total-order HDDL subset: the "
              ":ordering of " +
                  owner + " leaves '" + subtasks[ready[0]].id + "' and '" + subtasks[ready[1]].id +
                  "' unordered");
        return subtasks;
      }
      taken[ready[0]] = true;
      ordered.push_back(subtasks[ready[0]]);
      for (std::size_t s : successors[ready[0]])
        --predecessors[s];
    }
    return ordered;
  }

  // typed-list(X) ::= { X } | X { X } '-' NAME typed-list(X)
  std::vector<TypedName> typed_list(Cursor& c, bool variables, std::string_view what) {
    std::vector<TypedName> out;
    std::size_t untyped_from = 0;
    while (!c.at_end()) {
      const Node& n = c.next();
      if (n.is(TokenKind::dash)) {
        if (untyped_from == out.size()) {
          error(n.position(), "expected " + std::string(what) + " before '-'");
        }
        if (c.at_end()) {
          expected(c, "a type after '-'");
          break;
        }
        const Node& type = c.next();
        if (type.is_list && !type.items.empty() && type.items.front().is_word("either")) {
          unsupported(type.position(), "'either' types are");
          untyped_from = out.size();
          continue;
        }
        if (!type.is(TokenKind::name) || is_operator_word(type.token.text)) {
          error(type.position(), "expected a type after '-', found " + type.describe());
          untyped_from = out.size();
          continue;
        }
        for (std::size_t i = untyped_from; i < out.size(); ++i) {
          out[i].type = type.token.text;
          out[i].type_position = type.position();
        }
        untyped_from = out.size();
        continue;
      }
      const bool fits =
          variables ? n.is(TokenKind::variable) : n.is(TokenKind::name) && !is_operator_word(n.token.text);
      if (!fits) {
        error(n.position(), "expected " + std::string(what) + ", found " + n.describe());
        continue;
      }
      out.push_back(TypedName{n.token.text, std::string(kObjectType), n.position(), {}});
    }
    return out;
  }

  // term ::= NAME | VARIABLE, until the end of the list
  std::vector<Term> terms(Cursor& c) {
    std::vector<Term> out;
    while (!c.at_end()) {
      const Node& n = c.next();
      if (n.is(TokenKind::variable) || (n.is(TokenKind::name) && !is_operator_word(n.token.text))) {
        out.push_back(Term{n.token.text, n.position()});
      } else if (n.is_list) {
        unsupported(n.position(), "function terms (numeric fluents) are");
      } else {
        error(n.position(), "expected a name or a variable, found " + n.describe());
      }
    }
    return out;
  }

  bool deep(const Node& n, int depth) {
    if (depth <= kMaxNesting) return false;
    error(n.position(), "formulas nest deeper than " + std::to_string(kMaxNesting) + " levels");
    return true;
  }

  // condition ::= '(' ')' | atom | '(' 'not' condition ')' | '(' 'and' { condition } ')'
  //             | '(' 'or' { condition } ')' | '(' 'imply' condition condition ')'
  //             | '(' ( 'forall' | 'exists' ) parameters condition ')' | '(' '=' term term ')'
  Condition condition(const Node& n, int depth) {
    Condition out;
    out.position = n.position();
    if (!n.is_list) {
      error(n.position(), "expected '(' to start a condition, found " + n.describe());
      return out;
    }
    if (n.items.empty() || deep(n, depth)) return out;
    const Node& head = n.items.front();
    const std::string& word = head.token.text;
    Cursor c{&n, 1};
    if (head.is_list || !(head.is(TokenKind::name))) {
      error(head.position(),
            "expected a predicate or a connective such as 'and' after '(', found " + head.describe());
      return out;
    }
    if (word == "and" || word == "or") {
      out.kind = word == "and" ? Condition::Kind::conjunction : Condition::Kind::disjunction;
      while (!c.at_end())
        out.children.push_back(condition(c.next(), depth + 1));
    } else if (word == "not") {
      out.kind = Condition::Kind::negation;
      if (c.remaining() != 1) {
        error(head.position(), "'not' takes one condition, found " + std::to_string(c.remaining()));
        if (c.at_end()) return Condition{};
      }
      out.children.push_back(condition(c.next(), depth + 1));
    } else if (word == "imply") {
      out.kind = Condition::Kind::implication;
      if (c.remaining() != 2) {
        error(head.position(), "'imply' takes two conditions, found " + std::to_string(c.remaining()));
        return Condition{};
      }
      out.children.push_back(condition(c.next(), depth + 1));
      out.children.push_back(condition(c.next(), depth + 1));
    } else if (word == "forall" || word == "exists") {
      out.kind = word == "forall" ? Condition::Kind::universal : Condition::Kind::existential;
      if (c.remaining() != 2) {
        error(head.position(),
              "'" + word + "' takes a parameter list and a condition, found " + items(c.remaining()));
        return Condition{};
      }
      out.variables = parameters(c.next());
      out.children.push_back(condition(c.next(), depth + 1));
    } else if (word == "=") {
      out.kind = Condition::Kind::equality;
      if (c.remaining() != 2) {
        error(head.position(), "'=' takes two terms, found " + std::to_string(c.remaining()));
        return Condition{};
      }
      out.arguments = terms(c);
      if (out.arguments.size() != 2) return Condition{};
    } else if (word == "<" || word == ">" || word == "<=" || word == ">=") {
      unsupported(head.position(), "numeric comparisons ('" + word + "') are");
    } else if (word == "preference") {
      unsupported(head.position(), "preferences ('preference') are");
    } else if (is_operator_word(word)) {
      error(head.position(),
            "expected a predicate or a connective such as 'and' after '(', found '" + word + "'");
    } else {
      out.kind = Condition::Kind::atom;
      out.predicate = word;
      out.arguments = terms(c);
    }
    return out;
  }

  // effect ::= '(' ')' | atom | '(' 'not' atom ')' | '(' 'and' { effect } ')'
  //          | '(' 'forall' parameters effect ')' | '(' 'when' condition effect ')'
  Effect effect(const Node& n, int depth) {
    Effect out;
    out.position = n.position();
    if (!n.is_list) {
      error(n.position(), "expected '(' to start an effect, found " + n.describe());
      return out;
    }
    if (n.items.empty() || deep(n, depth)) return out;
    const Node& head = n.items.front();
    const std::string& word = head.token.text;
    Cursor c{&n, 1};
    if (head.is_list || !head.is(TokenKind::name)) {
      error(head.position(),
            "expected a predicate or 'and', 'not', 'forall', 'when' after '(', found " + head.describe());
      return out;
    }
    if (word == "and") {
      while (!c.at_end())
        out.children.push_back(effect(c.next(), depth + 1));
    } else if (word == "not") {
      if (c.remaining() != 1) {
        error(head.position(), "'not' takes one atom, found " + items(c.remaining()));
        return Effect{};
      }
      const Node& atom = c.next();
      if (!atom.is_list || atom.items.empty() || !atom.items.front().is(TokenKind::name) ||
          is_connective(atom.items.front().token.text)) {
        error(atom.position(),
              "'not' in an effect takes an atom, found " +
                  (atom.is_list && !atom.items.empty() ? atom.items.front().describe() : atom.describe()));
        return Effect{};
      }
      Effect inner = effect(atom, depth + 1);
      if (inner.kind != Effect::Kind::add) return Effect{};
      inner.kind = Effect::Kind::remove;
      inner.position = n.position();
      return inner;
    } else if (word == "forall") {
      out.kind = Effect::Kind::universal;
      if (c.remaining() != 2) {
        error(head.position(),
              "'forall' takes a parameter list and an effect, found " + items(c.remaining()));
        return Effect{};
      }
      out.variables = parameters(c.next());
      out.children.push_back(effect(c.next(), depth + 1));
    } else if (word == "when") {
      out.kind = Effect::Kind::conditional;
      if (c.remaining() != 2) {
        error(head.position(), "'when' takes a condition and an effect, found " + items(c.remaining()));
        return Effect{};
      }
      out.condition.push_back(condition(c.next(), depth + 1));
      out.children.push_back(effect(c.next(), depth + 1));
    } else if (word == "increase" || word == "decrease" || word == "assign" || word == "scale-up" ||
               word == "scale-down") {
      unsupported(head.position(), "numeric effects ('" + word + "') are");
    } else if (is_operator_word(word) || word == "or" || word == "exists" || word == "imply") {
      error(head.position(), "expected an effect, found '" + word + "'");
    } else {
      out.kind = Effect::Kind::add;
      out.predicate = word;
      out.arguments = terms(c);
    }
    return out;
  }

  // problem-item ::= '(' ':requirements' { KEYWORD } ')' | '(' ':domain' NAME ')'
  //                | '(' ':objects' typed-list(NAME) ')' | htn | init | '(' ':goal' condition ')'
  void problem_item(const Node& item, Problem& problem, bool& has_domain, bool& has_init) {
    if (!item.is_list || item.items.empty() || !item.items.front().is(TokenKind::keyword)) {
      const Node& shown = item.is_list && !item.items.empty() ? item.items.front() : item;
      error(shown.position(),
            "expected a problem section such as '(:objects' or '(:init', found " +
                (item.is_list && item.items.empty() ? std::string("'()'") : shown.describe()));
      return;
    }
    const std::string& key = item.items.front().token.text;
    const SourcePosition at = item.items.front().position();
    Cursor c{&item, 1};
    auto once = [&](bool& seen) {
      if (seen) error(at, "'" + key + "' appears twice in the problem");
      seen = true;
    };
    if (key == ":domain") {
      once(has_domain);
      problem.domain_position = at;
      if (name_token(c, "domain name", problem.domain_name)) extra_items(c, "the domain name");
    } else if (key == ":requirements") {
      requirements(c, problem.requirements);
    } else if (key == ":objects") {
      auto objects = typed_list(c, false, "an object name");
      problem.objects.insert(problem.objects.end(), objects.begin(), objects.end());
    } else if (key == ":htn") {
      once(problem.has_htn);
      htn(c, item, problem);
    } else if (key == ":init") {
      once(has_init);
      init(c, problem);
    } else if (key == ":goal") {
      if (problem.goal) error(at, "':goal' appears twice in the problem");
      if (c.remaining() != 1) {
        expected(c, "one goal condition");
        return;
      }
      problem.goal = condition(c.next(), 0);
    } else if (key == ":constraints") {
      unsupported(at, "constraints (:constraints) are");
    } else if (key == ":metric") {
      unsupported(at, "plan metrics (:metric) are");
    } else {
      error(at, "unknown problem section '" + key +
                    "'; expected :domain, :requirements, :objects, :htn, :init or :goal");
    }
  }

  // htn ::= '(' ':htn' [ ':parameters' parameters ] [ network ] [ ':constraints' condition ] ')'
  void htn(Cursor& c, const Node& item, Problem& problem) {
    problem.htn_position = item.position();
    const std::string owner = "the :htn";
    auto values = keyword_values(c,
                                 {":parameters", ":ordered-subtasks", ":ordered-tasks", ":subtasks", ":tasks",
                                  ":ordering", ":constraints"},
                                 owner);
    if (auto it = values.find(":parameters"); it != values.end())
      problem.htn_parameters = parameters(value(it->second));
    if (auto it = values.find(":constraints"); it != values.end())
      problem.htn_constraints = condition(value(it->second), 0);
    problem.htn_subtasks = order_network(written_network(values, owner), owner);
  }

  // init ::= '(' ':init' { '(' NAME { NAME } ')' } ')'
  void init(Cursor& c, Problem& problem) {
    while (!c.at_end()) {
      const Node& n = c.next();
      if (!n.is_list) {
        error(n.position(), "expected '(' to start an atom of :init, found " + n.describe());
        continue;
      }
      Cursor ac{&n};
      if (!ac.at_end() && ac.peek().is_word("=")) {
        unsupported(n.position(), "numeric fluents ('(= ...)' in :init) are");
        continue;
      }
      if (!ac.at_end() && ac.peek().is_word("not")) {
        error(n.position(),
              "'not' in :init: the initial state lists the atoms that hold, all others are false");
        continue;
      }
      GroundAtom atom;
      atom.position = n.position();
      if (!name_token(ac, "predicate name", atom.predicate)) continue;
      while (!ac.at_end()) {
        const Node& a = ac.next();
        if (a.is(TokenKind::name) && !is_operator_word(a.token.text)) {
          atom.arguments.push_back(Term{a.token.text, a.position()});
        } else {
          error(a.position(), "expected an object name, found " + a.describe());
        }
      }
      problem.init.push_back(std::move(atom));
    }
  }

  const std::string& file_;
  Diagnostics& diagnostics_;
  SourcePosition end_;
  std::map<const Node*, const Node*> value_of_;
};

bool before(const kb::Diagnostic& a, const kb::Diagnostic& b) {
  if (a.position.line != b.position.line) return a.position.line < b.position.line;
  return a.position.column < b.position.column;
}

// Hands the diagnostics of one file on in source order.
void append_sorted(Diagnostics& local, Diagnostics& out) {
  std::vector<kb::Diagnostic> all = local.all();
  std::stable_sort(all.begin(), all.end(), before);
  for (auto& d : all)
    out.add(std::move(d));
}

}  // namespace

std::optional<Domain> parse_domain(std::string_view text, const std::string& file, Diagnostics& diagnostics) {
  Diagnostics local;
  const std::vector<Token> tokens = tokenize(text, file, local);
  Reader reader(tokens, file, local);
  const std::vector<Node> nodes = reader.read_all();
  Parser parser(file, local, reader.end_position());
  std::optional<Domain> domain = parser.domain(nodes);
  if (domain) check_domain(*domain, local);
  const bool ok = !local.has_errors();
  append_sorted(local, diagnostics);
  if (!ok) return std::nullopt;
  return domain;
}

std::optional<Problem> parse_problem(std::string_view text, const std::string& file, const Domain& domain,
                                     Diagnostics& diagnostics) {
  Diagnostics local;
  const std::vector<Token> tokens = tokenize(text, file, local);
  Reader reader(tokens, file, local);
  const std::vector<Node> nodes = reader.read_all();
  Parser parser(file, local, reader.end_position());
  std::optional<Problem> problem = parser.problem(nodes);
  if (problem) check_problem(domain, *problem, local);
  const bool ok = !local.has_errors();
  append_sorted(local, diagnostics);
  if (!ok) return std::nullopt;
  return problem;
}

std::optional<Domain> load_domain(const std::string& path, Diagnostics& diagnostics) {
  const std::optional<std::string> text = kb::read_input_file(path, diagnostics);
  if (!text) return std::nullopt;
  return parse_domain(*text, path, diagnostics);
}

std::optional<Problem> load_problem(const std::string& path, const Domain& domain, Diagnostics& diagnostics) {
  const std::optional<std::string> text = kb::read_input_file(path, diagnostics);
  if (!text) return std::nullopt;
  return parse_problem(*text, path, domain, diagnostics);
}

}  // namespace interrap::planner

// The world/agent protocol (domains/remote/protocol.h): every message survives its text form, a term
// of another shape is refused with its reason, and perception changes replayed elsewhere give the same
// facts in the same order (a replace in place stays one).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "cooperation/message.h"
#include "cooperation/mqtt/fragments.h"
#include "domains/remote/protocol.h"
#include "kb/parser.h"
#include "kb/printer.h"

namespace interrap::domains::remote {
namespace {

using kb::Term;

Term atom(std::string_view text) {
  kb::Diagnostics diagnostics;
  kb::VariableTable variables;
  auto t = kb::parse_term(text, variables, diagnostics);
  EXPECT_TRUE(t.has_value()) << diagnostics.format();
  return t.value_or(Term());
}

// Through the wire: the envelope's text form, read back by the fuzzed reader, then decoded.
ProtocolMessage through_text(const ProtocolMessage& m) {
  const std::string text = cooperation::to_string(envelope(m, "world", "f1"));
  kb::Diagnostics diagnostics;
  const auto parsed = cooperation::parse_message(text, diagnostics);
  EXPECT_TRUE(parsed.has_value()) << diagnostics.format() << text;
  std::string error;
  auto decoded = from_term(parsed->content, error);
  EXPECT_TRUE(decoded.has_value()) << error;
  return decoded.value_or(Finish{});
}

std::string decode_error(std::string_view text) {
  std::string error;
  EXPECT_FALSE(from_term(atom(text), error).has_value()) << text;
  return error;
}

TEST(RemoteProtocol, StepRequestSurvivesItsTextForm) {
  StepRequest s;
  s.step = 12;
  s.now = 2.9999999999999996;  // a real that must come back bit for bit
  s.percepts = {{PerceptChange::Kind::add, atom("my_pos(2, 3)"), {}},
                {PerceptChange::Kind::del, atom("object_in_front"), {}},
                {PerceptChange::Kind::set, atom("heading(north)"), atom("heading(east)")}};
  s.statuses = {{kb::Symbol::intern("go"), reactor::ActionStatus::success}};
  s.inbox = {atom("order(o1, pears, s1, t1)"), atom("message(f2, \"a \\\"quoted\\\" word\")")};
  const auto back = std::get<StepRequest>(through_text(s));
  EXPECT_EQ(back.step, 12u);
  EXPECT_EQ(back.now, s.now);
  EXPECT_EQ(back.percepts, s.percepts);
  EXPECT_EQ(back.statuses, s.statuses);
  EXPECT_EQ(back.inbox, s.inbox);
}

TEST(RemoteProtocol, DoneSurvivesItsTextForm) {
  Done d;
  d.step = 4;
  d.sent = {atom("tell(dock, failed(o1, \"no way\"))")};
  d.trace = {"{\"agent\":\"f1\",\"cycle\":4}"};
  d.report.reactor_successes = 3;
  d.report.selected = "walk#2";
  d.report.counters = {{"plans", 2.0}, {"planning_seconds", 0.125}};
  d.report.motion_query_seconds = {0.0015};
  const auto back = std::get<Done>(through_text(d));
  EXPECT_EQ(back.step, 4u);
  EXPECT_EQ(back.sent, d.sent);
  EXPECT_EQ(back.trace, d.trace);
  EXPECT_EQ(back.report.reactor_successes, 3u);
  EXPECT_EQ(back.report.selected, "walk#2");
  EXPECT_EQ(back.report.counters, d.report.counters);
  EXPECT_EQ(back.report.motion_query_seconds, d.report.motion_query_seconds);
  d.sent.clear();
  EXPECT_EQ(kb::to_string(to_term(d)).find("sent,"), 8u);  // done(4, sent, ...: an empty list is its name
}

TEST(RemoteProtocol, ShortMessagesSurviveTheirTextForm) {
  EXPECT_TRUE(std::holds_alternative<Ready>(through_text(Ready{})));
  EXPECT_TRUE(std::get<Start>(through_text(Start{true})).tracing);
  const auto e = std::get<Execute>(through_text(Execute{5, 2, atom("turn(left)")}));
  EXPECT_EQ(e.step, 5u);
  EXPECT_EQ(e.k, 2u);
  EXPECT_EQ(e.primitive, atom("turn(left)"));
  const auto x = std::get<Executed>(through_text(Executed{5, 2, reactor::ActionStatus::running}));
  EXPECT_EQ(x.status, reactor::ActionStatus::running);
  EXPECT_TRUE(std::holds_alternative<Finish>(through_text(Finish{})));
}

TEST(RemoteProtocol, OtherShapesAreRefusedWithTheirReason) {
  EXPECT_EQ(decode_error("step(1, 2)"), "step: expected 5 arguments, found 2");
  EXPECT_EQ(decode_error("hello(1)"), "unknown protocol term hello/1");
  EXPECT_EQ(decode_error("\"ready\""), "expected a protocol term, found a string");
  EXPECT_EQ(decode_error("execute(-1, 1, go)"), "execute: expected a step, a number and a primitive");
  EXPECT_EQ(decode_error("executed(1, 1, maybe)"),
            "executed: expected a step, a number and running|success|failure");
  EXPECT_EQ(decode_error("step(1, 0.5, percepts(add(3)), statuses, inbox)"),
            "percepts: expected add(Fact), del(Fact) or set(Old, New) of one predicate, found add");
  EXPECT_EQ(decode_error("step(1, 0.5, percepts(set(a(1), b(1))), statuses, inbox)"),
            "percepts: expected add(Fact), del(Fact) or set(Old, New) of one predicate, found set");
  EXPECT_EQ(decode_error("step(1, 0.5, percepts, statuses(status(go, later)), inbox)"),
            "statuses: expected status(Name, running|success|failure)");
  EXPECT_EQ(decode_error("step(1, 0.5, percepts, statuses, mail)"),
            "step: expected inbox(...) as the 5th argument");
  EXPECT_EQ(decode_error("done(1, sent, trace(3), report(0, \"\", counters, motion))"),
            "trace: expected strings");
  EXPECT_EQ(decode_error("done(1, sent, trace, report(0, \"\", counters(c(\"x\", y)), motion))"),
            "counters: expected c(\"name\", Number)");
  EXPECT_EQ(decode_error("done(1, sent, trace, report(0, \"\", counters, motion(-1.0)))"),
            "motion: expected seconds, a number >= 0");
  EXPECT_EQ(decode_error("done(1, sent, trace, report(0, \"\", counters, motion), same)"),
            "done: expected 4 arguments, found 5");  // the mental model no longer travels
  EXPECT_EQ(decode_error("start(2)"), "start: expected 0 or 1");
}

// The fuzzer's seeds (fuzz/corpus/protocol/) are messages the protocol takes, so that mutations start
// from the shapes that reach the deepest checks.
TEST(RemoteProtocol, TheFuzzerSeedsAreProtocolMessages) {
  int seeds = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::filesystem::path(INTERRAP_SOURCE_DIR) /
                                                               "fuzz/corpus/protocol")) {
    std::ifstream in(entry.path());
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (text.starts_with("#fragments\n")) {
      // A series of fragments (fuzz/protocol_fuzzer.cpp): STREAM SEQ K/N/FIRST PAYLOAD a line. Its
      // first message completes from fragments in the wrong order; the rest are refused.
      cooperation::FragmentAssembler assembler(4096, 6000);
      std::istringstream lines(text.substr(11));
      std::string line, whole, error;
      std::vector<cooperation::FragmentAssembler::Result> results;
      while (std::getline(lines, line)) {
        std::istringstream words(line);
        std::string stream, header;
        std::uint64_t seq = 0;
        words >> stream >> seq >> header;
        const std::size_t at = stream.size() + std::to_string(seq).size() + header.size() + 3;
        const auto h = cooperation::parse_fragment_header(header, error);
        ASSERT_TRUE(h.has_value()) << error;
        results.push_back(
            assembler.add(stream, seq, *h, at <= line.size() ? line.substr(at) : "", whole, error));
        if (results.back() == cooperation::FragmentAssembler::Result::complete) text = whole;
      }
      using R = cooperation::FragmentAssembler::Result;
      EXPECT_EQ(results, (std::vector<R>{R::incomplete, R::incomplete, R::complete, R::incomplete,
                                         R::malformed, R::malformed, R::malformed}))
          << entry.path();
      EXPECT_EQ(error, "fragment 2/2 has seq 9, not FIRST + K - 1 = 6");
    }
    while (!text.empty() && text.back() == '\n')
      text.pop_back();
    kb::Diagnostics diagnostics;
    const auto message = cooperation::parse_message(text, diagnostics);
    ASSERT_TRUE(message.has_value()) << entry.path() << ": " << diagnostics.format();
    std::string error;
    EXPECT_TRUE(from_term(message->content, error).has_value()) << entry.path() << ": " << error;
    ++seeds;
  }
  EXPECT_GE(seeds, 4);
}

// The facts of `base` in the order its relations hold them (the order queries find them in).
std::vector<std::string> in_order(const kb::FactBase& base) {
  std::vector<std::string> out;
  for (const auto& r : base.relations()) {
    for (std::uint32_t id : r->rows())
      out.push_back(kb::to_string(Term::compound(r->key().name, r->row(id))));
  }
  return out;
}

TEST(RemoteProtocol, PerceptionReplayedElsewhereKeepsTheOrderOfFacts) {
  kb::FactBase world, agent, unmarked;
  for (kb::FactBase* base : {&world, &agent, &unmarked}) {
    for (const char* f : {"seen(1)", "seen(2)", "seen(3)", "near"})
      base->assert_fact(atom(f));
  }
  world.begin_cycle();
  // A replace in place keeps seen(1)'s row; a retract and an assert would move seen(3) into it.
  const std::array<Term, 1> one{Term::integer(1)}, nine{Term::integer(9)};
  world.replace_fact(kb::Symbol::intern("seen"), one, nine);
  world.retract_fact(atom("seen(2)"));
  world.assert_fact(atom("seen(4)"));
  world.retract_fact(atom("near"));
  const std::vector<PerceptChange> changes = percept_changes(world.journal());
  ASSERT_EQ(changes.size(), 4u);
  EXPECT_EQ(changes[0].kind, PerceptChange::Kind::set);
  EXPECT_EQ(changes[0].old, atom("seen(1)"));
  EXPECT_EQ(changes[0].fact, atom("seen(9)"));
  EXPECT_EQ(changes[1].kind, PerceptChange::Kind::del);
  EXPECT_EQ(changes[2].kind, PerceptChange::Kind::add);
  EXPECT_EQ(changes[3].fact, atom("near"));
  apply_changes(changes, agent);
  EXPECT_EQ(in_order(agent), in_order(world));
  EXPECT_EQ(in_order(agent), (std::vector<std::string>{"seen(9)", "seen(3)", "seen(4)"}));
  // Replayed as a delete and an add, the replace would have moved seen(9) to the end.
  std::vector<PerceptChange> split{{PerceptChange::Kind::del, changes[0].old, {}},
                                   {PerceptChange::Kind::add, changes[0].fact, {}}};
  split.insert(split.end(), changes.begin() + 1, changes.end());
  apply_changes(split, unmarked);
  EXPECT_NE(in_order(unmarked), in_order(world));
}

}  // namespace
}  // namespace interrap::domains::remote

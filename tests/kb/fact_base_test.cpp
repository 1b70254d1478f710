#include "kb/fact_base.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include "kb/printer.h"

namespace interrap::kb {
namespace {

Term sym(std::string_view name) {
  return Term::symbol(name);
}
Term num(std::int64_t value) {
  return Term::integer(value);
}
Term at(std::string_view robot, std::int64_t x, std::int64_t y) {
  return Term::compound("at", {sym(robot), num(x), num(y)});
}
PredicateKey key(std::string_view name, std::uint32_t arity) {
  return PredicateKey{Symbol::intern(name), arity};
}

// The facts of a relation's rows, as printed terms, sorted.
std::vector<std::string> rows_as_text(const Relation& r, std::span<const std::uint32_t> rows) {
  std::vector<std::string> out;
  for (std::uint32_t id : rows)
    out.push_back(to_string(Term::compound(r.key().name, r.row(id))));
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::string> as_text(const std::vector<Term>& terms) {
  std::vector<std::string> out;
  for (const Term& t : terms)
    out.push_back(to_string(t));
  return out;
}

TEST(FactBaseTest, StartsEmpty) {
  FactBase facts;
  EXPECT_EQ(facts.size(), 0u);
  EXPECT_TRUE(facts.facts().empty());
  EXPECT_TRUE(facts.relations().empty());
  EXPECT_EQ(facts.relation(key("at", 3)), nullptr);
  EXPECT_FALSE(facts.contains(at("r1", 1, 2)));
  EXPECT_TRUE(facts.journal().empty());
}

TEST(FactBaseTest, AssertContainsRetract) {
  FactBase facts;
  EXPECT_TRUE(facts.assert_fact(at("r1", 3, 4)));
  EXPECT_TRUE(facts.contains(at("r1", 3, 4)));
  EXPECT_FALSE(facts.contains(at("r1", 4, 3)));
  EXPECT_EQ(facts.size(), 1u);

  const std::vector<Term> args{sym("r1"), num(3), num(4)};
  EXPECT_TRUE(facts.contains(Symbol::intern("at"), args));

  EXPECT_TRUE(facts.retract_fact(at("r1", 3, 4)));
  EXPECT_FALSE(facts.contains(at("r1", 3, 4)));
  EXPECT_EQ(facts.size(), 0u);
}

TEST(FactBaseTest, SymbolAndTermFormsAgree) {
  FactBase facts;
  const std::vector<Term> args{sym("r2"), num(5), num(6)};
  EXPECT_TRUE(facts.assert_fact(Symbol::intern("at"), args));
  EXPECT_FALSE(facts.assert_fact(at("r2", 5, 6)));
  EXPECT_TRUE(facts.contains(at("r2", 5, 6)));
  EXPECT_TRUE(facts.retract_fact(Symbol::intern("at"), args));
  EXPECT_FALSE(facts.retract_fact(at("r2", 5, 6)));
}

TEST(FactBaseTest, DuplicateAssertReturnsFalse) {
  FactBase facts;
  EXPECT_TRUE(facts.assert_fact(at("r1", 1, 1)));
  EXPECT_FALSE(facts.assert_fact(at("r1", 1, 1)));
  EXPECT_FALSE(facts.assert_fact(at("r1", 1, 1)));
  EXPECT_EQ(facts.size(), 1u);
  EXPECT_EQ(facts.relation(key("at", 3))->size(), 1u);
  // 1 and 1.0 are different arguments: a fact base compares structurally.
  EXPECT_TRUE(facts.assert_fact(Term::compound("at", {sym("r1"), Term::real(1.0), num(1)})));
  EXPECT_EQ(facts.size(), 2u);
}

TEST(FactBaseTest, RetractOfAbsentReturnsFalse) {
  FactBase facts;
  EXPECT_FALSE(facts.retract_fact(at("r1", 1, 1)));  // predicate never seen
  facts.assert_fact(at("r1", 1, 1));
  EXPECT_FALSE(facts.retract_fact(at("r1", 1, 2)));                             // other arguments
  EXPECT_FALSE(facts.retract_fact(Term::compound("at", {sym("r1"), num(1)})));  // other arity
  EXPECT_FALSE(facts.retract_fact(sym("at")));                                  // arity 0
  EXPECT_FALSE(facts.retract_fact(num(3)));                                     // not an atom
  EXPECT_FALSE(facts.contains(num(3)));
  EXPECT_EQ(facts.size(), 1u);
  EXPECT_TRUE(facts.retract_fact(at("r1", 1, 1)));
  EXPECT_FALSE(facts.retract_fact(at("r1", 1, 1)));  // twice
  EXPECT_EQ(facts.size(), 0u);
}

TEST(FactBaseTest, ArityDistinguishesPredicates) {
  FactBase facts;
  facts.assert_fact(Term::compound("at", {sym("r1"), num(1)}));
  facts.assert_fact(at("r1", 1, 2));
  facts.assert_fact(sym("at"));
  EXPECT_EQ(facts.size(), 3u);
  ASSERT_NE(facts.relation(key("at", 2)), nullptr);
  ASSERT_NE(facts.relation(key("at", 3)), nullptr);
  ASSERT_NE(facts.relation(key("at", 0)), nullptr);
  EXPECT_EQ(facts.relation(key("at", 1)), nullptr);
  EXPECT_EQ(facts.relation(key("at", 2))->size(), 1u);
  EXPECT_EQ(facts.relation(key("at", 3))->arity(), 3u);
  EXPECT_EQ(facts.relation(key("at", 2))->key(), key("at", 2));
}

TEST(FactBaseTest, RelationsInCreationOrder) {
  FactBase facts;
  facts.assert_fact(Term::compound("zeta", {num(1)}));
  facts.assert_fact(Term::compound("alpha", {num(1)}));
  facts.assert_fact(Term::compound("mid", {num(1), num(2)}));
  facts.retract_fact(Term::compound("zeta", {num(1)}));
  ASSERT_EQ(facts.relations().size(), 3u);  // an emptied relation stays
  EXPECT_EQ(facts.relations()[0]->key(), key("zeta", 1));
  EXPECT_EQ(facts.relations()[0]->size(), 0u);
  EXPECT_EQ(facts.relations()[1]->key(), key("alpha", 1));
  EXPECT_EQ(facts.relations()[2]->key(), key("mid", 2));
}

TEST(FactBaseTest, RowsWithFirstArgument) {
  FactBase facts;
  facts.assert_fact(at("r1", 1, 2));
  facts.assert_fact(at("r2", 3, 4));
  facts.assert_fact(at("r1", 5, 6));
  facts.assert_fact(at("r3", 7, 8));
  facts.assert_fact(at("r1", 9, 9));
  const Relation& r = *facts.relation(key("at", 3));
  EXPECT_EQ(rows_as_text(r, r.rows_with_first(sym("r1"))),
            (std::vector<std::string>{"at(r1, 1, 2)", "at(r1, 5, 6)", "at(r1, 9, 9)"}));
  EXPECT_EQ(rows_as_text(r, r.rows_with_first(sym("r2"))), (std::vector<std::string>{"at(r2, 3, 4)"}));
  EXPECT_TRUE(r.rows_with_first(sym("r9")).empty());
  EXPECT_TRUE(r.rows_with_first(num(1)).empty());

  facts.retract_fact(at("r1", 5, 6));
  EXPECT_EQ(rows_as_text(r, r.rows_with_first(sym("r1"))),
            (std::vector<std::string>{"at(r1, 1, 2)", "at(r1, 9, 9)"}));
  facts.retract_fact(at("r2", 3, 4));
  EXPECT_TRUE(r.rows_with_first(sym("r2")).empty());
  facts.assert_fact(at("r2", 0, 0));
  EXPECT_EQ(rows_as_text(r, r.rows_with_first(sym("r2"))), (std::vector<std::string>{"at(r2, 0, 0)"}));
  EXPECT_EQ(rows_as_text(r, r.rows()),
            (std::vector<std::string>{"at(r1, 1, 2)", "at(r1, 9, 9)", "at(r2, 0, 0)", "at(r3, 7, 8)"}));
}

TEST(FactBaseTest, FindGivesTheRowOfAFact) {
  FactBase facts;
  facts.assert_fact(at("r1", 1, 2));
  const Relation& r = *facts.relation(key("at", 3));
  const std::vector<Term> present{sym("r1"), num(1), num(2)};
  const std::vector<Term> absent{sym("r1"), num(2), num(1)};
  const std::vector<Term> short_row{sym("r1"), num(1)};
  ASSERT_GE(r.find(present), 0);
  EXPECT_EQ(to_string(Term::compound(r.key().name, r.row(static_cast<std::uint32_t>(r.find(present))))),
            "at(r1, 1, 2)");
  EXPECT_EQ(r.find(absent), -1);
  EXPECT_EQ(r.find(short_row), -1);
  EXPECT_TRUE(r.contains(present));
  EXPECT_FALSE(r.contains(absent));
}

TEST(FactBaseTest, RowIdsAreStableAndReusedAfterRetract) {
  FactBase facts;
  facts.assert_fact(at("a", 0, 0));
  facts.assert_fact(at("b", 0, 0));
  facts.assert_fact(at("c", 0, 0));
  const Relation& r = *facts.relation(key("at", 3));
  auto id = [&](std::string_view robot) {
    const std::vector<Term> args{sym(robot), num(0), num(0)};
    return r.find(args);
  };
  const std::int64_t a = id("a"), b = id("b"), c = id("c");
  EXPECT_NE(a, b);
  EXPECT_NE(b, c);
  EXPECT_TRUE(facts.retract_fact(at("b", 0, 0)));
  EXPECT_EQ(id("a"), a);
  EXPECT_EQ(id("c"), c);
  EXPECT_TRUE(facts.assert_fact(at("d", 0, 0)));
  EXPECT_EQ(id("d"), b);  // the freed row
  EXPECT_EQ(id("a"), a);
  EXPECT_EQ(id("c"), c);
  EXPECT_EQ(id("b"), -1);
  // The reused row holds the new fact's arguments.
  EXPECT_EQ(r.row(static_cast<std::uint32_t>(b))[0], sym("d"));
  EXPECT_TRUE(facts.assert_fact(at("e", 0, 0)));
  EXPECT_EQ(id("e"), 3);  // no free row left: a new one
}

TEST(FactBaseTest, RetractAllOfOnePredicate) {
  FactBase facts;
  for (int i = 0; i < 10; ++i)
    facts.assert_fact(at("r", i, i));
  facts.assert_fact(Term::compound("at", {sym("r"), num(1)}));
  facts.assert_fact(Term::compound("shelf", {sym("s1")}));
  EXPECT_EQ(facts.retract_all(key("at", 3)), 10u);
  EXPECT_EQ(facts.size(), 2u);
  EXPECT_EQ(facts.relation(key("at", 3))->size(), 0u);
  EXPECT_TRUE(facts.relation(key("at", 3))->rows_with_first(sym("r")).empty());
  EXPECT_FALSE(facts.contains(at("r", 3, 3)));
  EXPECT_TRUE(facts.contains(Term::compound("at", {sym("r"), num(1)})));
  EXPECT_EQ(facts.retract_all(key("at", 3)), 0u);
  EXPECT_EQ(facts.retract_all(key("never", 2)), 0u);
  EXPECT_TRUE(facts.assert_fact(at("r", 3, 3)));  // the relation is usable again
  EXPECT_EQ(facts.size(), 3u);
}

TEST(FactBaseTest, ClearRemovesEverything) {
  FactBase facts;
  facts.assert_fact(at("r1", 1, 2));
  facts.assert_fact(sym("ready"));
  facts.assert_fact(Term::compound("shelf", {sym("s1"), num(1), num(2)}));
  facts.begin_cycle();
  facts.clear();
  EXPECT_EQ(facts.size(), 0u);
  EXPECT_TRUE(facts.facts().empty());
  EXPECT_FALSE(facts.contains(sym("ready")));
  for (const auto& r : facts.relations())
    EXPECT_EQ(r->size(), 0u);
  // Clearing is a change like any other: the journal records one retraction per fact.
  EXPECT_EQ(facts.journal().size(), 3u);
  for (const Change& c : facts.journal().changes())
    EXPECT_EQ(c.kind, ChangeKind::retracted);
  EXPECT_TRUE(facts.assert_fact(at("r1", 1, 2)));
  EXPECT_EQ(facts.size(), 1u);
}

TEST(FactBaseTest, FactsAreSortedWhateverTheInsertionOrder) {
  const std::vector<Term> input{at("r2", 1, 1),
                                sym("ready"),
                                Term::compound("shelf", {sym("s1")}),
                                at("r1", 10, 2),
                                at("r1", 9, 2),
                                Term::compound("at", {sym("r1"), Term::real(9.5), num(0)}),
                                sym("idle"),
                                Term::compound("battery", {num(80)}),
                                Term::compound("name", {Term::string("Robbie")})};
  FactBase forward, backward;
  for (const Term& t : input)
    forward.assert_fact(t);
  for (auto it = input.rbegin(); it != input.rend(); ++it)
    backward.assert_fact(*it);
  const std::vector<std::string> expected{
      "idle",              // arity 0: symbols first
      "ready",             //
      "battery(80)",       // then by arity, functor and arguments
      "name(\"Robbie\")",  //
      "shelf(s1)",         //
      "at(r1, 9, 2)",      //
      "at(r1, 9.5, 0)",    // numbers by value
      "at(r1, 10, 2)",     //
      "at(r2, 1, 1)",      //
  };
  EXPECT_EQ(as_text(forward.facts()), expected);
  EXPECT_EQ(forward.facts(), backward.facts());
  EXPECT_EQ(format_facts(forward),
            "idle.\nready.\nbattery(80).\nname(\"Robbie\").\nshelf(s1).\nat(r1, 9, 2).\nat(r1, 9.5, 0).\n"
            "at(r1, 10, 2).\nat(r2, 1, 1).\n");
}

TEST(FactBaseTest, ZeroArityFacts) {
  FactBase facts;
  EXPECT_TRUE(facts.assert_fact(sym("ready")));
  EXPECT_FALSE(facts.assert_fact(sym("ready")));
  EXPECT_TRUE(facts.assert_fact(Symbol::intern("idle"), {}));
  EXPECT_TRUE(facts.contains(sym("ready")));
  EXPECT_TRUE(facts.contains(Symbol::intern("idle"), {}));
  EXPECT_FALSE(facts.contains(sym("busy")));
  EXPECT_EQ(facts.size(), 2u);
  const Relation* r = facts.relation(key("ready", 0));
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->size(), 1u);
  EXPECT_EQ(r->arity(), 0u);
  EXPECT_TRUE(r->rows_with_first(sym("ready")).empty());
  EXPECT_TRUE(r->row(r->rows()[0]).empty());
  EXPECT_EQ(facts.facts(), (std::vector<Term>{sym("idle"), sym("ready")}));
  EXPECT_TRUE(facts.retract_fact(sym("ready")));
  EXPECT_FALSE(facts.retract_fact(sym("ready")));
  EXPECT_FALSE(facts.contains(sym("ready")));
  EXPECT_TRUE(facts.assert_fact(sym("ready")));
  EXPECT_EQ(facts.size(), 2u);
}

TEST(FactBaseTest, MoveKeepsTheFacts) {
  FactBase a;
  a.assert_fact(at("r1", 1, 2));
  FactBase b = std::move(a);
  EXPECT_TRUE(b.contains(at("r1", 1, 2)));
  EXPECT_EQ(b.size(), 1u);
  EXPECT_EQ(b.journal().size(), 1u);
}

// Thousands of random asserts and retracts checked against a std::set, including the per-first-argument
// index, the row ids and the sorted listing.
TEST(FactBaseTest, ManyFactsStayConsistentWithAModel) {
  using Fact = std::tuple<int, int, int>;  // (predicate 0..1, first argument, second argument)
  std::mt19937 random(20240611);
  std::uniform_int_distribution<int> predicate(0, 1), first(0, 49), second(0, 199), action(0, 9);
  const Symbol names[2] = {Symbol::intern("edge"), Symbol::intern("cost")};
  auto make = [&](const Fact& f) {
    return Term::compound(names[std::get<0>(f)], std::vector<Term>{num(std::get<1>(f)), num(std::get<2>(f))});
  };

  FactBase facts;
  std::set<Fact> model;
  std::vector<Fact> present;  // to retract facts that exist, not only random ones
  auto check = [&] {
    ASSERT_EQ(facts.size(), model.size());
    for (int p = 0; p < 2; ++p) {
      const Relation* r = facts.relation(PredicateKey{names[p], 2});
      if (r == nullptr) continue;
      for (int a = 0; a < 50; ++a) {
        std::vector<int> expected, actual;
        for (auto it = model.lower_bound({p, a, 0});
             it != model.end() && std::get<0>(*it) == p && std::get<1>(*it) == a; ++it)
          expected.push_back(std::get<2>(*it));
        for (std::uint32_t id : r->rows_with_first(num(a))) {
          ASSERT_EQ(r->row(id)[0], num(a));
          actual.push_back(static_cast<int>(r->row(id)[1].as_integer()));
        }
        std::sort(actual.begin(), actual.end());
        ASSERT_EQ(actual, expected) << "first argument " << a;
      }
    }
    std::vector<Term> expected;
    for (const Fact& f : model)
      expected.push_back(make(f));
    std::sort(expected.begin(), expected.end(),
              [](const Term& x, const Term& y) { return compare(x, y) < 0; });
    ASSERT_EQ(facts.facts(), expected);
  };

  for (int step = 0; step < 10000; ++step) {
    const int what = action(random);
    if (what < 6) {
      const Fact f{predicate(random), first(random), second(random)};
      const bool fresh = model.insert(f).second;
      ASSERT_EQ(facts.assert_fact(make(f)), fresh) << "step " << step;
      if (fresh) present.push_back(f);
    } else if (what < 9 && !present.empty()) {
      std::uniform_int_distribution<std::size_t> pick(0, present.size() - 1);
      const std::size_t i = pick(random);
      const Fact f = present[i];
      present[i] = present.back();
      present.pop_back();
      ASSERT_EQ(model.erase(f), 1u);
      ASSERT_TRUE(facts.retract_fact(make(f))) << "step " << step;
    } else {
      const Fact f{predicate(random), first(random), second(random)};
      const bool was = model.erase(f) == 1;
      if (was) present.erase(std::find(present.begin(), present.end(), f));
      ASSERT_EQ(facts.retract_fact(make(f)), was) << "step " << step;
    }
    const Fact probe{predicate(random), first(random), second(random)};
    ASSERT_EQ(facts.contains(make(probe)), model.count(probe) == 1) << "step " << step;
    if (step % 1000 == 999) check();
  }
  check();
  for (int p = 0; p < 2; ++p) {
    for (int a = 0; a < 50; ++a) {
      for (int b = 0; b < 200; ++b)
        ASSERT_EQ(facts.contains(make(Fact{p, a, b})), model.count(Fact{p, a, b}) == 1);
    }
  }
}

// Asserting and retracting the same few facts over and over fills the hash table with tombstones;
// lookups must still terminate and agree.
TEST(FactBaseTest, ChurnOnFewFacts) {
  FactBase facts;
  for (int round = 0; round < 20000; ++round) {
    const int i = round % 7;
    ASSERT_TRUE(facts.assert_fact(at("r", i, round)));
    ASSERT_TRUE(facts.contains(at("r", i, round)));
    if (round >= 3) {
      ASSERT_TRUE(facts.retract_fact(at("r", (round - 3) % 7, round - 3)));
    }
  }
  EXPECT_EQ(facts.size(), 3u);
  EXPECT_TRUE(facts.contains(at("r", 19999 % 7, 19999)));
  EXPECT_FALSE(facts.contains(at("r", 19996 % 7, 19996)));
  EXPECT_LE(facts.relation(key("at", 3))->rows().size(), 3u);
}

// First arguments that never come back (timestamps, message ids) must not make the first-argument
// index grow without bound or go stale: a sliding window of facts over 30,000 distinct first arguments.
TEST(FactBaseTest, DriftingFirstArguments) {
  FactBase facts;
  constexpr int kWindow = 10;
  for (int t = 0; t < 30000; ++t) {
    ASSERT_TRUE(facts.assert_fact(Term::compound("seen", {num(t), sym("obstacle")})));
    ASSERT_TRUE(facts.assert_fact(Term::compound("seen", {num(t), sym("wall")})));
    if (t >= kWindow) {
      ASSERT_TRUE(facts.retract_fact(Term::compound("seen", {num(t - kWindow), sym("obstacle")})));
      ASSERT_TRUE(facts.retract_fact(Term::compound("seen", {num(t - kWindow), sym("wall")})));
    }
    if (t % 997 == 0 || t == 29999) {
      const Relation& r = *facts.relation(key("seen", 2));
      ASSERT_EQ(r.size(), static_cast<std::size_t>(2 * std::min(t + 1, kWindow)));
      for (int u = std::max(0, t - 2 * kWindow); u <= t; ++u) {
        const auto rows = r.rows_with_first(num(u));
        ASSERT_EQ(rows.size(), u > t - kWindow ? 2u : 0u) << "t=" << t << " u=" << u;
        for (std::uint32_t id : rows)
          ASSERT_EQ(r.row(id)[0], num(u));
      }
    }
  }
  EXPECT_EQ(facts.size(), 2u * kWindow);
  // However often the index was rebuilt on the way, the window's first arguments are found.
  const Relation& r = *facts.relation(key("seen", 2));
  EXPECT_EQ(rows_as_text(r, r.rows_with_first(num(29995))),
            (std::vector<std::string>{"seen(29995, obstacle)", "seen(29995, wall)"}));
  EXPECT_TRUE(r.rows_with_first(num(0)).empty());
}

// The first-argument index through replaces that move rows between first arguments, while the number
// of distinct first arguments swells to hundreds and drains to a few, over and over: every first
// argument finds exactly its rows, and the index's table follows the present first arguments (grown at
// one slot in two, shrunk at one in eight), so it never keeps room for those that went.
TEST(ReplaceFactTest, TheFirstArgumentIndexFollowsTheFirstArgumentsPresent) {
  FactBase facts;
  const Symbol seen = Symbol::intern("seen");
  std::mt19937 random(11);
  std::vector<std::pair<int, int>> model;  // (first, second) of every present fact; seconds distinct
  auto check = [&](int round) {
    const Relation& r = *facts.relation(key("seen", 2));
    ASSERT_EQ(r.size(), model.size());
    std::set<int> firsts;
    for (const auto& [f, g] : model)
      firsts.insert(f);
    for (int f : firsts) {
      std::vector<int> expected, actual;
      for (const auto& [f2, g] : model)
        if (f2 == f) expected.push_back(g);
      for (std::uint32_t id : r.rows_with_first(num(f))) {
        ASSERT_EQ(r.row(id)[0], num(f));
        actual.push_back(static_cast<int>(r.row(id)[1].as_integer()));
      }
      std::sort(expected.begin(), expected.end());
      std::sort(actual.begin(), actual.end());
      ASSERT_EQ(actual, expected) << "round " << round << ", first argument " << f;
    }
    EXPECT_TRUE(r.rows_with_first(num(-1)).empty());
    const std::size_t slots = r.first_argument_slots();
    EXPECT_GE(slots, 2 * firsts.size()) << "round " << round;
    EXPECT_LE(slots, std::max<std::size_t>(4, 8 * firsts.size())) << "round " << round;
  };
  int next_second = 0;
  for (int round = 0; round < 12; ++round) {
    const int spread = round % 2 == 0 ? 400 : 3;  // swell to many first arguments, then drain to few
    std::uniform_int_distribution<int> first(0, spread - 1);
    for (int step = 0; step < 3000; ++step) {
      if (model.size() < 60 || step % 7 == 0) {
        const int f = first(random), g = next_second++;
        ASSERT_TRUE(facts.assert_fact(seen, std::vector<Term>{num(f), num(g)}));
        model.emplace_back(f, g);
        continue;
      }
      std::uniform_int_distribution<std::size_t> pick(0, model.size() - 1);
      const std::size_t i = pick(random);
      if (step % 5 == 0) {
        ASSERT_TRUE(facts.retract_fact(seen, std::vector<Term>{num(model[i].first), num(model[i].second)}));
        model[i] = model.back();
        model.pop_back();
        continue;
      }
      const int f = first(random);  // the same first argument: a replace by itself, which changes nothing
      ASSERT_EQ(facts.replace_fact(seen, std::vector<Term>{num(model[i].first), num(model[i].second)},
                                   std::vector<Term>{num(f), num(model[i].second)}),
                f != model[i].first);
      model[i].first = f;
    }
    check(round);
  }
}

// Journal ----------------------------------------------------------------------------------------

std::string describe(const Journal& journal, const Change& c) {
  std::string out = c.kind == ChangeKind::asserted ? "+" : "-";
  out += to_string(Term::compound(c.predicate.name, journal.arguments(c)));
  return out;
}

std::vector<std::string> describe(const Journal& journal) {
  std::vector<std::string> out;
  for (const Change& c : journal.changes())
    out.push_back(describe(journal, c));
  return out;
}

std::vector<std::string> changed(const Journal& journal) {
  std::vector<std::string> out;
  for (const PredicateKey& k : journal.changed_predicates())
    out.push_back(to_string(k));
  return out;
}

TEST(JournalTest, RecordsChangesInOrder) {
  FactBase facts;
  facts.assert_fact(at("r1", 1, 2));
  facts.assert_fact(sym("ready"));
  facts.assert_fact(Term::compound("shelf", {sym("s1"), Term::string("top")}));
  facts.retract_fact(at("r1", 1, 2));
  facts.assert_fact(at("r1", 2, 2));
  const Journal& j = facts.journal();
  EXPECT_EQ(j.size(), 5u);
  EXPECT_FALSE(j.empty());
  EXPECT_EQ(describe(j), (std::vector<std::string>{"+at(r1, 1, 2)", "+ready", "+shelf(s1, \"top\")",
                                                   "-at(r1, 1, 2)", "+at(r1, 2, 2)"}));
  EXPECT_EQ(j.changes()[0].kind, ChangeKind::asserted);
  EXPECT_EQ(j.changes()[0].predicate, key("at", 3));
  EXPECT_EQ(j.changes()[1].predicate, key("ready", 0));
  EXPECT_TRUE(j.arguments(j.changes()[1]).empty());
  EXPECT_EQ(j.changes()[3].kind, ChangeKind::retracted);
  ASSERT_EQ(j.arguments(j.changes()[3]).size(), 3u);
  EXPECT_EQ(j.arguments(j.changes()[3])[2], num(2));
}

TEST(JournalTest, ChangedPredicatesAreDistinctInFirstChangeOrder) {
  FactBase facts;
  facts.assert_fact(Term::compound("shelf", {sym("s1")}));
  facts.assert_fact(at("r1", 1, 2));
  facts.assert_fact(Term::compound("shelf", {sym("s2")}));
  facts.assert_fact(Term::compound("at", {sym("r1"), num(1)}));  // at/2 is another predicate
  facts.retract_fact(at("r1", 1, 2));
  facts.assert_fact(sym("ready"));
  facts.retract_fact(Term::compound("shelf", {sym("s1")}));
  EXPECT_EQ(changed(facts.journal()), (std::vector<std::string>{"shelf/1", "at/3", "at/2", "ready/0"}));
}

TEST(JournalTest, BeginCycleClearsAndEpochGrows) {
  FactBase facts;
  const std::uint64_t first = facts.journal().epoch();
  facts.assert_fact(at("r1", 1, 2));
  facts.assert_fact(Term::compound("shelf", {sym("s1")}));
  EXPECT_EQ(facts.relation(key("at", 3))->changed_epoch(), first);
  facts.begin_cycle();
  EXPECT_EQ(facts.journal().epoch(), first + 1);
  EXPECT_TRUE(facts.journal().empty());
  EXPECT_EQ(facts.journal().size(), 0u);
  EXPECT_TRUE(facts.journal().changed_predicates().empty());
  EXPECT_EQ(facts.size(), 2u);  // the facts stay

  // A predicate changed in an earlier cycle is listed again at its first change of this one.
  facts.assert_fact(Term::compound("shelf", {sym("s2")}));
  facts.retract_fact(at("r1", 1, 2));
  EXPECT_EQ(describe(facts.journal()), (std::vector<std::string>{"+shelf(s2)", "-at(r1, 1, 2)"}));
  EXPECT_EQ(changed(facts.journal()), (std::vector<std::string>{"shelf/1", "at/3"}));
  EXPECT_EQ(facts.relation(key("at", 3))->changed_epoch(), first + 1);

  facts.begin_cycle();
  facts.begin_cycle();
  EXPECT_EQ(facts.journal().epoch(), first + 3);
  EXPECT_EQ(facts.relation(key("at", 3))->changed_epoch(), first + 1);  // untouched since
}

TEST(JournalTest, NoChangeRecordsNothing) {
  FactBase facts;
  facts.assert_fact(at("r1", 1, 2));
  facts.begin_cycle();
  EXPECT_FALSE(facts.assert_fact(at("r1", 1, 2)));   // already present
  EXPECT_FALSE(facts.retract_fact(at("r9", 1, 2)));  // absent
  EXPECT_FALSE(facts.retract_fact(sym("nothing")));  // predicate never seen
  EXPECT_EQ(facts.retract_all(key("at", 2)), 0u);    // nothing to retract
  EXPECT_TRUE(facts.journal().empty());
  EXPECT_TRUE(facts.journal().changed_predicates().empty());
}

TEST(JournalTest, AssertThenRetractInOneCycleRecordsBoth) {
  FactBase facts;
  facts.assert_fact(at("r1", 1, 2));
  facts.retract_fact(at("r1", 1, 2));
  EXPECT_EQ(describe(facts.journal()), (std::vector<std::string>{"+at(r1, 1, 2)", "-at(r1, 1, 2)"}));
  EXPECT_EQ(changed(facts.journal()), (std::vector<std::string>{"at/3"}));
}

TEST(ReplaceFactTest, ChangesAFactInPlace) {
  FactBase facts;
  const Symbol my_pos = Symbol::intern("my_pos");
  const std::vector<Term> old_pos{sym("r1"), num(3), num(4)}, new_pos{sym("r1"), num(3), num(5)};
  facts.assert_fact(my_pos, old_pos);
  facts.assert_fact(Term::compound("my_pos", {sym("r2"), num(0), num(0)}));
  const Relation& r = *facts.relation(key("my_pos", 3));
  const std::int64_t row = r.find(old_pos);
  facts.begin_cycle();
  EXPECT_TRUE(facts.replace_fact(my_pos, old_pos, new_pos));
  EXPECT_FALSE(facts.contains(my_pos, old_pos));
  EXPECT_TRUE(facts.contains(my_pos, new_pos));
  EXPECT_EQ(r.find(new_pos), row);  // in place
  EXPECT_EQ(facts.size(), 2u);
  EXPECT_EQ(rows_as_text(r, r.rows_with_first(sym("r1"))), (std::vector<std::string>{"my_pos(r1, 3, 5)"}));
  EXPECT_EQ(describe(facts.journal()), (std::vector<std::string>{"-my_pos(r1, 3, 4)", "+my_pos(r1, 3, 5)"}));
  EXPECT_EQ(changed(facts.journal()), (std::vector<std::string>{"my_pos/3"}));
}

TEST(ReplaceFactTest, ANewFirstArgumentMovesTheRowInTheIndex) {
  FactBase facts;
  const Symbol holds = Symbol::intern("holds");
  const std::vector<Term> before{sym("r1"), sym("box1")}, after{sym("r2"), sym("box1")};
  facts.assert_fact(holds, before);
  facts.assert_fact(Term::compound("holds", {sym("r1"), sym("box2")}));
  EXPECT_TRUE(facts.replace_fact(holds, before, after));
  const Relation& r = *facts.relation(key("holds", 2));
  EXPECT_EQ(rows_as_text(r, r.rows_with_first(sym("r1"))), (std::vector<std::string>{"holds(r1, box2)"}));
  EXPECT_EQ(rows_as_text(r, r.rows_with_first(sym("r2"))), (std::vector<std::string>{"holds(r2, box1)"}));
}

TEST(ReplaceFactTest, AnAbsentOldFactMakesItAnAssert) {
  FactBase facts;
  const Symbol my_pos = Symbol::intern("my_pos");
  const std::vector<Term> old_pos{sym("r1"), num(3), num(4)}, new_pos{sym("r1"), num(3), num(5)};
  EXPECT_TRUE(facts.replace_fact(my_pos, old_pos, new_pos));
  EXPECT_TRUE(facts.contains(my_pos, new_pos));
  EXPECT_EQ(facts.size(), 1u);
  EXPECT_EQ(describe(facts.journal()), (std::vector<std::string>{"+my_pos(r1, 3, 5)"}));
}

TEST(ReplaceFactTest, ANewFactAlreadyPresentReturnsFalseAndDropsTheOld) {
  FactBase facts;
  const Symbol p = Symbol::intern("level");
  const std::vector<Term> a{num(1)}, b{num(2)};
  facts.assert_fact(p, a);
  facts.assert_fact(p, b);
  facts.begin_cycle();
  EXPECT_FALSE(facts.replace_fact(p, a, b));
  EXPECT_FALSE(facts.contains(p, a));
  EXPECT_TRUE(facts.contains(p, b));
  EXPECT_EQ(facts.size(), 1u);
  EXPECT_EQ(describe(facts.journal()), (std::vector<std::string>{"-level(1)"}));
}

// Perception writes the same value cycle after cycle: replacing a fact by itself must keep it.
TEST(ReplaceFactTest, ReplacingAFactByItselfChangesNothing) {
  FactBase facts;
  const Symbol my_pos = Symbol::intern("my_pos");
  const std::vector<Term> pos{sym("r1"), num(3), num(4)};
  facts.assert_fact(my_pos, pos);
  facts.begin_cycle();
  EXPECT_FALSE(facts.replace_fact(my_pos, pos, pos));
  EXPECT_TRUE(facts.contains(my_pos, pos));
  EXPECT_EQ(facts.size(), 1u);
  EXPECT_TRUE(facts.journal().empty());
}

TEST(ReplaceFactTest, ManyReplacementsStayConsistent) {
  FactBase facts;
  const Symbol reading = Symbol::intern("reading");
  std::mt19937 random(7);
  std::uniform_int_distribution<int> sensor(0, 7), value(0, 3);
  std::vector<int> model(8, -1);
  for (int step = 0; step < 20000; ++step) {
    const int s = sensor(random), v = value(random);
    const std::vector<Term> old_args{num(s), num(model[s])}, new_args{num(s), num(v)};
    facts.replace_fact(reading, old_args, new_args);
    model[s] = v;
    ASSERT_TRUE(facts.contains(reading, new_args)) << "step " << step;
  }
  const Relation& r = *facts.relation(key("reading", 2));
  std::size_t present = 0;
  for (int s = 0; s < 8; ++s) {
    if (model[s] < 0) continue;
    ++present;
    const auto rows = r.rows_with_first(num(s));
    ASSERT_EQ(rows.size(), 1u) << "sensor " << s;
    EXPECT_EQ(r.row(rows[0])[1], num(model[s]));
  }
  EXPECT_EQ(facts.size(), present);
}

// Every field of a journal change, for a replace and for a plain assert and retract (the journal writes
// a change member by member, kb/fact_base.cpp).
TEST(JournalTest, AReplaceRecordsBothHalvesMarkedReplaced) {
  FactBase facts;
  const Symbol reading = Symbol::intern("reading");
  facts.assert_fact(sym("ready"));
  const std::vector<Term> old_args{num(4), num(10), num(0)}, new_args{num(4), num(11), num(1)};
  facts.assert_fact(reading, old_args);
  facts.begin_cycle();
  ASSERT_TRUE(facts.replace_fact(reading, old_args, new_args));
  facts.retract_fact(sym("ready"));
  const Journal& j = facts.journal();
  ASSERT_EQ(j.size(), 3u);
  const Change& retracted = j.changes()[0];
  const Change& asserted = j.changes()[1];
  const Change& plain = j.changes()[2];
  EXPECT_EQ(retracted.kind, ChangeKind::retracted);
  EXPECT_EQ(asserted.kind, ChangeKind::asserted);
  EXPECT_TRUE(retracted.replaced);
  EXPECT_TRUE(asserted.replaced);
  EXPECT_FALSE(plain.replaced);
  EXPECT_EQ(plain.kind, ChangeKind::retracted);
  EXPECT_EQ(retracted.predicate, key("reading", 3));
  EXPECT_EQ(asserted.predicate, key("reading", 3));
  EXPECT_EQ(plain.predicate, key("ready", 0));
  // The relation index is the relation's place in relations(): ready/0 came first.
  EXPECT_EQ(retracted.relation, 1u);
  EXPECT_EQ(asserted.relation, 1u);
  EXPECT_EQ(plain.relation, 0u);
  EXPECT_EQ(facts.relations()[asserted.relation]->key(), key("reading", 3));
  EXPECT_EQ(std::vector<Term>(j.arguments(retracted).begin(), j.arguments(retracted).end()), old_args);
  EXPECT_EQ(std::vector<Term>(j.arguments(asserted).begin(), j.arguments(asserted).end()), new_args);
  EXPECT_TRUE(j.arguments(plain).empty());
  EXPECT_EQ(describe(j), (std::vector<std::string>{"-reading(4, 10, 0)", "+reading(4, 11, 1)", "-ready"}));
  EXPECT_EQ(changed(j), (std::vector<std::string>{"reading/3", "ready/0"}));
}

// find() reads a fact's home lane first and falls back to the whole bucket (kb/fact_base.h), with a
// copy of the probe per arity for one to three arguments. Thousands of facts per relation make many
// facts find their home lane taken; replacing values moves them between buckets. Every present fact
// must give exactly its row, every absent one -1, at every arity, unrolled or not.
TEST(FactBaseTest, FindGivesTheRowOfEveryFactAtEveryArity) {
  std::mt19937 random(16);
  for (std::uint32_t arity = 1; arity <= 5; ++arity) {
    FactBase facts;
    const Symbol p = Symbol::intern("f" + std::to_string(arity));
    auto args_of = [&](int id, int value) {
      std::vector<Term> args{num(id)};
      for (std::uint32_t i = 1; i < arity; ++i)
        args.push_back(i == 1 ? num(value) : sym("k" + std::to_string(i)));
      if (arity == 1) args[0] = num(id * 1000 + value);  // one argument carries both
      return args;
    };
    constexpr int kFacts = 3000;
    std::vector<int> value(kFacts, 0);
    for (int id = 0; id < kFacts; ++id)
      ASSERT_TRUE(facts.assert_fact(p, args_of(id, 0)));
    std::uniform_int_distribution<int> pick(0, kFacts - 1), next(1, 999);
    for (int step = 0; step < 20000; ++step) {
      const int id = pick(random), v = next(random);
      if (v == value[id]) continue;
      ASSERT_TRUE(facts.replace_fact(p, args_of(id, value[id]), args_of(id, v))) << "arity " << arity;
      value[id] = v;
    }
    const Relation& r = *facts.relation(PredicateKey{p, arity});
    ASSERT_EQ(r.size(), static_cast<std::size_t>(kFacts));
    for (int id = 0; id < kFacts; ++id) {
      const std::vector<Term> args = args_of(id, value[id]);
      const std::int64_t row = r.find(args);
      ASSERT_GE(row, 0) << "arity " << arity << " fact " << id;
      const auto stored = r.row(static_cast<std::uint32_t>(row));
      ASSERT_TRUE(std::equal(stored.begin(), stored.end(), args.begin(), args.end()))
          << "arity " << arity << " fact " << id;
      ASSERT_EQ(r.find(args_of(id, value[id] == 999 ? 1 : value[id] + 1)), -1) << "arity " << arity;
      if (arity > 1) {
        // The first-argument index follows the replaced rows.
        const auto rows = r.rows_with_first(num(id));
        ASSERT_EQ(rows.size(), 1u);
        ASSERT_EQ(std::int64_t{rows[0]}, row);
      }
    }
    // A probe of the wrong arity finds nothing.
    std::vector<Term> longer = args_of(0, value[0]);
    longer.push_back(num(0));
    EXPECT_EQ(r.find(longer), -1);
  }
}

TEST(JournalTest, RetractAllRecordsEachFact) {
  FactBase facts;
  facts.assert_fact(at("r1", 1, 2));
  facts.assert_fact(at("r2", 3, 4));
  facts.begin_cycle();
  EXPECT_EQ(facts.retract_all(key("at", 3)), 2u);
  std::vector<std::string> d = describe(facts.journal());
  std::sort(d.begin(), d.end());
  EXPECT_EQ(d, (std::vector<std::string>{"-at(r1, 1, 2)", "-at(r2, 3, 4)"}));
  EXPECT_EQ(changed(facts.journal()), (std::vector<std::string>{"at/3"}));
}

}  // namespace
}  // namespace interrap::kb

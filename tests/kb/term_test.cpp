#include "kb/term.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

namespace interrap::kb {
namespace {

Term sym(std::string_view name) {
  return Term::symbol(name);
}
Term num(std::int64_t value) {
  return Term::integer(value);
}

TEST(SymbolTest, EqualNamesGiveEqualSymbols) {
  const Symbol a = Symbol::intern("landmark");
  const Symbol b = Symbol::intern(std::string("land") + "mark");
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.id(), b.id());
  EXPECT_EQ(a.name(), "landmark");
  EXPECT_NE(Symbol::intern("landmark"), Symbol::intern("Landmark"));
  EXPECT_EQ(Symbol::from_id(a.id()), a);
}

TEST(SymbolTest, DefaultSymbolNamesNothing) {
  constexpr Symbol none;
  static_assert(!none.valid());
  EXPECT_EQ(none.id(), 0u);
  EXPECT_EQ(none.name(), "");
  // The empty name is a real symbol ('' in source), distinct from the default one.
  const Symbol empty = Symbol::intern("");
  EXPECT_TRUE(empty.valid());
  EXPECT_NE(empty, none);
  EXPECT_EQ(empty.name(), "");
  EXPECT_EQ(Symbol::intern(""), empty);
}

TEST(SymbolTest, InterningFromSeveralThreadsAgrees) {
  constexpr int kThreads = 4;
  constexpr int kNames = 2000;
  struct Seen {
    std::vector<std::uint32_t> symbols = std::vector<std::uint32_t>(kNames);
    std::vector<std::uint64_t> compounds = std::vector<std::uint64_t>(kNames);
  };
  std::vector<Seen> seen(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([t, &seen] {
      for (int i = 0; i < kNames; ++i) {
        // Half the threads walk the names backwards, so first uses race from both ends.
        const int k = t % 2 == 0 ? i : kNames - 1 - i;
        seen[t].symbols[k] = Symbol::intern("thread_name_" + std::to_string(k)).id();
        seen[t].compounds[k] = Term::compound("thread_pair", {Term::integer(k), Term::symbol("x")}).bits();
      }
    });
  }
  for (auto& th : threads)
    th.join();
  for (int k = 0; k < kNames; ++k) {
    EXPECT_EQ(Symbol::from_id(seen[0].symbols[k]).name(), "thread_name_" + std::to_string(k));
    EXPECT_EQ(Term::compound("thread_pair", {Term::integer(k), Term::symbol("x")}).bits(),
              seen[0].compounds[k]);
    for (int t = 1; t < kThreads; ++t) {
      EXPECT_EQ(seen[t].symbols[k], seen[0].symbols[k]);
      EXPECT_EQ(seen[t].compounds[k], seen[0].compounds[k]);
    }
  }
}

TEST(TermTest, DefaultTermIsNone) {
  constexpr Term t;
  static_assert(t.is_none());
  EXPECT_EQ(t.kind(), Term::Kind::none);
  EXPECT_FALSE(t.is_ground());
  EXPECT_FALSE(t.is_callable());
  EXPECT_TRUE(t.arguments().empty());
  EXPECT_FALSE(t.functor().valid());
}

TEST(TermTest, KindsAndPredicates) {
  const Term s = sym("robot");
  EXPECT_EQ(s.kind(), Term::Kind::symbol);
  EXPECT_TRUE(s.is_symbol());
  EXPECT_TRUE(s.is_callable());
  EXPECT_FALSE(s.is_number());
  EXPECT_EQ(s.as_symbol().name(), "robot");

  const Term i = num(-7);
  EXPECT_EQ(i.kind(), Term::Kind::integer);
  EXPECT_TRUE(i.is_integer());
  EXPECT_TRUE(i.is_number());
  EXPECT_FALSE(i.is_callable());
  EXPECT_EQ(i.as_integer(), -7);
  EXPECT_EQ(i.as_number(), -7.0);

  const Term r = Term::real(2.5);
  EXPECT_EQ(r.kind(), Term::Kind::real);
  EXPECT_TRUE(r.is_real());
  EXPECT_TRUE(r.is_number());
  EXPECT_EQ(r.as_real(), 2.5);
  EXPECT_EQ(r.as_number(), 2.5);

  const Term str = Term::string("hello world");
  EXPECT_EQ(str.kind(), Term::Kind::string);
  EXPECT_TRUE(str.is_string());
  EXPECT_FALSE(str.is_callable());
  EXPECT_EQ(str.as_string(), "hello world");

  const Term v = Term::variable(3);
  EXPECT_EQ(v.kind(), Term::Kind::variable);
  EXPECT_TRUE(v.is_variable());
  EXPECT_EQ(v.variable_slot(), 3u);

  const Term c = Term::compound("at", {sym("r1"), num(3), num(4)});
  EXPECT_EQ(c.kind(), Term::Kind::compound);
  EXPECT_TRUE(c.is_compound());
  EXPECT_TRUE(c.is_callable());
}

TEST(TermTest, KindNames) {
  EXPECT_EQ(to_string(Term::Kind::none), "nothing");
  EXPECT_EQ(to_string(Term::Kind::symbol), "symbol");
  EXPECT_EQ(to_string(Term::Kind::integer), "integer");
  EXPECT_EQ(to_string(Term::Kind::real), "real");
  EXPECT_EQ(to_string(Term::Kind::string), "string");
  EXPECT_EQ(to_string(Term::Kind::variable), "variable");
  EXPECT_EQ(to_string(Term::Kind::compound), "compound term");
}

TEST(TermTest, SameTextOfDifferentKindsDiffers) {
  EXPECT_NE(sym("a"), Term::string("a"));
  EXPECT_NE(num(2), Term::real(2.0));
  EXPECT_NE(num(1), Term::variable(1));
  EXPECT_EQ(Term::string("a"), Term::string("a"));
  EXPECT_NE(Term::string("a"), Term::string("b"));
}

TEST(TermTest, IntegerExtremesSurvive) {
  constexpr auto lo = std::numeric_limits<std::int64_t>::min();
  constexpr auto hi = std::numeric_limits<std::int64_t>::max();
  static_assert(Term::integer(lo).as_integer() == lo);
  static_assert(Term::integer(hi).as_integer() == hi);
  EXPECT_NE(num(lo), num(hi));
}

TEST(TermTest, NegativeZeroIsZero) {
  EXPECT_EQ(Term::real(-0.0), Term::real(0.0));
  EXPECT_EQ(Term::real(-0.0).bits(), Term::real(0.0).bits());
  EXPECT_FALSE(std::signbit(Term::real(-0.0).as_real()));
  EXPECT_EQ(TermHash{}(Term::real(-0.0)), TermHash{}(Term::real(0.0)));
  EXPECT_NE(Term::real(-1.0), Term::real(1.0));
}

TEST(TermTest, CompoundWithoutArgumentsIsTheSymbol) {
  const Term t = Term::compound("ready", {});
  EXPECT_TRUE(t.is_symbol());
  EXPECT_EQ(t, sym("ready"));
  EXPECT_EQ(Term::compound(Symbol::intern("ready"), std::span<const Term>()), sym("ready"));
}

TEST(TermTest, CompoundsAreHashConsed) {
  const Term a = Term::compound("at", {sym("r1"), num(3), Term::real(4.5)});
  std::vector<Term> args{sym("r1"), num(3), Term::real(4.5)};
  const Term b = Term::compound(Symbol::intern("at"), args);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.bits(), b.bits());
  EXPECT_EQ(TermHash{}(a), TermHash{}(b));
  EXPECT_EQ(std::hash<Term>{}(a), std::hash<Term>{}(b));

  EXPECT_NE(a, Term::compound("at", {sym("r1"), num(3), Term::real(4.0)}));
  EXPECT_NE(a, Term::compound("on", {sym("r1"), num(3), Term::real(4.5)}));
  EXPECT_NE(a, Term::compound("at", {sym("r1"), num(3)}));

  const Term nested1 =
      Term::compound("msg", {Term::compound("activate", {Term::compound("goto", {sym("l1")})})});
  const Term nested2 =
      Term::compound("msg", {Term::compound("activate", {Term::compound("goto", {sym("l1")})})});
  EXPECT_EQ(nested1.bits(), nested2.bits());
  // Compounds with variables are hash-consed too.
  EXPECT_EQ(Term::compound("f", {Term::variable(0), sym("a")}),
            Term::compound("f", {Term::variable(0), sym("a")}));
  EXPECT_NE(Term::compound("f", {Term::variable(0)}), Term::compound("f", {Term::variable(1)}));
}

TEST(TermTest, ArgumentsAndArity) {
  const Term inner = Term::compound("goto_landmark", {sym("l1"), sym("l2")});
  const Term t = Term::compound("activate", {inner, Term::string("now"), num(7)});
  EXPECT_EQ(t.functor(), Symbol::intern("activate"));
  EXPECT_EQ(t.arity(), 3u);
  ASSERT_EQ(t.arguments().size(), 3u);
  EXPECT_EQ(t.arguments()[0], inner);
  EXPECT_EQ(t.arguments()[1], Term::string("now"));
  EXPECT_EQ(t.arguments()[2], num(7));
  EXPECT_EQ(t.arguments()[0].arity(), 2u);
  EXPECT_EQ(t.arguments()[0].arguments()[1], sym("l2"));

  EXPECT_EQ(sym("x").functor(), Symbol::intern("x"));
  EXPECT_EQ(sym("x").arity(), 0u);
  EXPECT_TRUE(num(1).arguments().empty());
  EXPECT_FALSE(num(1).functor().valid());
  EXPECT_FALSE(Term::string("s").functor().valid());
}

TEST(TermTest, LargeArityCompound) {
  std::vector<Term> args;
  for (int i = 0; i < 40; ++i)
    args.push_back(num(i));
  const Term t = Term::compound(Symbol::intern("wide"), args);
  ASSERT_EQ(t.arity(), 40u);
  for (int i = 0; i < 40; ++i)
    EXPECT_EQ(t.arguments()[i], num(i));
  EXPECT_EQ(t, Term::compound(Symbol::intern("wide"), args));
}

TEST(TermTest, IsGround) {
  EXPECT_TRUE(sym("a").is_ground());
  EXPECT_TRUE(num(1).is_ground());
  EXPECT_TRUE(Term::real(1.5).is_ground());
  EXPECT_TRUE(Term::string("s").is_ground());
  EXPECT_FALSE(Term::variable(0).is_ground());
  EXPECT_FALSE(Term().is_ground());
  EXPECT_TRUE(Term::compound("f", {sym("a"), Term::compound("g", {num(1)})}).is_ground());
  EXPECT_FALSE(Term::compound("f", {sym("a"), Term::variable(2)}).is_ground());
  EXPECT_FALSE(
      Term::compound("f", {Term::compound("g", {Term::compound("h", {Term::variable(0)})})}).is_ground());
}

TEST(TermTest, HashTermsFollowsEquality) {
  const std::vector<Term> a{sym("r1"), num(3), Term::compound("p", {num(1)})};
  const std::vector<Term> b{sym("r1"), num(3), Term::compound("p", {num(1)})};
  EXPECT_EQ(hash_terms(a), hash_terms(b));
  EXPECT_EQ(hash_terms(std::span<const Term>()), hash_terms(std::span<const Term>()));
}

// kb::compare ------------------------------------------------------------------------------------

int sign(std::strong_ordering o) {
  return o < 0 ? -1 : o > 0 ? 1 : 0;
}
int order(const Term& a, const Term& b) {
  return sign(compare(a, b));
}

TEST(CompareTest, NumbersByValue) {
  EXPECT_EQ(order(num(-3), num(2)), -1);
  EXPECT_EQ(order(num(1), Term::real(1.5)), -1);
  EXPECT_EQ(order(Term::real(1.5), num(2)), -1);
  EXPECT_EQ(order(num(10), Term::real(9.99)), 1);
  EXPECT_EQ(order(Term::real(-1e9), num(-5)), -1);
  EXPECT_EQ(compare(num(2), num(2)), std::strong_ordering::equal);
  EXPECT_EQ(compare(Term::real(2.0), Term::real(2.0)), std::strong_ordering::equal);
  // Integers beyond 2^53 compare exactly, not through doubles.
  constexpr auto hi = std::numeric_limits<std::int64_t>::max();
  EXPECT_EQ(order(num(hi - 1), num(hi)), -1);
  EXPECT_EQ(order(num(hi), num(hi - 1)), 1);
}

TEST(CompareTest, EqualValuesOfDifferentKindsPutIntegersFirst) {
  EXPECT_EQ(order(num(2), Term::real(2.0)), -1);
  EXPECT_EQ(order(Term::real(2.0), num(2)), 1);
}

TEST(CompareTest, SymbolsByTextNotByInterningOrder) {
  // Intern "zzz_first" before "aaa_second": the order must still be by text.
  const Term z = sym("zzz_compare_first");
  const Term a = sym("aaa_compare_second");
  ASSERT_LT(z.as_symbol().id(), a.as_symbol().id());
  EXPECT_EQ(order(a, z), -1);
  EXPECT_EQ(order(z, a), 1);
  EXPECT_EQ(order(sym("B"), sym("a")), -1);  // bytewise: upper case first
  EXPECT_EQ(order(sym("ab"), sym("abc")), -1);
  EXPECT_EQ(order(Term::string("zzz_s_first"), Term::string("aaa_s_second")), 1);
}

TEST(CompareTest, KindsInFixedOrder) {
  // Unbound, variables, numbers, symbols, strings, compounds.
  const std::vector<Term> ascending{
      Term(),       Term::variable(0), Term::variable(5), num(-100),         Term::real(0.5),
      num(1000000), sym("a"),          sym("z"),          Term::string("a"), Term::compound("a", {num(1)})};
  for (std::size_t i = 0; i < ascending.size(); ++i) {
    for (std::size_t j = 0; j < ascending.size(); ++j) {
      EXPECT_EQ(sign(compare(ascending[i], ascending[j])), i < j ? -1 : i > j ? 1 : 0) << i << " vs " << j;
    }
  }
}

TEST(CompareTest, CompoundsByArityThenFunctorThenArguments) {
  const Term z1 = Term::compound("z", {num(1)});
  const Term a2 = Term::compound("a", {num(1), num(1)});
  EXPECT_EQ(order(z1, a2), -1);                                                        // arity first
  EXPECT_EQ(order(Term::compound("a", {num(9)}), Term::compound("b", {num(1)})), -1);  // then functor
  EXPECT_EQ(order(Term::compound("f", {num(1), sym("b")}), Term::compound("f", {num(1), sym("c")})), -1);
  EXPECT_EQ(order(Term::compound("f", {num(2)}), Term::compound("f", {Term::real(1.5)})), 1);
  EXPECT_EQ(order(Term::compound("f", {Term::compound("g", {num(1)})}),
                  Term::compound("f", {Term::compound("g", {num(2)})})),
            -1);
  EXPECT_EQ(compare(Term::compound("f", {num(1)}), Term::compound("f", {num(1)})),
            std::strong_ordering::equal);
}

TEST(CompareTest, IsATotalOrder) {
  std::vector<Term> terms{num(0),
                          num(2),
                          Term::real(2.0),
                          Term::real(-0.5),
                          num(-1),
                          sym("b"),
                          sym("a"),
                          Term::string("b"),
                          Term::string(""),
                          Term::compound("f", {num(2)}),
                          Term::compound("f", {Term::real(2.0)}),
                          Term::compound("f", {sym("a"), num(1)}),
                          Term::compound("e", {sym("a"), num(1)}),
                          Term::compound("g", {Term::compound("f", {num(1)})}),
                          Term::variable(1),
                          Term()};
  for (const Term& a : terms) {
    EXPECT_EQ(compare(a, a), std::strong_ordering::equal);
    for (const Term& b : terms) {
      EXPECT_EQ(sign(compare(a, b)), -sign(compare(b, a)));
      if (compare(a, b) == 0) {
        EXPECT_EQ(a, b);
      }
      for (const Term& c : terms) {
        if (order(a, b) < 0 && order(b, c) < 0) {
          EXPECT_EQ(order(a, c), -1);
        }
      }
    }
  }
  std::vector<Term> sorted = terms;
  std::sort(sorted.begin(), sorted.end(), [](const Term& x, const Term& y) { return compare(x, y) < 0; });
  std::vector<Term> reversed(terms.rbegin(), terms.rend());
  std::sort(reversed.begin(), reversed.end(), [](const Term& x, const Term& y) { return compare(x, y) < 0; });
  EXPECT_EQ(sorted, reversed);
}

// PredicateKey -----------------------------------------------------------------------------------

TEST(PredicateKeyTest, PrintsNameSlashArity) {
  EXPECT_EQ(to_string(PredicateKey{Symbol::intern("my_pos"), 2}), "my_pos/2");
  EXPECT_EQ(to_string(PredicateKey{Symbol::intern("ready"), 0}), "ready/0");
}

TEST(PredicateKeyTest, NameAndArityBothMatter) {
  const PredicateKey a{Symbol::intern("at"), 2};
  const PredicateKey b{Symbol::intern("at"), 3};
  const PredicateKey c{Symbol::intern("on"), 2};
  EXPECT_EQ(a, (PredicateKey{Symbol::intern("at"), 2}));
  EXPECT_NE(a, b);
  EXPECT_NE(a, c);
  EXPECT_NE(a.packed(), b.packed());
  EXPECT_NE(a.packed(), c.packed());
  EXPECT_EQ(std::hash<PredicateKey>{}(a), std::hash<PredicateKey>{}(PredicateKey{Symbol::intern("at"), 2}));
}

static_assert(sizeof(Term) == 16);
static_assert(std::is_nothrow_move_constructible_v<Term> && std::is_nothrow_copy_constructible_v<Term>);

}  // namespace
}  // namespace interrap::kb

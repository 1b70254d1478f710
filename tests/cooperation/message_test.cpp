// Messages: performative names, the one-line text form and its parser with positioned diagnostics.
#include <gtest/gtest.h>

#include "cooperation/message.h"
#include "kb/parser.h"
#include "kb/printer.h"

namespace interrap::cooperation {
namespace {

kb::Term term(std::string_view text) {
  kb::Diagnostics d;
  kb::VariableTable v;
  auto t = kb::parse_term(text, v, d);
  EXPECT_TRUE(t.has_value()) << d.format();
  return t.value_or(kb::Term());
}

Message full_message() {
  Message m;
  m.performative = Performative::accept_proposal;
  m.sender = "dispatcher";
  m.receivers = {"f1", "Forklift-2", "f 3"};
  m.conversation_id = "o1#2";
  m.reply_with = "o1#2/award";
  m.in_reply_to = "o1#2/f1 \"quoted\"\tand\\";
  m.reply_by = 12.25;
  m.content = term("award(\"o1\", order(o1, shelf_3, dock(2), -4, 2.5))");
  return m;
}

TEST(PerformativeTest, FipaSpellingsRoundTrip) {
  EXPECT_EQ(to_string(Performative::accept_proposal), "accept-proposal");
  EXPECT_EQ(to_string(Performative::reject_proposal), "reject-proposal");
  EXPECT_EQ(to_string(Performative::inform_done), "inform-done");
  EXPECT_EQ(to_string(Performative::cfp), "cfp");
  for (std::size_t i = 0; i < kPerformativeCount; ++i) {
    const auto p = static_cast<Performative>(i);
    ASSERT_EQ(parse_performative(to_string(p)), p) << to_string(p);
  }
  EXPECT_EQ(parse_performative("accept_proposal"), std::nullopt);
  EXPECT_EQ(parse_performative(""), std::nullopt);
}

TEST(MessageTextTest, PrintsOneFipaShapedLine) {
  Message m;
  m.performative = Performative::cfp;
  m.sender = "dispatcher";
  m.receivers = {"f1", "f2"};
  m.conversation_id = "o1#1";
  m.reply_with = "o1#1";
  m.reply_by = 12.5;
  m.content = term("task(\"o1\", order(o1, shelf_3))");
  EXPECT_EQ(to_string(m),
            "(cfp :sender dispatcher :receiver (set f1 f2) :conversation-id \"o1#1\" :reply-with \"o1#1\" "
            ":reply-by 12.5 :content task(\"o1\", order(o1, shelf_3)))");
}

TEST(MessageTextTest, OmitsEmptyParametersAndKeepsIntegralDeadlinesReal) {
  Message m;
  m.performative = Performative::inform;
  m.sender = "a";
  m.reply_by = 3.0;
  EXPECT_EQ(to_string(m), "(inform :sender a :receiver (set) :reply-by 3.0)");
}

TEST(MessageTextTest, RoundTripsEveryField) {
  const Message m = full_message();
  const std::string text = to_string(m);
  EXPECT_EQ(text.find('\n'), std::string::npos);
  kb::Diagnostics d;
  auto back = parse_message(text, d);
  ASSERT_TRUE(back.has_value()) << d.format() << "\n" << text;
  EXPECT_EQ(*back, m);
  EXPECT_EQ(to_string(*back), text);
}

TEST(MessageTextTest, RoundTripsEveryPerformativeAndOddDeadlines) {
  for (std::size_t i = 0; i < kPerformativeCount; ++i) {
    for (double deadline : {0.0, -1.5, 1e-7, 123456789.125, 0.1}) {
      Message m;
      m.performative = static_cast<Performative>(i);
      m.sender = "s";
      m.receivers = {"r"};
      m.reply_by = deadline;
      kb::Diagnostics d;
      auto back = parse_message(to_string(m), d);
      ASSERT_TRUE(back.has_value()) << d.format() << to_string(m);
      EXPECT_EQ(*back, m) << to_string(m);
    }
  }
}

TEST(MessageTextTest, ParametersInAnyOrderAndIntegerDeadline) {
  kb::Diagnostics d;
  auto m = parse_message(
      "(inform-done :content done(\"o7\") :reply-by 30 :receiver (set dispatcher) :sender f2)", d);
  ASSERT_TRUE(m.has_value()) << d.format();
  EXPECT_EQ(m->performative, Performative::inform_done);
  EXPECT_EQ(m->sender, "f2");
  EXPECT_EQ(m->receivers, std::vector<std::string>{"dispatcher"});
  EXPECT_EQ(m->reply_by, 30.0);
  EXPECT_EQ(kb::to_string(m->content), "done(\"o7\")");
}

TEST(MessageTextTest, ParsesATraceOfSeveralMessages) {
  const Message a = full_message();
  Message b = make_reply(a, Performative::inform_done, "f1", term("done(\"o1\")"));
  const std::string trace = "// a trace\n" + to_string(a) + "\n" + to_string(b) + "\n";
  kb::Diagnostics d;
  auto all = parse_messages(trace, d, "trace.log");
  EXPECT_TRUE(d.empty()) << d.format();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0], a);
  EXPECT_EQ(all[1], b);
  EXPECT_EQ(b.receivers, std::vector<std::string>{"dispatcher"});
  EXPECT_EQ(b.conversation_id, "o1#2");
  EXPECT_EQ(b.in_reply_to, "o1#2/award");
}

struct BadMessage {
  const char* text;
  const char* diagnostic;
};

class MessageDiagnosticTest : public testing::TestWithParam<BadMessage> {};

TEST_P(MessageDiagnosticTest, ReportsFileLineColumn) {
  kb::Diagnostics d;
  auto m = parse_message(GetParam().text, d, "bad.msg");
  EXPECT_FALSE(m.has_value());
  ASSERT_TRUE(d.has_errors());
  EXPECT_EQ(d.all().front().format(), GetParam().diagnostic);
}

INSTANTIATE_TEST_SUITE_P(
    Bad, MessageDiagnosticTest,
    testing::Values(
        BadMessage{"(confirm :sender a)",
                   "bad.msg:1:2: error: unknown performative 'confirm'; expected 'cfp', 'propose', 'refuse', "
                   "'accept-proposal', 'reject-proposal', 'inform-done', 'failure', 'cancel', 'request', "
                   "'agree' or 'inform'"},
        BadMessage{"(inform :receiver (set a))", "bad.msg:1:1: error: message without ':sender'"},
        BadMessage{"(inform :sender a :sender b)", "bad.msg:1:19: error: duplicate parameter ':sender'"},
        BadMessage{"(inform :sender a :colour red)",
                   "bad.msg:1:19: error: unknown message parameter ':colour'; expected one of :sender, "
                   ":receiver, :conversation-id, :reply-with, :in-reply-to, :reply-by, :content"},
        BadMessage{"(inform :sender a :reply-by soon)",
                   "bad.msg:1:29: error: expected a number of seconds after ':reply-by', found 'soon'"},
        BadMessage{"(inform :sender a :conversation-id c1)",
                   "bad.msg:1:36: error: expected a string after ':conversation-id', found 'c1'"},
        BadMessage{"(inform :sender a :receiver (b))",
                   "bad.msg:1:30: error: expected 'set' after '(' of the receivers, found 'b'"},
        BadMessage{"(inform :sender a :content f(X))",
                   "bad.msg:1:28: error: message content must be ground: it contains a variable"},
        BadMessage{
            "(inform :sender a",
            "bad.msg:1:18: error: expected ')' to close the message opened at 1:1, found end of input"},
        BadMessage{"inform :sender a)", "bad.msg:1:1: error: expected '(' to open a message, found 'inform'"},
        BadMessage{"(inform :sender a) extra",
                   "bad.msg:1:20: error: expected end of input after the message, found 'extra'"},
        BadMessage{"(accept - proposal :sender a)",
                   "bad.msg:1:2: error: unknown performative 'accept'; expected 'cfp', 'propose', 'refuse', "
                   "'accept-proposal', 'reject-proposal', 'inform-done', 'failure', 'cancel', 'request', "
                   "'agree' or 'inform'"}));

TEST(MessageTextTest, ReportsEveryBadMessageOfATraceWithItsLine) {
  const std::string trace =
      "(inform :sender a)\n"
      "(inform :sender b :reply-by x)\n"
      "(cfp :sender c)\n"
      "(nonsense :sender d)\n";
  kb::Diagnostics d;
  auto all = parse_messages(trace, d, "t.log");
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].sender, "a");
  EXPECT_EQ(all[1].sender, "c");
  ASSERT_EQ(d.error_count(), 2u) << d.format();
  EXPECT_EQ(d.all()[0].position.line, 2u);
  EXPECT_EQ(d.all()[1].position.line, 4u);
  EXPECT_NE(d.all()[1].message.find("unknown performative 'nonsense'"), std::string::npos);
}

// The term form that carries a message through an agent's WIF reads back to an equal message, with and
// without the optional parts, and any other term is no message.
TEST(MessageTermTest, TheAclTermReadsBackToAnEqualMessage) {
  const Message full = full_message();
  const kb::Term t = to_term(full);
  EXPECT_EQ(t.functor().name(), "acl");
  EXPECT_EQ(message_from_term(t), full);
  Message bare;
  bare.performative = Performative::inform_done;
  bare.sender = "f1";
  EXPECT_EQ(kb::to_string(to_term(bare)),
            R"(acl('inform-done', f1, to, id, id, id, no_reply_by, no_content))");
  EXPECT_EQ(message_from_term(to_term(bare)), bare);
  Message one = bare;
  one.receivers = {"dock"};
  one.reply_by = 3.0;
  one.content = kb::Term::real(4.5);
  EXPECT_EQ(kb::to_string(to_term(one)),
            R"(acl('inform-done', f1, to(dock), id, id, id, reply_by(3.0), content(4.5)))");
  EXPECT_EQ(message_from_term(to_term(one)), one);
  // Strings for ids, as a hand-written message has them, read as well.
  const std::optional<Message> handwritten =
      message_from_term(term("acl(cfp, dock, to(f1), \"o1#1\", \"\", \"\", no_reply_by, no_content)"));
  ASSERT_TRUE(handwritten.has_value());
  EXPECT_EQ(handwritten->conversation_id, "o1#1");
  for (const char* other :
       {"order(o1, apples, a, t1)", "acl(cfp, f1, to, id(0), id, id, no_reply_by, no_content)",
        "acl(cfp, f1, to, id(-5), id, id, no_reply_by, no_content)",
        "acl(cfp, f1, to, id(72057594037927936), id, id, no_reply_by, no_content)",
        "acl(cfp, f1, to, id(97, 98), id, id, no_reply_by, no_content)",
        "acl(cfp, f1, to, id(a), id, id, no_reply_by, no_content)",
        "acl(cfp, f1, to, ids, id, id, no_reply_by, no_content)",
        "acl(cfp, f1, to, \"\", \"\", \"\", no_reply_by)",
        "acl(shout, f1, to, \"\", \"\", \"\", no_reply_by, no_content)",
        "acl(cfp, f1, to(1), \"\", \"\", \"\", no_reply_by, no_content)",
        "acl(cfp, f1, to, \"\", \"\", \"\", soon, no_content)"})
    EXPECT_FALSE(message_from_term(term(other)).has_value()) << other;
}

// Ids travel packed into integers, seven bytes each, so that a fleet's new conversation ids make
// compound terms the collector frees rather than texts interned for good.
TEST(MessageTermTest, IdsArePackedIntoIntegersAndReadBack) {
  Message m;
  m.performative = Performative::cfp;
  m.sender = "dock";
  m.conversation_id = "o93#1";      // five bytes: one chunk
  m.reply_with = "o93#1/award";     // eleven: two chunks, the second padded
  m.in_reply_to = "o93#1/f12/rep";  // thirteen
  const kb::Term t = to_term(m);
  // 'o' 111, '9' 57, '3' 51, '#' 35, '1' 49, the first byte lowest.
  const std::int64_t o93_1 = 111 + (57LL << 8) + (51LL << 16) + (35LL << 24) + (49LL << 32);
  EXPECT_EQ(kb::to_string(t.arguments()[3]), "id(" + std::to_string(o93_1) + ")");
  EXPECT_EQ(t.arguments()[4].arity(), 2u);
  EXPECT_EQ(t.arguments()[5].arity(), 2u);
  const std::size_t texts_before = kb::interned_counts().texts;
  for (int i = 0; i < 100; ++i) {
    m.conversation_id = "o" + std::to_string(1000 + i) + "#1/f7/report";
    const std::optional<Message> back = message_from_term(to_term(m));
    ASSERT_TRUE(back.has_value());
    EXPECT_EQ(back->conversation_id, m.conversation_id);
  }
  EXPECT_EQ(kb::interned_counts().texts, texts_before);
  // Exactly seven bytes fill one chunk; an id with a zero byte stays a string.
  m.conversation_id = "abcdefg";
  EXPECT_EQ(to_term(m).arguments()[3].arity(), 1u);
  EXPECT_EQ(message_from_term(to_term(m))->conversation_id, "abcdefg");
  m.conversation_id = std::string("a\0b", 3);
  EXPECT_TRUE(to_term(m).arguments()[3].is_string());
  EXPECT_EQ(message_from_term(to_term(m))->conversation_id, m.conversation_id);
}

}  // namespace
}  // namespace interrap::cooperation

#pragma once
// Messages between the cooperation components of agents, shaped like FIPA ACL messages (FIPA SC00061G,
// "ACL Message Structure"): a performative, sender, receivers, the conversation parameters and a content
// that is a knowledge-base term.
//
// Text form, one line per message, used in traces and read back by parse_message:
//
//   (cfp :sender dispatcher :receiver (set f1 f2) :conversation-id "o1/1" :reply-with "o1/1/cfp"
//        :reply-by 12.5 :content task("o1", order(o1, store_3, bay_2)))
//
//   message    ::= '(' performative { parameter } ')'
//   parameter  ::= ':sender' name | ':receiver' '(' 'set' { name } ')'
//                | ':conversation-id' string | ':reply-with' string | ':in-reply-to' string
//                | ':reply-by' number | ':content' term
//   name       ::= identifier | quoted-symbol
//
// Parameters may come in any order, each at most once; :sender is required. Empty strings and an
// absent reply-by or content are not printed.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kb/diagnostic.h"
#include "kb/term.h"

namespace interrap::cooperation {

/// The communicative acts the toolkit's protocols use, a subset of the FIPA communicative act library.
enum class Performative : std::uint8_t {
  cfp,
  propose,
  refuse,
  accept_proposal,
  reject_proposal,
  inform_done,
  failure,
  cancel,
  request,
  agree,
  inform,
};

/// The number of performatives, for tables indexed by performative.
inline constexpr std::size_t kPerformativeCount = 11;

/// The FIPA spelling: "cfp", "accept-proposal", "inform-done", ...
std::string_view to_string(Performative performative);
/// The performative spelled `text` (FIPA spelling), or nullopt.
std::optional<Performative> parse_performative(std::string_view text);

/// One message. Receivers are agent names; a message to several receivers is delivered to each.
struct Message {
  Performative performative = Performative::inform;
  std::string sender;
  std::vector<std::string> receivers;
  std::string conversation_id;     ///< all messages of one protocol run share it
  std::string reply_with;          ///< the tag a reply quotes in its in_reply_to
  std::string in_reply_to;         ///< the reply_with of the message this one answers
  std::optional<double> reply_by;  ///< the deadline for a reply, in simulated seconds; must be finite
  kb::Term content;                ///< a ground term; none when the message has no content

  friend bool operator==(const Message&, const Message&) = default;
};

/// A reply to `original` from `sender`: receivers is the original's sender, the conversation id is the
/// original's and in_reply_to is its reply_with.
Message make_reply(const Message& original, Performative performative, std::string sender,
                   kb::Term content = {});

/// The one-line text form of the header comment.
std::string to_string(const Message& message);

/// Reads one message that must span the whole text. Every error is reported to `diagnostics` as
/// `file:line:col: error: ...`; nullopt when there was any.
std::optional<Message> parse_message(std::string_view text, kb::Diagnostics& diagnostics,
                                     const std::string& file = "<message>");

/// The message as one ground kb term, for a channel that carries terms (an agent's WIF):
/// acl(Performative, Sender, to(Receiver...), ConversationId, ReplyWith, InReplyTo, ReplyBy, Content)
/// with the performative a symbol in FIPA spelling, ReplyBy `reply_by(T)` or `no_reply_by`, and
/// Content `content(C)` or `no_content`. Each id is `id(Chunk, ...)`, its bytes packed seven to an
/// integer, or the symbol `id` when empty: not a string, since strings are interned for the life of
/// the process and a fleet makes new ids with every order.
kb::Term to_term(const Message& message);
/// The message back from to_term's shape (ids as strings are read too); nullopt for any other term.
std::optional<Message> message_from_term(const kb::Term& term);

/// Reads any number of messages (a trace: one per line, `//` comments allowed). Every error of the text
/// is reported; the messages that did parse are returned in order.
std::vector<Message> parse_messages(std::string_view text, kb::Diagnostics& diagnostics,
                                    const std::string& file = "<messages>");

}  // namespace interrap::cooperation

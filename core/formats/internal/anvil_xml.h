// core/formats/internal/anvil_xml.h: the XML helpers that the ANVIL spec and
// annotation readers/writers share with the EAF and COLLADA code: decoding,
// numbers, element paths, located errors, line look-ups and tokens.
// Private to core/formats; not a public header.
//
// ANVIL writes UTF-8 or UTF-16 (with a BOM, CRLF line ends on Windows) and its
// specs are often ISO-8859-1. We transcode every input to UTF-8 ourselves
// before pugixml sees it, so that pugixml's node offsets index one UTF-8
// buffer that we keep for line/column reporting, and we transcode back on
// output (TextEncoding remembers how).
//
// Numbers: FormatDouble writes the shortest text that reads back to the same
// double (std::to_chars without a precision), ParseFiniteDouble reads with
// std::from_chars; together they round-trip bit for bit.
//
// Thread safety: pure functions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <pugixml.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "core/result.h"

namespace pb::anvil_internal {

// How a file's bytes were encoded, so we can write them back the same way.
struct TextEncoding {
  enum class Kind { kUtf8, kUtf16Be, kUtf16Le, kLatin1 };
  Kind kind = Kind::kUtf8;
  bool bom = false;   // the file started with a byte order mark
  bool crlf = false;  // the first line end was CRLF
};

// Detects the encoding (BOM, UTF-16 without BOM from "<" bytes, else the
// XML declaration's encoding= for ISO-8859-1, else UTF-8) and returns the
// text as UTF-8 without a BOM. Line ends are left as they are. Fails with
// kParse on malformed UTF-16 and kUnsupported on an encoding we do not read.
Result<std::string> DecodeToUtf8(std::string_view bytes, TextEncoding* encoding,
                                 const std::string& file_for_errors);
// The same without a copy when the bytes are UTF-8 already: the result
// views `bytes` (after any UTF-8 BOM) then, and otherwise the text decoded
// into *storage. Valid while both live.
Result<std::string_view> DecodeToUtf8View(std::string_view bytes, TextEncoding* encoding,
                                          std::string* storage,
                                          const std::string& file_for_errors);

// The reverse: "\n" becomes "\r\n" when encoding.crlf, then UTF-8 becomes
// the target encoding (with its BOM when encoding.bom). Code points that
// ISO-8859-1 cannot hold are written as character references (&#x2192;).
std::string EncodeFromUtf8(std::string_view utf8, const TextEncoding& encoding);

// pugixml options for documents we keep and write back.
inline constexpr unsigned int kParseOptions =
    pugi::parse_default | pugi::parse_declaration | pugi::parse_comments |
    pugi::parse_pi | pugi::parse_doctype;

// Parses `utf8` into `doc`; a failure becomes a kParse error with file,
// line and column. Text before the first element or at the very end, and an
// XML declaration anywhere but at the start, are errors too (pugixml would
// skip or accept them, and a save would not write them back as they were).
Result<void> LoadUtf8(pugi::xml_document* doc, std::string_view utf8,
                      const std::string& file_for_errors);

// The document as UTF-8, indented by two spaces as ANVIL itself writes it.
std::string SaveUtf8(const pugi::xml_document& doc);

// Shortest round-trip text of a finite double ("849.76001", "11", "-0").
std::string FormatDouble(double value);

// Whole-string parses (surrounding XML whitespace allowed). ParseFiniteDouble
// rejects inf and nan.
bool ParseFiniteDouble(std::string_view text, double* value);
bool ParseInt64(std::string_view text, int64_t* value);

// "/annotation/body/track[2]/el[3]/attribute[1]/pose[2]": every element is
// indexed (1-based) among its same-named siblings, except the root and the
// head and body sections when they are the only ones of their name.
std::string ElementPath(pugi::xml_node node);

// Where a parsed node is, for errors: file, line and column from the node's
// offset in `utf8_source` (nodes added after parsing have no offset and get
// no line), and its element path.
Error NodeError(ErrorCode code, std::string message, const std::string& file,
                std::string_view utf8_source, pugi::xml_node node);

// Whether `node` has a text (pcdata or CDATA) child that is not all
// whitespace.
bool HasNonWhitespaceText(pugi::xml_node node);

// XML white space: space, tab, line feed, carriage return.
inline bool IsXmlSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
// ASCII whitespace trimmed from both ends.
std::string_view TrimXmlSpace(std::string_view text);

// Whitespace-separated tokens (leading and trailing whitespace allowed), as
// views into `text`.
std::vector<std::string_view> Tokens(std::string_view text);

// "\"text\"", for messages.
inline std::string Quoted(std::string_view text) { return "\"" + std::string(text) + "\""; }

}  // namespace pb::anvil_internal

namespace pb {
class KeyPoseTrack;
class Skeleton;
}  // namespace pb

namespace pb::anvil_internal {

// Appends `keys` to a TimestampedPose <attribute> as <pose> elements (every
// joint of every key, <root> only where it differs from the skeleton's rest
// root), the form AnvilAnnotation::WriteKeyPoses writes and ReadKeyPoses
// reads (docs/formats/anvil-pose.md). Each pose must have the skeleton's
// joint count. Defined in anvil_annotation.cc.
void AppendKeyPoses(pugi::xml_node attribute, const Skeleton& skeleton, const KeyPoseTrack& keys);

// Warnings for people, at most 10 per key (a track, a tier) and then one
// line with how many more there were.
class Warnings {
 public:
  void Add(const std::string& key, std::string message) {
    size_t& n = counts_[key];
    if (++n <= kMaxPerKey) lines_.push_back(std::move(message));
  }
  std::vector<std::string> Finish() {
    for (const auto& [key, n] : counts_) {
      if (n > kMaxPerKey) {
        lines_.push_back(key + ": " + std::to_string(n - kMaxPerKey) +
                         " more warnings like the ones above");
      }
    }
    return std::move(lines_);
  }

 private:
  static constexpr size_t kMaxPerKey = 10;
  std::vector<std::string> lines_;
  std::map<std::string, size_t> counts_;
};

// 1-based line of a byte offset, O(log lines) after one scan.
class LineIndex {
 public:
  explicit LineIndex(std::string_view text);
  int64_t LineAt(ptrdiff_t offset) const;
  // The line where an element starts (its '<'); 0 when unknown.
  int64_t LineOf(pugi::xml_node node) const;
  // The same, for look-ups in document order: `*cursor` (0 at first) keeps
  // how many newlines came before the last one, so a walk in document order
  // steps forward instead of searching every line. Any order is correct.
  int64_t LineOf(pugi::xml_node node, size_t* cursor) const;

 private:
  std::vector<size_t> newlines_;
  size_t size_ = 0;
};

}  // namespace pb::anvil_internal

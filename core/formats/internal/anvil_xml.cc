#include "core/formats/internal/anvil_xml.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <system_error>

namespace pb::anvil_internal {
namespace {

using Kind = TextEncoding::Kind;

Error FileError(ErrorCode code, std::string message, const std::string& file,
                int64_t byte_offset) {
  return Error{code, std::move(message), file, 0, 0, byte_offset, {}};
}

void AppendUtf8(uint32_t cp, std::string* out) {
  if (cp < 0x80) {
    out->push_back(static_cast<char>(cp));
  } else if (cp < 0x800) {
    out->push_back(static_cast<char>(0xC0 | (cp >> 6)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else if (cp < 0x10000) {
    out->push_back(static_cast<char>(0xE0 | (cp >> 12)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else {
    out->push_back(static_cast<char>(0xF0 | (cp >> 18)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  }
}

uint8_t Byte(std::string_view s, size_t i) {
  return static_cast<uint8_t>(s[i]);
}

// Next code point of UTF-8 `s` at `*i`; malformed sequences yield U+FFFD
// and advance by one byte.
uint32_t NextUtf8(std::string_view s, size_t* i) {
  const uint8_t b0 = Byte(s, *i);
  size_t len = 0;
  uint32_t cp = 0;
  if (b0 < 0x80) {
    ++*i;
    return b0;
  } else if ((b0 & 0xE0) == 0xC0) {
    len = 2;
    cp = b0 & 0x1Fu;
  } else if ((b0 & 0xF0) == 0xE0) {
    len = 3;
    cp = b0 & 0x0Fu;
  } else if ((b0 & 0xF8) == 0xF0) {
    len = 4;
    cp = b0 & 0x07u;
  } else {
    ++*i;
    return 0xFFFD;
  }
  if (*i + len > s.size()) {
    ++*i;
    return 0xFFFD;
  }
  for (size_t k = 1; k < len; ++k) {
    const uint8_t b = Byte(s, *i + k);
    if ((b & 0xC0) != 0x80) {
      ++*i;
      return 0xFFFD;
    }
    cp = (cp << 6) | (b & 0x3Fu);
  }
  *i += len;
  return cp;
}

std::string LowerAscii(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

// The encoding= value of an XML declaration at the start of 8-bit text, or "".
std::string DeclaredEncoding(std::string_view text) {
  if (text.substr(0, 5) != "<?xml") return {};
  const size_t end = text.find("?>");
  const std::string_view decl = text.substr(0, end);
  const size_t at = decl.find("encoding");
  if (at == std::string_view::npos) return {};
  size_t i = at + 8;
  while (i < decl.size() && (decl[i] == ' ' || decl[i] == '=')) ++i;
  if (i >= decl.size() || (decl[i] != '"' && decl[i] != '\'')) return {};
  const char quote = decl[i];
  const size_t close = decl.find(quote, i + 1);
  if (close == std::string_view::npos) return {};
  return LowerAscii(decl.substr(i + 1, close - i - 1));
}

Result<std::string> DecodeUtf16(std::string_view bytes, size_t start,
                                bool big_endian, const std::string& file) {
  if ((bytes.size() - start) % 2 != 0) {
    return tl::unexpected(
        FileError(ErrorCode::kParse, "UTF-16 text has an odd number of bytes",
                  file, static_cast<int64_t>(bytes.size() - 1)));
  }
  std::string out;
  out.reserve((bytes.size() - start) / 2 + 16);
  auto unit = [&](size_t i) -> uint32_t {
    return big_endian ? (uint32_t{Byte(bytes, i)} << 8) | Byte(bytes, i + 1)
                      : (uint32_t{Byte(bytes, i + 1)} << 8) | Byte(bytes, i);
  };
  for (size_t i = start; i < bytes.size(); i += 2) {
    uint32_t cp = unit(i);
    if (cp >= 0xD800 && cp <= 0xDBFF) {
      if (i + 3 >= bytes.size() || unit(i + 2) < 0xDC00 ||
          unit(i + 2) > 0xDFFF) {
        return tl::unexpected(FileError(ErrorCode::kParse,
                                        "unpaired UTF-16 high surrogate", file,
                                        static_cast<int64_t>(i)));
      }
      cp = 0x10000 + ((cp - 0xD800) << 10) + (unit(i + 2) - 0xDC00);
      i += 2;
    } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
      return tl::unexpected(FileError(ErrorCode::kParse,
                                      "unpaired UTF-16 low surrogate", file,
                                      static_cast<int64_t>(i)));
    }
    AppendUtf8(cp, &out);
  }
  return out;
}

class StringWriter : public pugi::xml_writer {
 public:
  explicit StringWriter(std::string* out) : out_(out) {}
  void write(const void* data, size_t size) override {
    out_->append(static_cast<const char*>(data), size);
  }

 private:
  std::string* out_;
};

}  // namespace

std::string_view TrimXmlSpace(std::string_view text) {
  while (!text.empty() && IsXmlSpace(text.front())) text.remove_prefix(1);
  while (!text.empty() && IsXmlSpace(text.back())) text.remove_suffix(1);
  return text;
}

Result<std::string_view> DecodeToUtf8View(std::string_view bytes, TextEncoding* encoding,
                                          std::string* storage,
                                          const std::string& file_for_errors) {
  TextEncoding enc;
  Result<std::string> text;
  std::optional<std::string_view> as_is;  // UTF-8 already: the bytes after any BOM
  if (bytes.size() >= 2 && Byte(bytes, 0) == 0xFE && Byte(bytes, 1) == 0xFF) {
    enc.kind = Kind::kUtf16Be;
    enc.bom = true;
    text = DecodeUtf16(bytes, 2, true, file_for_errors);
  } else if (bytes.size() >= 2 && Byte(bytes, 0) == 0xFF &&
             Byte(bytes, 1) == 0xFE) {
    enc.kind = Kind::kUtf16Le;
    enc.bom = true;
    text = DecodeUtf16(bytes, 2, false, file_for_errors);
  } else if (bytes.size() >= 2 && bytes[0] == '\0' && bytes[1] == '<') {
    enc.kind = Kind::kUtf16Be;
    text = DecodeUtf16(bytes, 0, true, file_for_errors);
  } else if (bytes.size() >= 2 && bytes[0] == '<' && bytes[1] == '\0') {
    enc.kind = Kind::kUtf16Le;
    text = DecodeUtf16(bytes, 0, false, file_for_errors);
  } else {
    std::string_view body = bytes;
    if (body.size() >= 3 && Byte(body, 0) == 0xEF && Byte(body, 1) == 0xBB &&
        Byte(body, 2) == 0xBF) {
      enc.bom = true;
      body.remove_prefix(3);
    }
    const std::string declared = DeclaredEncoding(body);
    if (declared == "iso-8859-1" || declared == "iso8859-1" ||
        declared == "iso_8859-1" || declared == "latin1" ||
        declared == "latin-1" || declared == "l1") {
      if (enc.bom) {
        return tl::unexpected(
            FileError(ErrorCode::kParse,
                      "UTF-8 byte order mark in a file declared " + declared,
                      file_for_errors, 0));
      }
      enc.kind = Kind::kLatin1;
      std::string out;
      out.reserve(body.size() + body.size() / 8);
      for (char c : body) AppendUtf8(static_cast<uint8_t>(c), &out);
      text = std::move(out);
    } else if (declared.empty() || declared == "utf-8" || declared == "utf8" ||
               declared == "us-ascii" || declared == "ascii" ||
               declared == "utf-16") {
      // "utf-16" without a BOM or zero bytes: the file was converted to 8 bits
      // without updating its declaration; read it as the bytes say.
      enc.kind = Kind::kUtf8;
      as_is = body;
    } else {
      return tl::unexpected(
          FileError(ErrorCode::kUnsupported,
                    "unsupported XML encoding \"" + declared +
                        "\" (UTF-8, UTF-16 and ISO-8859-1 are read)",
                    file_for_errors, 0));
    }
  }
  if (!as_is) {
    if (!text) return tl::unexpected(std::move(text.error()));
    *storage = std::move(*text);
    as_is = *storage;
  }
  const std::string_view utf8 = *as_is;
  const size_t lf = utf8.find('\n');
  enc.crlf = lf != std::string_view::npos && lf > 0 && utf8[lf - 1] == '\r';
  *encoding = enc;
  return utf8;
}

Result<std::string> DecodeToUtf8(std::string_view bytes, TextEncoding* encoding,
                                 const std::string& file_for_errors) {
  std::string storage;
  Result<std::string_view> utf8 = DecodeToUtf8View(bytes, encoding, &storage, file_for_errors);
  if (!utf8) return tl::unexpected(std::move(utf8.error()));
  // Decoded text is in `storage` already; UTF-8 input is viewed in `bytes`.
  if (!storage.empty() || utf8->empty()) return storage;
  return std::string(*utf8);
}

std::string EncodeFromUtf8(std::string_view utf8,
                           const TextEncoding& encoding) {
  std::string lines;
  if (encoding.crlf) {
    lines.reserve(utf8.size() + utf8.size() / 16);
    for (char c : utf8) {
      if (c == '\n') lines.push_back('\r');
      lines.push_back(c);
    }
    utf8 = lines;
  }
  std::string out;
  switch (encoding.kind) {
    case Kind::kUtf8:
      if (encoding.bom) out = "\xEF\xBB\xBF";
      out.append(utf8);
      return out;
    case Kind::kLatin1:
      for (size_t i = 0; i < utf8.size();) {
        const uint32_t cp = NextUtf8(utf8, &i);
        if (cp <= 0xFF) {
          out.push_back(static_cast<char>(static_cast<uint8_t>(cp)));
        } else {
          std::array<char, 16> buf{};
          const int n = std::snprintf(buf.data(), buf.size(), "&#x%X;", cp);
          out.append(buf.data(), static_cast<size_t>(n));
        }
      }
      return out;
    case Kind::kUtf16Be:
    case Kind::kUtf16Le: {
      const bool be = encoding.kind == Kind::kUtf16Be;
      out.reserve(2 * utf8.size() + 2);
      auto put = [&](uint32_t unit) {
        const auto hi = static_cast<char>(static_cast<uint8_t>(unit >> 8));
        const auto lo = static_cast<char>(static_cast<uint8_t>(unit & 0xFF));
        out.push_back(be ? hi : lo);
        out.push_back(be ? lo : hi);
      };
      if (encoding.bom) put(0xFEFF);
      for (size_t i = 0; i < utf8.size();) {
        const uint32_t cp = NextUtf8(utf8, &i);
        if (cp >= 0x10000) {
          put(0xD800 + ((cp - 0x10000) >> 10));
          put(0xDC00 + ((cp - 0x10000) & 0x3FF));
        } else {
          put(cp);
        }
      }
      return out;
    }
  }
  return out;
}

namespace {

// A line and column in the decoded text; no byte offset, which would be
// one in the text rather than in the file (a BOM, Latin-1 or UTF-16 differ).
Error TextError(std::string message, const std::string& file,
                std::string_view utf8, size_t offset) {
  Error e = FileError(ErrorCode::kParse, std::move(message), file, -1);
  LineColumnAt(utf8, static_cast<int64_t>(offset), &e.line, &e.column);
  return e;
}

// Where text after the root element starts: past the root's end tag, then
// white space, comments and processing instructions. `fallback` when the
// root has no end tag to find.
size_t StrayTextAfterRoot(const pugi::xml_document& doc, std::string_view utf8,
                          size_t fallback) {
  const std::string end_tag = std::string("</") + doc.document_element().name();
  const size_t tag = utf8.rfind(end_tag);
  if (tag == std::string_view::npos) return fallback;
  size_t at = utf8.find('>', tag);
  if (at == std::string_view::npos) return fallback;
  for (++at; at < utf8.size();) {
    const std::string_view rest = utf8.substr(at);
    size_t skip = 0;
    if (IsXmlSpace(rest[0])) {
      skip = 1;
    } else if (rest.substr(0, 4) == "<!--") {
      skip = rest.find("-->");
      skip = skip == std::string_view::npos ? 0 : skip + 3;
    } else if (rest.substr(0, 2) == "<?") {
      skip = rest.find("?>");
      skip = skip == std::string_view::npos ? 0 : skip + 2;
    }
    if (skip == 0) return at;
    at += skip;
  }
  return fallback;
}

// XML allows only markup and white space outside the root element, and an
// XML declaration only at the very start. pugixml skips such text and reads a
// declaration anywhere. Either would change on a save: the text would be
// gone, and a declaration moved to the start would then decide the encoding.
// Text after the root is caught when it is the file's last character; text
// hidden between two top-level nodes, or ending in '>', is not.
Result<void> CheckOutsideRoot(const pugi::xml_document& doc,
                              std::string_view utf8, const std::string& file) {
  const size_t first = utf8.find_first_not_of(" \t\r\n");
  if (first != std::string_view::npos && utf8[first] != '<') {
    return tl::unexpected(TextError(
        "text before the first element (XML allows only markup there)", file,
        utf8, first));
  }
  for (pugi::xml_node n = doc.first_child(); n; n = n.next_sibling()) {
    // A declaration's offset is that of its name, after "<?".
    if (n.type() == pugi::node_declaration &&
        (n != doc.first_child() || n.offset_debug() != 2)) {
      const auto at = static_cast<size_t>(std::max<ptrdiff_t>(n.offset_debug() - 2, 0));
      return tl::unexpected(TextError(
          "the XML declaration <?xml ...?> is not at the start of the file", file,
          utf8, at));
    }
  }
  const size_t last = utf8.find_last_not_of(" \t\r\n");
  if (last != std::string_view::npos && utf8[last] != '>') {
    return tl::unexpected(TextError(
        "text after the root element (XML allows only markup there)", file,
        utf8, std::min(StrayTextAfterRoot(doc, utf8, last), last)));
  }
  return {};
}

}  // namespace

Result<void> LoadUtf8(pugi::xml_document* doc, std::string_view utf8,
                      const std::string& file_for_errors) {
  const pugi::xml_parse_result parsed = doc->load_buffer(
      utf8.data(), utf8.size(), kParseOptions, pugi::encoding_utf8);
  if (parsed) return CheckOutsideRoot(*doc, utf8, file_for_errors);
  Error e{ErrorCode::kParse,
          std::string("malformed XML: ") + parsed.description(),
          file_for_errors,
          0,
          0,
          -1,
          {}};
  LineColumnAt(utf8, parsed.offset, &e.line, &e.column);
  return tl::unexpected(std::move(e));
}

std::string SaveUtf8(const pugi::xml_document& doc) {
  std::string out;
  StringWriter writer(&out);
  unsigned int flags = pugi::format_indent;
  bool has_declaration = false;
  for (pugi::xml_node n = doc.first_child(); n; n = n.next_sibling()) {
    if (n.type() == pugi::node_declaration) has_declaration = true;
  }
  if (!has_declaration) flags |= pugi::format_no_declaration;
  doc.save(writer, "  ", flags, pugi::encoding_utf8);
  return out;
}

std::string FormatDouble(double value) {
  std::array<char, 32> buf{};
  const auto [end, ec] =
      std::to_chars(buf.data(), buf.data() + buf.size(), value);
  return std::string(buf.data(), ec == std::errc() ? end : buf.data());
}

bool ParseFiniteDouble(std::string_view text, double* value) {
  text = TrimXmlSpace(text);
  if (text.empty()) return false;
  double v = 0.0;
  const auto [end, ec] =
      std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() ||
      !std::isfinite(v)) {
    return false;
  }
  *value = v;
  return true;
}

bool ParseInt64(std::string_view text, int64_t* value) {
  text = TrimXmlSpace(text);
  if (text.empty()) return false;
  int64_t v = 0;
  const auto [end, ec] =
      std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size()) return false;
  *value = v;
  return true;
}

std::string ElementPath(pugi::xml_node node) {
  std::string path;
  for (pugi::xml_node n = node; n && n.type() == pugi::node_element;
       n = n.parent()) {
    const std::string_view name = n.name();
    std::string step = "/" + std::string(name);
    const bool is_root = n.parent().type() == pugi::node_document;
    int position = 0;
    int count = 0;
    for (pugi::xml_node s = n.parent().child(n.name()); s;
         s = s.next_sibling(n.name())) {
      ++count;
      if (s == n) position = count;
    }
    const bool section = (name == "head" || name == "body") && count == 1;
    if (!is_root && !section) step += "[" + std::to_string(position) + "]";
    path.insert(0, step);
  }
  return path;
}

Error NodeError(ErrorCode code, std::string message, const std::string& file,
                std::string_view utf8_source, pugi::xml_node node) {
  Error e{code, std::move(message), file, 0, 0, -1, ElementPath(node)};
  ptrdiff_t offset = node.offset_debug();
  // An element's offset is that of its name; report the '<' before it.
  if (offset > 0 && node.type() == pugi::node_element) --offset;
  if (offset >= 0 && static_cast<size_t>(offset) <= utf8_source.size()) {
    LineColumnAt(utf8_source, offset, &e.line, &e.column);
  }
  return e;
}

bool HasNonWhitespaceText(pugi::xml_node node) {
  for (pugi::xml_node c = node.first_child(); c; c = c.next_sibling()) {
    if ((c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata) &&
        !TrimXmlSpace(c.value()).empty()) {
      return true;
    }
  }
  return false;
}

std::vector<std::string_view> Tokens(std::string_view text) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && IsXmlSpace(text[i])) ++i;
    const size_t start = i;
    while (i < text.size() && !IsXmlSpace(text[i])) ++i;
    if (i > start) out.push_back(text.substr(start, i - start));
  }
  return out;
}

LineIndex::LineIndex(std::string_view text) : size_(text.size()) {
  for (size_t i = text.find('\n'); i != std::string_view::npos; i = text.find('\n', i + 1)) {
    newlines_.push_back(i);
  }
}

int64_t LineIndex::LineAt(ptrdiff_t offset) const {
  const size_t end = std::min(static_cast<size_t>(std::max<ptrdiff_t>(offset, 0)), size_);
  const auto before = std::lower_bound(newlines_.begin(), newlines_.end(), end);
  return 1 + static_cast<int64_t>(before - newlines_.begin());
}

int64_t LineIndex::LineOf(pugi::xml_node node) const {
  size_t cursor = 0;
  return LineOf(node, &cursor);
}

int64_t LineIndex::LineOf(pugi::xml_node node, size_t* cursor) const {
  ptrdiff_t offset = node.offset_debug();
  if (offset > 0) --offset;
  if (offset < 0) return 0;
  const size_t end = std::min(static_cast<size_t>(offset), size_);
  size_t i = std::min(*cursor, newlines_.size());
  if (i > 0 && newlines_[i - 1] >= end) {
    i = static_cast<size_t>(std::lower_bound(newlines_.begin(), newlines_.end(), end) -
                            newlines_.begin());
  } else {
    // A few lines on, step; further, search what is left.
    const size_t near = std::min(i + 8, newlines_.size());
    while (i < near && newlines_[i] < end) ++i;
    if (i == near && i < newlines_.size() && newlines_[i] < end) {
      i = static_cast<size_t>(
          std::lower_bound(newlines_.begin() + static_cast<ptrdiff_t>(i), newlines_.end(), end) -
          newlines_.begin());
    }
  }
  *cursor = i;
  return 1 + static_cast<int64_t>(i);
}

}  // namespace pb::anvil_internal

#include "core/result.h"

#include <algorithm>

namespace pb {

std::string_view ErrorCodeName(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument: return "invalid-argument";
    case ErrorCode::kParse: return "parse";
    case ErrorCode::kIo: return "io";
    case ErrorCode::kNotFound: return "not-found";
    case ErrorCode::kUnsupported: return "unsupported";
    case ErrorCode::kOutOfRange: return "out-of-range";
    case ErrorCode::kDisconnected: return "disconnected";
    case ErrorCode::kTimeout: return "timeout";
    case ErrorCode::kCorrupt: return "corrupt";
  }
  return "unknown";
}

std::string Error::ToString() const {
  std::string out;
  if (!file.empty()) {
    out += file;
    if (line > 0) {
      out += ':' + std::to_string(line);
      if (column > 0) out += ':' + std::to_string(column);
    }
    out += ": ";
  }
  out += message;
  std::string where;
  if (!element_path.empty()) where += "element " + element_path;
  if (byte_offset >= 0 && line <= 0) {
    if (!where.empty()) where += ", ";
    where += "byte " + std::to_string(byte_offset);
  }
  if (!where.empty()) out += " (" + where + ")";
  return out;
}

Error Error::InFile(std::string path) const {
  Error copy = *this;
  copy.file = std::move(path);
  return copy;
}

void LineColumnAt(std::string_view text, int64_t byte_offset, int64_t* line,
                  int64_t* column) {
  const auto end = static_cast<size_t>(
      std::clamp<int64_t>(byte_offset, 0, static_cast<int64_t>(text.size())));
  int64_t l = 1;
  size_t line_start = 0;
  for (size_t i = 0; i < end; ++i) {
    if (text[i] == '\n') {
      ++l;
      line_start = i + 1;
    }
  }
  *line = l;
  *column = static_cast<int64_t>(end - line_start) + 1;
}

}  // namespace pb

// core/result.h: the error value every fallible posebridge function returns.
//
// No exception crosses a posebridge library boundary. A function that can fail
// on its input returns Result<T> (tl::expected<T, Error>). Programmer errors
// (a violated precondition) assert instead.
//
// An Error carries a code for callers to branch on and a message for people.
// Errors about a file add where in the file: the path, a 1-based line and
// column or a byte offset, and an element path for XML (e.g.
// "/annotation/body/track[2]/el[5]"). ToString() renders all of it on one line,
// in the "file:line:column: message" form that editors and terminals link.
//
// Thread safety: plain values; no shared state.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include <tl/expected.hpp>

namespace pb {

enum class ErrorCode {
  kInvalidArgument,  // A caller-supplied value is out of its domain.
  kParse,            // Input bytes or text are malformed.
  kIo,               // The OS refused a read or write (see message).
  kNotFound,         // A named thing (file, joint, track, element) is absent.
  kUnsupported,      // Well-formed input that this version does not handle.
  kOutOfRange,       // A value lies outside its declared range.
  kDisconnected,     // A device went away.
  kTimeout,          // Nothing arrived within the allowed time.
  kCorrupt,          // A device report or frame failed its integrity checks.
};

// Stable lower-case name of a code ("parse", "io", ...), for logs and JSON.
std::string_view ErrorCodeName(ErrorCode code);

struct Error {
  ErrorCode code = ErrorCode::kInvalidArgument;
  std::string message;

  // Where, when the error is about a file or a buffer. Empty or negative
  // values mean "not known" and are left out of ToString().
  std::string file;
  int64_t line = 0;          // 1-based
  int64_t column = 0;        // 1-based, in bytes
  int64_t byte_offset = -1;  // 0-based
  std::string element_path;  // XML element path

  // "file:line:column: message (element /a/b[2], byte 17)".
  std::string ToString() const;

  // Returns a copy with `file` set (used when a buffer parser's error is
  // reported by a function that knows the file name).
  Error InFile(std::string path) const;
};

template <typename T>
using Result = tl::expected<T, Error>;

// Shorthand for `return tl::unexpected(Error{...})`.
inline tl::unexpected<Error> Fail(ErrorCode code, std::string message) {
  return tl::unexpected(Error{code, std::move(message), {}, 0, 0, -1, {}});
}
inline tl::unexpected<Error> Fail(Error error) {
  return tl::unexpected(std::move(error));
}

// Computes the 1-based line and column of `byte_offset` in `text`.
void LineColumnAt(std::string_view text, int64_t byte_offset, int64_t* line,
                  int64_t* column);

}  // namespace pb

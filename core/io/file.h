// core/io/file.h: whole-file reads and atomic whole-file writes.
//
// WriteFileAtomic writes to a temporary file in the destination's directory
// and renames it over the destination, so a reader (or a crash) sees either
// the old file or the complete new one, never a truncated mix. An existing
// destination is left untouched when anything fails.
#pragma once

#include <string>
#include <string_view>

#include "core/result.h"

namespace pb {

Result<std::string> ReadFile(const std::string& path);
Result<void> WriteFileAtomic(const std::string& path, std::string_view bytes);

}  // namespace pb

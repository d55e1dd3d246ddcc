#include "core/io/file.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

namespace pb {

Result<std::string> ReadFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    return Fail(Error{ErrorCode::kIo, "is a directory", path, 0, 0, -1, {}});
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const bool missing = !std::filesystem::exists(path, ec);
    return Fail(Error{missing ? ErrorCode::kNotFound : ErrorCode::kIo,
                      missing ? "no such file" : std::string("cannot open: ") +
                                                     std::strerror(errno),
                      path, 0, 0, -1, {}});
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) {
    return Fail(Error{ErrorCode::kIo, "read failed", path, 0, 0, -1, {}});
  }
  return std::move(ss).str();
}

Result<void> WriteFileAtomic(const std::string& path, std::string_view bytes) {
  namespace fs = std::filesystem;
  const fs::path dest(path);
  fs::path dir = dest.parent_path();
  if (dir.empty()) dir = ".";
  std::random_device rd;
  const fs::path tmp =
      dir / ("." + dest.filename().string() + ".tmp" + std::to_string(rd()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      return Fail(Error{ErrorCode::kIo,
                        std::string("cannot create a file in ") + dir.string() +
                            ": " + std::strerror(errno),
                        path, 0, 0, -1, {}});
    }
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      return Fail(Error{ErrorCode::kIo, "write failed (disk full?)", path, 0, 0,
                        -1, {}});
    }
  }
  std::error_code ec;
  fs::rename(tmp, dest, ec);
  if (ec) {
    fs::remove(tmp, ec);
    return Fail(Error{ErrorCode::kIo, "cannot replace file: " + ec.message(),
                      path, 0, 0, -1, {}});
  }
  return {};
}

}  // namespace pb

// tests/helpers/collada_files.h: the COLLADA files of ../shared/data/collada.
//
// SharedColladaFiles() lists them relative to that folder, sorted, for the
// conformance tests that walk every file (each calls PB_REQUIRE_SHARED_DATA
// first). `with_zae` adds the .zae archives to the .dae documents.
#pragma once

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/helpers/test_data.h"

namespace pb::testing {

inline std::vector<std::string> SharedColladaFiles(bool with_zae = true) {
  std::vector<std::string> files;
  const std::filesystem::path dir = SharedDataPath("collada");
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext == ".dae" || (with_zae && ext == ".zae")) {
      files.push_back(std::filesystem::relative(e.path(), dir).generic_string());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace pb::testing

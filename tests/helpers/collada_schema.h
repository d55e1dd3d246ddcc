// tests/helpers/collada_schema.h: validation of a COLLADA document against
// the official schema with xmllint, offline through the OASIS catalog in
// ../shared/data/collada/schema (see its SOURCES.md).
//
// Tests call PB_REQUIRE_COLLADA_SCHEMA() first: it skips with a message when
// xmllint or the shared schemas are missing.
#pragma once

#include <cstdlib>
#include <string>

#include "core/io/file.h"
#include "tests/helpers/test_data.h"

namespace pb::testing {

// "1.4.1" or "1.5". Empty when `dae` is valid, else xmllint's output (kept
// in `log`).
inline std::string ColladaSchemaErrors(const std::string& dae, const std::string& log,
                                       const std::string& version = "1.4.1") {
  const std::string schema_dir = SharedDataPath("collada/schema");
  const std::string xsd = version == "1.5" ? "collada_schema_1_5.xsd" : "collada_schema_1_4_1.xsd";
  const std::string command = "XML_CATALOG_FILES='" + schema_dir +
                              "/catalog.xml' xmllint --nonet --noout --schema '" + schema_dir +
                              "/" + xsd + "' '" + dae + "' > '" + log + "' 2>&1";
  const int rc = std::system(command.c_str());
  if (rc == 0) return "";
  return "exit " + std::to_string(rc) + ":\n" + ReadFile(log).value_or("");
}

}  // namespace pb::testing

#define PB_REQUIRE_COLLADA_SCHEMA()                                                  \
  do {                                                                               \
    if (::pb::testing::FindOnPath("xmllint").empty()) {                              \
      GTEST_SKIP() << "xmllint not on PATH (apt install libxml2-utils): "            \
                      "schema validation skipped";                                   \
    }                                                                                \
    PB_REQUIRE_SHARED_DATA("collada/schema/collada_schema_1_5.xsd");                 \
    PB_REQUIRE_SHARED_DATA("collada/schema/collada_schema_1_4_1.xsd");               \
    PB_REQUIRE_SHARED_DATA("collada/schema/catalog.xml");                            \
  } while (0)

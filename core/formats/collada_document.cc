#include "core/formats/collada_document.h"

#include <utility>

#include "core/formats/internal/collada_common.h"
#include "core/io/file.h"

namespace pb {

ColladaDocument::ColladaDocument(std::unique_ptr<collada_internal::ParsedDocument> parsed)
    : parsed_(std::move(parsed)) {}
ColladaDocument::ColladaDocument(ColladaDocument&&) noexcept = default;
ColladaDocument& ColladaDocument::operator=(ColladaDocument&&) noexcept = default;
ColladaDocument::~ColladaDocument() = default;

Result<ColladaDocument> ColladaDocument::Parse(std::string text, std::string file_for_errors) {
  auto parsed = std::make_unique<collada_internal::ParsedDocument>();
  parsed->file = std::move(file_for_errors);
  parsed->storage = std::move(text);
  if (auto r = collada_internal::ParseDocument(parsed->storage, parsed.get()); !r) {
    return Fail(r.error());
  }
  return ColladaDocument(std::move(parsed));
}

Result<ColladaDocument> ColladaDocument::Load(const std::string& path) {
  auto bytes = ReadFile(path);
  if (!bytes) return Fail(bytes.error());
  return Parse(std::move(bytes).value(), path);
}

const std::string& ColladaDocument::file() const { return parsed_->file; }
const std::string& ColladaDocument::version() const { return parsed_->header.version; }

}  // namespace pb

// core/formats/collada_document.h: a COLLADA document parsed once.
//
// ReadColladaSkeleton, ReadColladaAnimations and ReadColladaGeometry each
// take bytes and parse them. A caller that wants more than one of them
// (a skeleton and its animations, a figure and its meshes) parses once
// into a ColladaDocument and hands that to each reader: the XML parse, the
// <asset> header and the id index are shared, and the results are the same
// as from the bytes, errors and notes included.
//
//   auto doc = ColladaDocument::Load("walk.dae");
//   if (!doc) return Fail(doc.error());
//   auto skeleton = ReadColladaSkeleton(*doc);
//   auto animations = ReadColladaAnimations(*doc);
//
// Errors of Parse/Load are those every reader gives for the same bytes:
// malformed XML (with line and column), a root that is not <COLLADA>, an
// unsupported version, a bad <unit> or <up_axis>, a .zae archive
// (kUnsupported; the CLI extracts the document, core reads no zip).
//
// Ownership: the document owns its text and its parse; a moved-from
// document holds neither and may only be assigned to or destroyed. Thread
// safety: a const document may be read by several readers on several
// threads at once.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "core/result.h"

namespace pb {

namespace collada_internal {
struct ParsedDocument;
}  // namespace collada_internal

class ColladaDocument {
 public:
  // Parses `text` (UTF-8, or UTF-16 with a BOM), which the document keeps:
  // move a buffer in to avoid the copy. `file_for_errors` goes into errors
  // and notes only.
  static Result<ColladaDocument> Parse(std::string text, std::string file_for_errors);
  // ReadFile(path), then Parse.
  static Result<ColladaDocument> Load(const std::string& path);

  ColladaDocument(ColladaDocument&&) noexcept;
  ColladaDocument& operator=(ColladaDocument&&) noexcept;
  ~ColladaDocument();

  const std::string& file() const;
  // "1.4.1" or "1.5.0", from the root element's namespace.
  const std::string& version() const;

  // For the readers (core/formats); not for callers.
  const collada_internal::ParsedDocument& parsed() const { return *parsed_; }

 private:
  explicit ColladaDocument(std::unique_ptr<collada_internal::ParsedDocument> parsed);
  std::unique_ptr<collada_internal::ParsedDocument> parsed_;
};

}  // namespace pb

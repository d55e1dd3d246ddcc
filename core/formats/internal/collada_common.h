// core/formats/internal/collada_common.h: what the COLLADA skeleton reader
// (collada_reader.cc), the animation reader (collada_animation.cc) and the
// geometry reader (collada_geometry.cc) share.
// Private to core/formats; not a public header.
//
// Loading (zip check, UTF-8/UTF-16 decoding, the <COLLADA> root), the
// <asset> header (version, <unit>, <up_axis>), element helpers that ignore
// namespace prefixes, number lists, and the matrices of the six transform
// elements. Messages are the ones users see; keep them stable.
//
// Thread safety: pure functions (LineIndex is a plain value); a const
// ParsedDocument may be read from several threads (its line index and its
// node trees are built once each, under std::call_once).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <pugixml.hpp>
#include <tl/expected.hpp>

#include "core/formats/collada_reader.h"
#include "core/formats/internal/anvil_xml.h"
#include "core/math/quat.h"
#include "core/math/transform.h"
#include "core/result.h"

namespace pb::collada_internal {

using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;

inline constexpr std::string_view kNamespace141 =
    "http://www.collada.org/2005/11/COLLADASchema";
inline constexpr std::string_view kNamespace150 =
    "http://www.collada.org/2008/03/COLLADASchema";

// The element name without a namespace prefix ("collada:node" -> "node").
std::string_view LocalName(pugi::xml_node node);
bool Is(pugi::xml_node node, std::string_view local_name);
// The first child element with that local name (or a null node).
pugi::xml_node Child(pugi::xml_node parent, std::string_view local_name);
// The text of an element (pcdata and CDATA children, concatenated).
std::string Text(pugi::xml_node node);
// Text(node) without a copy when the element has a single text child (the
// usual case, and the large <float_array>s); else the concatenation is
// built in *storage and viewed. Valid while the document and *storage live.
std::string_view TextView(pugi::xml_node node, std::string* storage);
// Whitespace-separated tokens: anvil_internal::Tokens.
using anvil_internal::Tokens;
std::string Attr(pugi::xml_node node, const char* name);
// The same as a view into the document (no copy).
inline std::string_view AttrView(pugi::xml_node node, const char* name) {
  return node.attribute(name).value();
}
// A <node>'s naming attributes, read in one pass over its attributes: each
// is the first attribute so named, as Attr finds it ("" when absent). Views
// into the document.
struct NodeNames {
  std::string_view id, sid, name, type;
};
NodeNames NamesOf(pugi::xml_node node);
// One number of a COLLADA list: finite, an optional leading '+'.
bool ParseNumber(std::string_view token, double* value);

// A whole number list in one pass: every token of `text` (as Tokens()
// splits it) read as ParseNumber() reads it, without a vector of tokens.
// A token that is not a number is NaN in `values` (ParseNumber never
// gives NaN) and listed in `bad`, in order; callers that need only some of
// the tokens decide which failures count (FirstBad).
struct NumberList {
  std::vector<double> values;  // one per token
  std::vector<std::string_view> bad;
};
// `expected` (e.g. a float_array's count attribute) only reserves room, at
// most one number per two bytes of text; the count read is what the text
// holds.
void ReadNumberList(std::string_view text, NumberList* out, size_t expected = 0);
// The first token of [first, first + count) that is not a number, or
// nullopt when all are. The range must lie within list.values.
std::optional<std::string_view> FirstBad(const NumberList& list, size_t first, size_t count);

Mat4 Translation(const Vec3& t);
Mat4 Linear(const Mat3& l);
// 16 values of COLLADA's row-major matrix text.
Mat4 RowMajor4x4(const double* v);
// The nearest rotation to `linear` (polar decomposition by SVD); for a
// mirroring matrix, after flipping the axis of the smallest singular value.
Mat3 NearestRotation(const Mat3& linear);
// A canonical unit quaternion of a rotation matrix.
Quat ToQuat(const Mat3& rotation);

// Rigid rest transforms of joints from their model-space world matrices
// (parents before children; parent -1 for a root): each joint's rotation is
// the nearest rotation to its world linear part; a root's rest is its world
// place, a child's is relative to its parent's rigid frame. The caller
// checks the results are finite.
std::vector<Transform> RigidRests(const std::vector<Mat4>& world,
                                  const std::vector<int>& parent);

// How many numbers a transform element holds (translate 3, rotate 4,
// scale 3, matrix 16, lookat 9, skew 7); 0 for any other element name.
size_t TransformValueCount(std::string_view element_name);
bool IsTransformElement(pugi::xml_node e);
// The matrix of a transform element from its TransformValueCount() values
// (rotate and skew angles in degrees). The error is the message alone
// (e.g. "<rotate> has a zero axis"); the caller adds where.
tl::expected<Mat4, std::string> TransformMatrix(std::string_view element_name,
                                                const double* values);

// Where a node is, for errors (see anvil_internal::NodeError).
Error At(ErrorCode code, std::string message, const std::string& file,
         std::string_view utf8, pugi::xml_node node);

// The numbers of an element's text: exactly `expected` of them (any count
// when 0), all finite. Errors (kParse, at the element) read as the skeleton
// reader's: "<rotate> needs 4 numbers, has 3", "<p>: \"x\" is not a finite
// number".
Result<std::vector<double>> ElementNumbers(pugi::xml_node node, size_t expected,
                                           const std::string& file, std::string_view utf8);
// One transform element as a matrix (document units; identity for an
// element that is not a transform). Located kParse errors.
Result<Mat4> ElementTransform(pugi::xml_node element, const std::string& file,
                              std::string_view utf8);

// A <node>'s local matrix: its transform elements multiplied in document
// order (document units and axes, column vectors).
Result<Mat4> NodeLocalMatrix(pugi::xml_node node, const std::string& file,
                             std::string_view utf8);

// Decodes `bytes` to UTF-8 (*utf8: a view of `bytes` when they are UTF-8
// already, else of the decoded text in *storage), parses it into `*doc` and
// checks that the root is <COLLADA>. A zip archive (.zae) is kUnsupported.
Result<void> LoadDocument(std::string_view bytes, const std::string& file,
                          pugi::xml_document* doc, std::string* storage,
                          std::string_view* utf8);

struct Header {
  std::string version;            // "1.4.1" or "1.5.0"
  std::string version_attribute;  // as written
  double unit_m = 1.0;
  ColladaUpAxis up_axis = ColladaUpAxis::kY;
  Mat4 document_to_model = Mat4::Identity();
};
// The root's namespace and version, <asset><unit meter> and <up_axis>.
// Notes (version mismatches) are appended to `notes`.
Result<Header> ReadHeader(pugi::xml_node root, const std::string& file,
                          std::string_view utf8, std::vector<std::string>* notes);

// Elements by id attribute: one open-addressing table (linear probing, at
// most half full), so a document's hundreds of ids cost no allocation each.
// The keys view the document's attribute values: valid while the document
// lives.
class IdIndex {
 public:
  // Adds `node` under `id` unless the id is empty or taken (the first wins).
  void Add(std::string_view id, pugi::xml_node node);
  // The element with `id`, or a null node.
  pugi::xml_node Find(std::string_view id) const;
  size_t size() const { return size_; }

 private:
  struct Entry {
    const char* id = nullptr;  // nullptr: free
    size_t length = 0;
    size_t hash = 0;
    pugi::xml_node node;
  };
  void Grow();
  std::vector<Entry> entries_;  // a power of two long, or empty
  size_t size_ = 0;
};

// Every element with an id attribute, first one wins (iterative: deep
// documents do not overflow the stack).
IdIndex IndexIds(pugi::xml_node root);

// The element a "#id" URL names in `ids` (IndexIds), or a null node for a
// URL that is not a local "#id" or names nothing.
pugi::xml_node ByUrl(const IdIndex& ids,
                     std::string_view url);

// The <visual_scene> that <scene><instance_visual_scene url> names, or the
// first of <library_visual_scenes> when there is no instance (*instanced is
// then false); a null node when the document has none. A url naming no
// <visual_scene> is a located kParse error.
Result<pugi::xml_node> InstancedVisualScene(
    pugi::xml_node root, const IdIndex& ids,
    const std::string& file, std::string_view utf8, bool* instanced);

// LineIndex (1-based lines of offsets and nodes) is anvil_internal::LineIndex.
using anvil_internal::LineIndex;

// The node trees of a document, read once for every reader: each <node>
// child of a <visual_scene> in <library_visual_scenes> and of
// <library_nodes>, and their <node> children, down, in document order, each
// with the numbers of its transform elements. The animation reader's
// ColladaAnimations::nodes are these nodes; the skeleton and geometry
// readers multiply their numbers into local matrices (TreeNodeLocal)
// instead of reading each node's text again.
//
// A node whose elements do not all read (a wrong count of numbers, a number
// that is not finite, more numbers than an int counts) keeps the elements
// before the bad one and what was wrong, which a reader gives when it
// reaches that node (TreeNodeError): building the table never fails, and
// locating an error (its line and element path) is paid for only when a
// reader reports it, not for every broken node of a hostile document.
struct NodeTrees {
  struct Problem {
    ErrorCode code = ErrorCode::kParse;
    std::string message;
    pugi::xml_node at;  // the element (or node) the error is located at
  };
  struct Node {
    pugi::xml_node xml;
    int parent = -1;  // the enclosing <node>'s index, -1 at a tree's top
    bool in_visual_scene = false;
    size_t first_element = 0;  // into `elements`
    size_t element_count = 0;  // the elements that read
    std::optional<Problem> problem;
  };
  struct Element {
    pugi::xml_node xml;
    std::string_view kind;  // its local name (a view into the document)
    size_t first_value = 0;  // into `values`
    size_t count = 0;        // TransformValueCount(kind)
  };
  std::vector<Node> nodes;
  std::vector<Element> elements;
  std::vector<double> values;
  std::unordered_map<const void*, int> index;  // <node> element -> node

  // The node of a <node> element, -1 for one outside the trees.
  int Find(pugi::xml_node node) const;
};

// A document parsed once for every reader (ColladaDocument holds one; the
// one-call Read* functions make a private one that views their bytes):
// LoadDocument, ReadHeader and IndexIds, in that order, with their errors.
// Not movable: the readers keep pointers into `doc`.
struct ParsedDocument {
  ParsedDocument() = default;
  ParsedDocument(const ParsedDocument&) = delete;
  ParsedDocument& operator=(const ParsedDocument&) = delete;

  std::string file;           // for errors and notes
  std::string storage;        // owned text, or the UTF-8 decoding of UTF-16
  std::string_view utf8;      // the document as UTF-8 (bytes or storage)
  pugi::xml_document doc;
  pugi::xml_node root;        // <COLLADA>
  Header header;
  std::vector<std::string> header_notes;  // ReadHeader's notes
  IdIndex ids;  // IndexIds(root)

  // The line index of utf8, built on first use (safe from several threads).
  const LineIndex& lines() const;
  // The node trees of root, read on first use (safe from several threads).
  const NodeTrees& node_trees() const;

 private:
  mutable std::once_flag lines_once_;
  mutable std::optional<LineIndex> lines_;
  mutable std::once_flag trees_once_;
  mutable std::unique_ptr<NodeTrees> trees_;
};

// The located error of a tree node whose elements do not all read.
Error TreeNodeError(const ParsedDocument& doc, const NodeTrees::Problem& problem);

// A <node>'s local matrix, as NodeLocalMatrix gives it (errors included),
// from the document's node trees; a node outside them (which only an
// <instance_node> against the schema reaches) is read from its text.
Result<Mat4> TreeNodeLocal(const ParsedDocument& doc, pugi::xml_node node);

// Parses `bytes` into *out (whose `file` is set): out->utf8 views `bytes`
// when they are UTF-8, so they must outlive *out (pass out->storage to
// parse owned text).
Result<void> ParseDocument(std::string_view bytes, ParsedDocument* out);

}  // namespace pb::collada_internal

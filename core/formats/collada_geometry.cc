#include "core/formats/collada_geometry.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <pugixml.hpp>

#include "core/formats/internal/anvil_xml.h"
#include "core/formats/internal/collada_common.h"
#include "core/io/file.h"

namespace pb {
namespace {

namespace ax = anvil_internal;
using namespace collada_internal;  // NOLINT: the shared COLLADA helpers

// As the skeleton reader: controllers may wrap controllers.
constexpr int kMaxControllerChain = 16;
// Index values and offsets stay below this (they index vectors as uint32).
constexpr int64_t kMaxIndexValue = int64_t{1} << 31;

// A <source> read through its accessor: `count` entries of `width` numbers
// (the named params, or all params when none has a name), entry-major.
struct Source {
  std::string id;
  size_t count = 0;
  size_t width = 0;
  std::vector<double> values;
  const double* Entry(size_t i) const { return values.data() + i * width; }
};

// A <vertices> element: POSITION entries, and NORMAL when per position.
struct Vertices {
  const Source* positions = nullptr;
  const Source* normals = nullptr;
  pugi::xml_node node;
};

// A geometry read once, in document units and axes; placed per instance.
struct LocalMesh {
  std::string id, name;
  std::vector<Vec3> positions;
  std::vector<Vec3> normals;  // one per vertex when has_normals
  bool has_normals = false;
  bool some_without_normals = false;
  std::vector<uint32_t> source_vertices;
  std::vector<uint32_t> triangles;
  std::vector<ColladaPrimitiveGroup> groups;
  const void* vertices = nullptr;  // the <vertices> element
  size_t vertex_entries = 0;       // its POSITION count
  // (vertex index, normal source, normal index) -> output vertex.
  struct Corner {
    uint32_t vertex = 0;
    const void* normals = nullptr;
    int64_t normal = -1;
    bool operator==(const Corner&) const = default;
  };
  struct CornerHash {
    size_t operator()(const Corner& c) const {
      const auto n = static_cast<uint64_t>(c.normal + 1);
      return std::hash<uint64_t>()((static_cast<uint64_t>(c.vertex) << 32) ^ n) ^
             std::hash<const void*>()(c.normals);
    }
  };
  std::unordered_map<Corner, uint32_t, CornerHash> corners;
};

// The matrix that maps normals under the linear part of `m`: the cofactor
// matrix, with the determinant's sign (= inverse transpose times |det|),
// so that a singular transform gives zero normals, not NaN.
Mat3 NormalMatrix(const Mat4& m) {
  const Mat3 l = m.topLeftCorner<3, 3>();
  Mat3 cof;
  cof.col(0) = l.col(1).cross(l.col(2));
  cof.col(1) = l.col(2).cross(l.col(0));
  cof.col(2) = l.col(0).cross(l.col(1));
  return l.determinant() < 0.0 ? Mat3(-cof) : cof;
}

Vec3 UnitOrZero(const Vec3& v) {
  const double n = v.norm();
  return n > 0.0 && std::isfinite(n) ? Vec3(v / n) : Vec3(Vec3::Zero());
}

class GeometryReader {
 public:
  GeometryReader(const ParsedDocument& doc, const ColladaSkeleton& skeleton,
                 const ColladaGeometryOptions& options)
      : doc_(doc), file_(doc.file), utf8_(doc.utf8), ids_(doc.ids), skeleton_(skeleton),
        options_(options) {}

  Result<ColladaGeometry> Run();

 private:
  Error At(ErrorCode code, std::string message, pugi::xml_node node) const {
    return ax::NodeError(code, std::move(message), file_, utf8_, node);
  }
  void Note(std::string note) { out_.notes.push_back(std::move(note)); }
  int64_t LineOf(pugi::xml_node node) const { return doc_.lines().LineOf(node); }

  Result<int64_t> InputOffset(pugi::xml_node input) const;
  Result<void> CountIndices(size_t n, pugi::xml_node node);
  Result<std::vector<int64_t>> Indices(pugi::xml_node node, int64_t lowest);
  Result<const Source*> ReadSource(pugi::xml_node input, size_t min_width);
  Result<Vertices> ReadVertices(pugi::xml_node input);
  Result<const LocalMesh*> ReadGeometry(pugi::xml_node geometry);
  Result<void> ReadPrimitive(pugi::xml_node prim, LocalMesh* mesh);

  Result<void> Walk(pugi::xml_node node, const Mat4& parent_world, int depth, int joint);
  Result<void> PlaceGeometry(pugi::xml_node instance, pugi::xml_node node,
                             const Mat4& world, int joint);
  Result<void> PlaceController(pugi::xml_node instance, pugi::xml_node node);
  Result<void> ReadWeights(pugi::xml_node skin, const LocalMesh& local, size_t entries,
                           const ColladaSkin* matched, ColladaMesh* mesh);
  Result<void> Emit(const LocalMesh& local, pugi::xml_node instance, pugi::xml_node node,
                    const Mat4& transform, ColladaMesh mesh);

  const ParsedDocument& doc_;
  const std::string& file_;
  std::string_view utf8_;  // the document as UTF-8
  const IdIndex& ids_;
  const ColladaSkeleton& skeleton_;
  ColladaGeometryOptions options_;
  ColladaGeometry out_;
  std::unordered_map<const void*, std::unique_ptr<Source>> sources_;
  std::unordered_map<const void*, std::unique_ptr<LocalMesh>> meshes_;
  // Scene node index -> joint index of skeleton_.
  std::unordered_map<int, int> joint_of_scene_;
  int scene_count_ = 0;
  size_t next_skin_ = 0;
  std::vector<const void*> path_;
  int64_t indices_ = 0;
  int64_t vertices_ = 0;
  int64_t triangles_ = 0;
  int64_t groups_ = 0;
  // <ph> elements skipped so far (a note per geometry tells the count).
  int64_t holes_ = 0;
};

Result<void> GeometryReader::CountIndices(size_t n, pugi::xml_node node) {
  indices_ += static_cast<int64_t>(n);
  if (indices_ > options_.max_indices) {
    return Fail(At(ErrorCode::kUnsupported,
                   "the document's meshes and skins have more than " +
                       std::to_string(options_.max_indices) + " index numbers in all",
                   node));
  }
  return {};
}

// The offset attribute of a primitive's or vertex_weights' <input>, which
// COLLADA requires there.
Result<int64_t> GeometryReader::InputOffset(pugi::xml_node input) const {
  const std::string text(ax::TrimXmlSpace(Attr(input, "offset")));
  if (text.empty()) {
    return Fail(At(ErrorCode::kParse,
                   "<input semantic=\"" + Attr(input, "semantic") +
                       "\"> has no offset (a shared input needs one)",
                   input));
  }
  double offset = 0.0;
  if (!ParseNumber(text, &offset) || offset != std::floor(offset) || offset < 0 ||
      offset >= 1e6) {
    return Fail(At(ErrorCode::kParse,
                   "<input offset=\"" + text + "\"> is not a whole number from 0 to 999999",
                   input));
  }
  return static_cast<int64_t>(offset);
}

// Whole numbers of an index list, each in [lowest, 2^31). Plain integers
// (what every exporter writes) are read as integers; any other token is
// read as a COLLADA number and must be whole ("3.0", "+3" and "3e0" are 3),
// so the list means what it meant when every token was a double.
Result<std::vector<int64_t>> GeometryReader::Indices(pugi::xml_node node, int64_t lowest) {
  std::string storage;
  const std::string_view text = TextView(node, &storage);
  std::vector<int64_t> out;
  const char* p = text.data();
  const char* const end = p + text.size();
  const auto is_digit = [](char c) { return static_cast<unsigned>(c - '0') < 10; };
  // The first token that is not an index, as shown in the error; the
  // tokens after it are only counted, so that the limit on indices is
  // checked first, as for a list of good ones.
  std::string bad;
  size_t bad_number = 0, tokens = 0;
  while (p != end) {
    if (ax::IsXmlSpace(*p)) {
      ++p;
      continue;
    }
    const char* const start = p;
    while (p != end && !ax::IsXmlSpace(*p)) ++p;
    ++tokens;
    if (!bad.empty()) continue;
    const std::string_view token(start, static_cast<size_t>(p - start));
    // [-]D{1,10}: exact in an int64_t.
    const size_t sign = token[0] == '-' ? 1 : 0;
    int64_t v = 0;
    bool plain = token.size() > sign && token.size() - sign <= 10;
    for (size_t k = sign; plain && k < token.size(); ++k) {
      plain = is_digit(token[k]);
      if (plain) v = 10 * v + (token[k] - '0');
    }
    if (plain) {
      if (sign != 0) v = -v;
      if (v >= lowest && v < kMaxIndexValue) {
        out.push_back(v);
        continue;
      }
      bad = std::to_string(v);
    } else {
      double d = 0.0;
      if (!ParseNumber(token, &d)) {
        bad = std::string(token);
      } else if (d != std::floor(d) || d < static_cast<double>(lowest) ||
                 d >= static_cast<double>(kMaxIndexValue)) {
        char shown[64];
        std::snprintf(shown, sizeof shown, "%.17g", d);
        bad = shown;
      } else {
        out.push_back(static_cast<int64_t>(d));
        continue;
      }
    }
    bad_number = tokens;
  }
  if (auto counted = CountIndices(tokens, node); !counted) return Fail(counted.error());
  if (!bad.empty()) {
    return Fail(At(ErrorCode::kParse,
                   "<" + std::string(LocalName(node)) + ">: number " +
                       std::to_string(bad_number) + " (\"" + bad +
                       "\") is not an index (a whole number from " + std::to_string(lowest) +
                       ")",
                   node));
  }
  return out;
}

// The <source> an <input source="#id"> names, read through its accessor.
Result<const Source*> GeometryReader::ReadSource(pugi::xml_node input, size_t min_width) {
  const std::string url = Attr(input, "source");
  const pugi::xml_node node = ByUrl(ids_, url);
  if (!Is(node, "source")) {
    return Fail(At(ErrorCode::kParse,
                   "<input semantic=\"" + Attr(input, "semantic") + "\" source=\"" + url +
                       "\"> names no <source>",
                   input));
  }
  if (const auto it = sources_.find(node.internal_object()); it != sources_.end()) {
    if (it->second->width < min_width) {
      return Fail(At(ErrorCode::kParse,
                     "source '" + it->second->id + "' has " +
                         std::to_string(it->second->width) + " values per entry; " +
                         Attr(input, "semantic") + " needs " + std::to_string(min_width),
                     node));
    }
    return it->second.get();
  }
  auto s = std::make_unique<Source>();
  s->id = Attr(node, "id");
  const pugi::xml_node accessor = Child(Child(node, "technique_common"), "accessor");
  if (!accessor) {
    return Fail(At(ErrorCode::kParse,
                   "source '" + s->id + "' has no <technique_common><accessor>", node));
  }
  const std::string array_url = Attr(accessor, "source");
  pugi::xml_node array = ByUrl(ids_, array_url);
  if (!Is(array, "float_array")) {
    return Fail(At(ErrorCode::kParse,
                   "<accessor source=\"" + array_url + "\"> names no <float_array>",
                   accessor));
  }
  auto whole = [&](const char* name, int64_t fallback, int64_t* value) -> Result<void> {
    const std::string text(ax::TrimXmlSpace(Attr(accessor, name)));
    if (text.empty()) {
      *value = fallback;
      return {};
    }
    double v = 0.0;
    if (!ParseNumber(text, &v) || v != std::floor(v) || v < 0 ||
        v >= static_cast<double>(kMaxIndexValue)) {
      return Fail(At(ErrorCode::kParse,
                     std::string("<accessor ") + name + "=\"" + text +
                         "\"> is not a whole number from 0",
                     accessor));
    }
    *value = static_cast<int64_t>(v);
    return {};
  };
  int64_t count = 0, stride = 1, offset = 0;
  for (auto r : {whole("count", -1, &count), whole("stride", 1, &stride),
                 whole("offset", 0, &offset)}) {
    if (!r) return Fail(r.error());
  }
  if (count < 0) {
    return Fail(At(ErrorCode::kParse, "<accessor> has no count", accessor));
  }
  if (stride < 1) {
    return Fail(At(ErrorCode::kParse, "<accessor stride=\"0\">: the stride must be 1 or more",
                   accessor));
  }
  // Which numbers of an entry: the named params' places.
  std::vector<size_t> picked;
  size_t params = 0;
  for (pugi::xml_node p = accessor.first_child(); p; p = p.next_sibling()) {
    if (!Is(p, "param")) continue;
    if (!Attr(p, "name").empty()) picked.push_back(params);
    ++params;
  }
  if (picked.empty()) {
    for (size_t i = 0; i < params; ++i) picked.push_back(i);
  }
  if (params == 0) {
    for (size_t i = 0; i < static_cast<size_t>(stride); ++i) picked.push_back(i);
  }
  if (params > static_cast<size_t>(stride)) {
    return Fail(At(ErrorCode::kParse,
                   "<accessor> has " + std::to_string(params) + " params but stride " +
                       std::to_string(stride),
                   accessor));
  }
  if (picked.size() < min_width) {
    return Fail(At(ErrorCode::kParse,
                   "source '" + s->id + "' has " + std::to_string(picked.size()) +
                       " values per entry; " + Attr(input, "semantic") + " needs " +
                       std::to_string(min_width),
                   accessor));
  }
  auto numbers = ElementNumbers(array, 0, file_, utf8_);
  if (!numbers) return Fail(numbers.error());
  const std::vector<double>& v = *numbers;
  if (count > 0 &&
      static_cast<double>(offset) + static_cast<double>(count - 1) * static_cast<double>(stride) +
              static_cast<double>(picked.back()) >= static_cast<double>(v.size())) {
    return Fail(At(ErrorCode::kParse,
                   "<accessor count=\"" + std::to_string(count) + "\" stride=\"" +
                       std::to_string(stride) + "\" offset=\"" + std::to_string(offset) +
                       "\"> reaches past the end of its array (" + std::to_string(v.size()) +
                       " numbers)",
                   accessor));
  }
  s->count = static_cast<size_t>(count);
  s->width = picked.size();
  s->values.reserve(s->count * s->width);
  for (size_t i = 0; i < s->count; ++i) {
    const size_t base = static_cast<size_t>(offset) + i * static_cast<size_t>(stride);
    for (size_t k : picked) s->values.push_back(v[base + k]);
  }
  const Source* result = s.get();
  sources_.emplace(node.internal_object(), std::move(s));
  return result;
}

Result<Vertices> GeometryReader::ReadVertices(pugi::xml_node input) {
  const std::string url = Attr(input, "source");
  const pugi::xml_node node = ByUrl(ids_, url);
  if (!Is(node, "vertices")) {
    return Fail(At(ErrorCode::kParse,
                   "<input semantic=\"VERTEX\" source=\"" + url + "\"> names no <vertices>",
                   input));
  }
  Vertices out;
  out.node = node;
  for (pugi::xml_node in = node.first_child(); in; in = in.next_sibling()) {
    if (!Is(in, "input")) continue;
    const std::string semantic = Attr(in, "semantic");
    if (semantic == "POSITION" && !out.positions) {
      auto s = ReadSource(in, 3);
      if (!s) return Fail(s.error());
      out.positions = *s;
    } else if (semantic == "NORMAL" && !out.normals) {
      auto s = ReadSource(in, 3);
      if (!s) return Fail(s.error());
      out.normals = *s;
    }
  }
  if (!out.positions) {
    return Fail(At(ErrorCode::kParse, "<vertices> has no <input semantic=\"POSITION\">", node));
  }
  if (out.normals && out.normals->count < out.positions->count) {
    return Fail(At(ErrorCode::kParse,
                   "<vertices>: the NORMAL source has " + std::to_string(out.normals->count) +
                       " entries for " + std::to_string(out.positions->count) + " positions",
                   node));
  }
  return out;
}

Result<void> GeometryReader::ReadPrimitive(pugi::xml_node prim, LocalMesh* mesh) {
  const std::string kind(LocalName(prim));
  // Inputs and the index stride.
  int64_t stride = 1;
  int64_t vertex_offset = -1, normal_offset = -1;
  pugi::xml_node vertex_input, normal_input;
  for (pugi::xml_node in = prim.first_child(); in; in = in.next_sibling()) {
    if (!Is(in, "input")) continue;
    auto offset = InputOffset(in);
    if (!offset) return Fail(offset.error());
    const int64_t o = *offset;
    stride = std::max(stride, o + 1);
    const std::string semantic = Attr(in, "semantic");
    if (semantic == "VERTEX" && !vertex_input) {
      vertex_input = in;
      vertex_offset = o;
    } else if (semantic == "NORMAL" && !normal_input) {
      normal_input = in;
      normal_offset = o;
    }
  }
  if (!vertex_input) {
    return Fail(At(ErrorCode::kParse,
                   "<" + kind + "> has no <input semantic=\"VERTEX\">", prim));
  }
  auto vertices = ReadVertices(vertex_input);
  if (!vertices) return Fail(vertices.error());
  // COLLADA gives a mesh one <vertices>; vertex indices (and skin
  // weights) refer to it.
  if (mesh->vertices == nullptr) {
    mesh->vertices = vertices->node.internal_object();
    mesh->vertex_entries = vertices->positions->count;
  } else if (mesh->vertices != vertices->node.internal_object()) {
    return Fail(At(ErrorCode::kParse,
                   "<" + kind + "> uses the <vertices> '" + Attr(vertices->node, "id") +
                       "'; the mesh's first primitive used another one",
                   vertex_input));
  }
  const Source* normals = nullptr;
  if (normal_input) {
    auto s = ReadSource(normal_input, 3);
    if (!s) return Fail(s.error());
    normals = *s;
  }
  const bool per_vertex_normals = !normals && vertices->normals;
  const bool with_normals = normals || per_vertex_normals;
  if (with_normals && !mesh->has_normals) {
    mesh->has_normals = true;
    mesh->normals.assign(mesh->positions.size(), Vec3::Zero());
    if (!mesh->positions.empty()) mesh->some_without_normals = true;
  } else if (!with_normals && mesh->has_normals) {
    mesh->some_without_normals = true;
  }

  ColladaPrimitiveGroup group;
  group.element = kind;
  group.material = Attr(prim, "material");
  group.first_triangle = static_cast<int64_t>(mesh->triangles.size() / 3);
  group.line = LineOf(prim);
  const auto s = static_cast<size_t>(stride);

  // The output vertex of corner c of an index list.
  auto corner = [&](const std::vector<int64_t>& p, size_t c,
                    pugi::xml_node where) -> Result<uint32_t> {
    const int64_t v = p[c * s + static_cast<size_t>(vertex_offset)];
    if (static_cast<uint64_t>(v) >= mesh->vertex_entries) {
      return Fail(At(ErrorCode::kParse,
                     "<p>: VERTEX index " + std::to_string(v) + " (number " +
                         std::to_string(c * s + static_cast<size_t>(vertex_offset) + 1) +
                         ") is out of range: <vertices> has " +
                         std::to_string(mesh->vertex_entries) + " entries",
                     where));
    }
    int64_t n = -1;
    if (normals) {
      n = p[c * s + static_cast<size_t>(normal_offset)];
      if (static_cast<uint64_t>(n) >= normals->count) {
        return Fail(At(ErrorCode::kParse,
                       "<p>: NORMAL index " + std::to_string(n) + " (number " +
                           std::to_string(c * s + static_cast<size_t>(normal_offset) + 1) +
                           ") is out of range: source '" + normals->id + "' has " +
                           std::to_string(normals->count) + " entries",
                       where));
      }
    } else if (per_vertex_normals) {
      n = v;
    }
    const LocalMesh::Corner key{static_cast<uint32_t>(v),
                                n < 0 ? nullptr : (normals ? normals : vertices->normals), n};
    const auto [it, added] =
        mesh->corners.try_emplace(key, static_cast<uint32_t>(mesh->positions.size()));
    if (added) {
      if (static_cast<int64_t>(mesh->positions.size()) >= options_.max_vertices) {
        return Fail(At(ErrorCode::kUnsupported,
                       "geometry '" + mesh->id + "' has more than " +
                           std::to_string(options_.max_vertices) + " vertices",
                       where));
      }
      const double* e = vertices->positions->Entry(static_cast<size_t>(v));
      mesh->positions.emplace_back(e[0], e[1], e[2]);
      mesh->source_vertices.push_back(static_cast<uint32_t>(v));
      if (mesh->has_normals) {
        if (n >= 0) {
          const double* ne = (normals ? normals : vertices->normals)->Entry(static_cast<size_t>(n));
          mesh->normals.emplace_back(ne[0], ne[1], ne[2]);
        } else {
          mesh->normals.emplace_back(Vec3::Zero());
        }
      }
    }
    return it->second;
  };
  auto triangle = [&](uint32_t a, uint32_t b, uint32_t c) {
    mesh->triangles.push_back(a);
    mesh->triangles.push_back(b);
    mesh->triangles.push_back(c);
  };
  int64_t skipped_small = 0;
  // A polygon, strip or fan of `corners` corners starting at corner `first`.
  auto shape = [&](const std::vector<int64_t>& p, size_t first, size_t corners,
                   pugi::xml_node where) -> Result<void> {
    if (corners < 3) {
      ++skipped_small;
      return {};
    }
    std::vector<uint32_t> ids;
    ids.reserve(corners);
    for (size_t c = 0; c < corners; ++c) {
      auto id = corner(p, first + c, where);
      if (!id) return Fail(id.error());
      ids.push_back(*id);
    }
    if (static_cast<int64_t>(mesh->triangles.size() / 3 + corners - 2) >
        options_.max_triangles) {
      return Fail(At(ErrorCode::kUnsupported,
                     "geometry '" + mesh->id + "' has more than " +
                         std::to_string(options_.max_triangles) + " triangles",
                     where));
    }
    for (size_t i = 1; i + 1 < corners; ++i) {
      if (kind == "tristrips") {
        const size_t k = i - 1;
        if (k % 2 == 0) {
          triangle(ids[k], ids[k + 1], ids[k + 2]);
        } else {
          triangle(ids[k + 1], ids[k], ids[k + 2]);
        }
      } else {
        triangle(ids[0], ids[i], ids[i + 1]);
      }
    }
    return {};
  };
  auto whole_corners = [&](const std::vector<int64_t>& p, pugi::xml_node where) -> Result<size_t> {
    if (p.size() % s != 0) {
      return Fail(At(ErrorCode::kParse,
                     "<p> has " + std::to_string(p.size()) + " indices, not a multiple of the " +
                         std::to_string(stride) + " inputs' index stride",
                     where));
    }
    return p.size() / s;
  };

  if (kind == "triangles") {
    int64_t corners_total = 0;
    for (pugi::xml_node pn = prim.first_child(); pn; pn = pn.next_sibling()) {
      if (!Is(pn, "p")) continue;
      auto p = Indices(pn, 0);
      if (!p) return Fail(p.error());
      auto corners = whole_corners(*p, pn);
      if (!corners) return Fail(corners.error());
      if (*corners % 3 != 0) {
        return Fail(At(ErrorCode::kParse,
                       "<triangles><p> has " + std::to_string(*corners) +
                           " corners, not a multiple of 3",
                       pn));
      }
      corners_total += static_cast<int64_t>(*corners);
      for (size_t t = 0; t < *corners / 3; ++t) {
        auto r = shape(*p, 3 * t, 3, pn);
        if (!r) return Fail(r.error());
      }
    }
    const std::string count = Attr(prim, "count");
    if (!count.empty() && count != std::to_string(corners_total / 3)) {
      Note("geometry '" + mesh->id + "': <triangles count=\"" + count + "\"> (line " +
           std::to_string(group.line) + ") has " + std::to_string(corners_total / 3) +
           " triangles; all are read");
    }
  } else if (kind == "polylist") {
    const pugi::xml_node vc = Child(prim, "vcount");
    const pugi::xml_node pn = Child(prim, "p");
    auto counts = Indices(vc, 0);
    if (!counts) return Fail(counts.error());
    auto p = Indices(pn, 0);
    if (!p) return Fail(p.error());
    double sum = 0.0;
    for (int64_t c : *counts) sum += static_cast<double>(c);
    if (sum * static_cast<double>(stride) != static_cast<double>(p->size())) {
      return Fail(At(ErrorCode::kParse,
                     "<polylist>: <vcount> sums to " + std::to_string(static_cast<int64_t>(sum)) +
                         " corners, times " + std::to_string(stride) +
                         " inputs' index stride needs " +
                         std::to_string(static_cast<int64_t>(sum) * stride) +
                         " indices; <p> has " + std::to_string(p->size()),
                     pn ? pn : prim));
    }
    size_t first = 0;
    for (int64_t c : *counts) {
      auto r = shape(*p, first, static_cast<size_t>(c), pn);
      if (!r) return Fail(r.error());
      first += static_cast<size_t>(c);
    }
  } else {  // polygons, tristrips, trifans: one <p> per shape.
    for (pugi::xml_node pn = prim.first_child(); pn; pn = pn.next_sibling()) {
      if (Is(pn, "ph")) {
        ++holes_;
        continue;
      }
      if (!Is(pn, "p")) continue;
      auto p = Indices(pn, 0);
      if (!p) return Fail(p.error());
      auto corners = whole_corners(*p, pn);
      if (!corners) return Fail(corners.error());
      auto r = shape(*p, 0, *corners, pn);
      if (!r) return Fail(r.error());
    }
  }
  if (skipped_small > 0) {
    Note("geometry '" + mesh->id + "': " + std::to_string(skipped_small) + " " +
         (kind == "tristrips" || kind == "trifans" ? "strip(s) or fan(s)" : "polygon(s)") +
         " of <" + kind + "> (line " + std::to_string(group.line) +
         ") with fewer than 3 corners skipped");
  }
  group.triangle_count =
      static_cast<int64_t>(mesh->triangles.size() / 3) - group.first_triangle;
  mesh->groups.push_back(std::move(group));
  return {};
}

Result<const LocalMesh*> GeometryReader::ReadGeometry(pugi::xml_node geometry) {
  if (const auto it = meshes_.find(geometry.internal_object()); it != meshes_.end()) {
    return it->second.get();
  }
  auto mesh = std::make_unique<LocalMesh>();
  mesh->id = Attr(geometry, "id");
  mesh->name = Attr(geometry, "name");
  const pugi::xml_node m = Child(geometry, "mesh");
  if (!m) {
    std::string what = "no <mesh>";
    for (pugi::xml_node c = geometry.first_child(); c; c = c.next_sibling()) {
      if (c.type() == pugi::node_element && !Is(c, "asset") && !Is(c, "extra")) {
        what = "<" + std::string(LocalName(c)) + ">";
        break;
      }
    }
    Note("geometry '" + mesh->id + "' is " + what + ", not a <mesh>; skipped");
  }
  const int64_t holes_before = holes_;
  int64_t lines = 0;
  for (pugi::xml_node prim = m.first_child(); prim; prim = prim.next_sibling()) {
    if (Is(prim, "triangles") || Is(prim, "polylist") || Is(prim, "polygons") ||
        Is(prim, "tristrips") || Is(prim, "trifans")) {
      auto r = ReadPrimitive(prim, mesh.get());
      if (!r) return Fail(r.error());
    } else if (Is(prim, "lines") || Is(prim, "linestrips")) {
      ++lines;
    }
  }
  if (lines > 0) {
    Note("geometry '" + mesh->id + "': " + std::to_string(lines) +
         " <lines>/<linestrips> element(s) skipped (no surface to draw)");
  }
  if (holes_ > holes_before) {
    Note("geometry '" + mesh->id + "': " + std::to_string(holes_ - holes_before) +
         " polygon(s) with holes (<ph>) skipped");
  }
  if (mesh->some_without_normals) {
    Note("geometry '" + mesh->id +
         "': some primitives have normals and others not; those vertices have a zero normal");
  }
  mesh->corners.clear();
  const LocalMesh* result = mesh.get();
  meshes_.emplace(geometry.internal_object(), std::move(mesh));
  return result;
}

// Copies a LocalMesh into the output with `transform` applied (document
// space to the mesh's output frame).
Result<void> GeometryReader::Emit(const LocalMesh& local, pugi::xml_node instance,
                                  pugi::xml_node node, const Mat4& transform,
                                  ColladaMesh mesh) {
  if (static_cast<int64_t>(out_.meshes.size()) >= options_.max_meshes) {
    return Fail(At(ErrorCode::kUnsupported,
                   "the scene places more than " + std::to_string(options_.max_meshes) +
                       " meshes",
                   instance));
  }
  groups_ += static_cast<int64_t>(local.groups.size());
  if (groups_ > options_.max_groups) {
    return Fail(At(ErrorCode::kUnsupported,
                   "the placed meshes have more than " + std::to_string(options_.max_groups) +
                       " primitive groups in all",
                   instance));
  }
  vertices_ += static_cast<int64_t>(local.positions.size());
  if (vertices_ > options_.max_vertices) {
    return Fail(At(ErrorCode::kUnsupported,
                   "the placed meshes have more than " + std::to_string(options_.max_vertices) +
                       " vertices in all",
                   instance));
  }
  triangles_ += static_cast<int64_t>(local.triangles.size() / 3);
  if (triangles_ > options_.max_triangles) {
    return Fail(At(ErrorCode::kUnsupported,
                   "the placed meshes have more than " + std::to_string(options_.max_triangles) +
                       " triangles in all",
                   instance));
  }
  mesh.geometry_id = local.id;
  mesh.geometry_name = local.name;
  const std::string id = Attr(node, "id");
  mesh.node = id.empty() ? Attr(node, "name") : id;
  mesh.line = LineOf(instance);
  const Mat3 linear = transform.topLeftCorner<3, 3>();
  const Vec3 translation = transform.topRightCorner<3, 1>();
  mesh.positions.reserve(local.positions.size());
  for (const Vec3& p : local.positions) {
    const Vec3 q = linear * p + translation;
    if (!q.allFinite()) {
      return Fail(At(ErrorCode::kParse,
                     "geometry '" + local.id +
                         "': a position is not finite after the transforms (they overflow)",
                     instance));
    }
    mesh.positions.push_back(q);
  }
  if (local.has_normals) {
    const Mat3 n = NormalMatrix(transform);
    mesh.normals.reserve(local.normals.size());
    for (const Vec3& v : local.normals) mesh.normals.push_back(UnitOrZero(n * v));
  }
  mesh.source_vertices = local.source_vertices;
  mesh.triangles = local.triangles;
  mesh.groups = local.groups;
  // Material symbols -> targets of this instance (the first binding of a
  // symbol wins).
  const pugi::xml_node common = Child(Child(instance, "bind_material"), "technique_common");
  std::unordered_map<std::string, std::string> targets;
  for (pugi::xml_node im = common.first_child(); im; im = im.next_sibling()) {
    if (Is(im, "instance_material")) targets.emplace(Attr(im, "symbol"), Attr(im, "target"));
  }
  if (!targets.empty()) {
    for (ColladaPrimitiveGroup& g : mesh.groups) {
      if (const auto it = targets.find(g.material); it != targets.end()) {
        g.material_target = it->second;
      }
    }
  }
  out_.meshes.push_back(std::move(mesh));
  return {};
}

Result<void> GeometryReader::PlaceGeometry(pugi::xml_node instance, pugi::xml_node node,
                                           const Mat4& world, int joint) {
  const std::string url = Attr(instance, "url");
  const pugi::xml_node geometry = ByUrl(ids_, url);
  if (!Is(geometry, "geometry")) {
    if (!url.empty() && url[0] != '#') {
      Note("instance_geometry url=\"" + url +
           "\" refers to another document; skipped (external references are not read)");
      return {};
    }
    return Fail(At(ErrorCode::kParse,
                   "<instance_geometry url=\"" + url + "\"> names no <geometry>", instance));
  }
  auto local = ReadGeometry(geometry);
  if (!local) return Fail(local.error());
  ColladaMesh mesh;
  mesh.kind = ColladaMeshKind::kRigid;
  mesh.joint = joint;
  Mat4 frame_inverse = Mat4::Identity();
  if (joint >= 0) {
    const Mat4& jm = skeleton_.joints[static_cast<size_t>(joint)].model_matrix;
    const Mat3 r = NearestRotation(jm.topLeftCorner<3, 3>());
    mesh.joint_frame.topLeftCorner<3, 3>() = r;
    mesh.joint_frame.topRightCorner<3, 1>() = jm.topRightCorner<3, 1>();
    frame_inverse.topLeftCorner<3, 3>() = r.transpose();
    frame_inverse.topRightCorner<3, 1>() = -r.transpose() * jm.topRightCorner<3, 1>();
  }
  const Mat4 transform = frame_inverse * out_.document_to_model * world;
  if (!transform.allFinite()) {
    return Fail(At(ErrorCode::kParse,
                   "the node's world transform is not finite (the transforms overflow)",
                   instance));
  }
  return Emit(**local, instance, node, transform, std::move(mesh));
}

Result<void> GeometryReader::ReadWeights(pugi::xml_node skin, const LocalMesh& local,
                                         size_t entries, const ColladaSkin* matched,
                                         ColladaMesh* mesh) {
  const pugi::xml_node vw = Child(skin, "vertex_weights");
  if (!vw) {
    return Fail(At(ErrorCode::kParse, "<skin> has no <vertex_weights>", skin));
  }
  int64_t stride = 1, joint_offset = -1, weight_offset = -1;
  const Source* weights = nullptr;
  for (pugi::xml_node in = vw.first_child(); in; in = in.next_sibling()) {
    if (!Is(in, "input")) continue;
    auto offset = InputOffset(in);
    if (!offset) return Fail(offset.error());
    const int64_t o = *offset;
    stride = std::max(stride, o + 1);
    const std::string semantic = Attr(in, "semantic");
    if (semantic == "JOINT" && joint_offset < 0) {
      joint_offset = o;
    } else if (semantic == "WEIGHT" && !weights) {
      auto s = ReadSource(in, 1);
      if (!s) return Fail(s.error());
      weights = *s;
      weight_offset = o;
    }
  }
  if (joint_offset < 0 || !weights) {
    return Fail(At(ErrorCode::kParse,
                   "<vertex_weights> needs a JOINT and a WEIGHT <input>", vw));
  }
  const pugi::xml_node vc = Child(vw, "vcount");
  const pugi::xml_node vn = Child(vw, "v");
  auto counts = Indices(vc, 0);
  if (!counts) return Fail(counts.error());
  auto v = Indices(vn, -1);
  if (!v) return Fail(v.error());
  // A mesh without primitives has no <vertices> in use (and no vertex to
  // weigh): any vcount length is then fine.
  if (local.vertices != nullptr && counts->size() != local.vertex_entries) {
    return Fail(At(ErrorCode::kParse,
                   "<vertex_weights><vcount> has " + std::to_string(counts->size()) +
                       " entries; the skinned mesh's <vertices> has " +
                       std::to_string(local.vertex_entries),
                   vc ? vc : vw));
  }
  double sum = 0.0;
  for (int64_t c : *counts) sum += static_cast<double>(c);
  if (sum * static_cast<double>(stride) != static_cast<double>(v->size())) {
    return Fail(At(ErrorCode::kParse,
                   "<vertex_weights>: <vcount> sums to " +
                       std::to_string(static_cast<int64_t>(sum)) + " influences, times " +
                       std::to_string(stride) + " inputs' index stride needs " +
                       std::to_string(static_cast<int64_t>(sum) * stride) +
                       " indices; <v> has " + std::to_string(v->size()),
                   vn ? vn : vw));
  }
  const auto s = static_cast<size_t>(stride);
  // Per <vertices> entry: its influences.
  std::vector<uint32_t> begin(counts->size() + 1, 0);
  std::vector<int> entry_of;
  std::vector<double> weight_of;
  entry_of.reserve(static_cast<size_t>(sum));
  weight_of.reserve(static_cast<size_t>(sum));
  size_t k = 0;
  int64_t renormalised = 0, weightless = 0;
  double worst = 0.0;
  for (size_t vertex = 0; vertex < counts->size(); ++vertex) {
    begin[vertex] = static_cast<uint32_t>(entry_of.size());
    double total = 0.0;
    for (int64_t i = 0; i < (*counts)[vertex]; ++i, ++k) {
      const int64_t j = (*v)[k * s + static_cast<size_t>(joint_offset)];
      const int64_t w = (*v)[k * s + static_cast<size_t>(weight_offset)];
      if (j >= static_cast<int64_t>(entries)) {
        return Fail(At(ErrorCode::kParse,
                       "<v>: JOINT index " + std::to_string(j) + " (number " +
                           std::to_string(k * s + static_cast<size_t>(joint_offset) + 1) +
                           ") is out of range: the skin has " + std::to_string(entries) +
                           " joints",
                       vn));
      }
      if (w < 0 || static_cast<uint64_t>(w) >= weights->count) {
        return Fail(At(ErrorCode::kParse,
                       "<v>: WEIGHT index " + std::to_string(w) + " (number " +
                           std::to_string(k * s + static_cast<size_t>(weight_offset) + 1) +
                           ") is out of range: source '" + weights->id + "' has " +
                           std::to_string(weights->count) + " entries",
                       vn));
      }
      entry_of.push_back(static_cast<int>(j));
      const double weight = weights->Entry(static_cast<size_t>(w))[0];
      weight_of.push_back(weight);
      total += weight;
    }
    if (std::abs(total - 1.0) > 1e-4) {
      ++renormalised;
      worst = std::max(worst, std::abs(total - 1.0));
    }
    if (options_.normalize_weights) {
      if (total > 0.0 && std::isfinite(total)) {
        for (size_t i = begin[vertex]; i < weight_of.size(); ++i) weight_of[i] /= total;
      } else {
        ++weightless;
      }
    }
  }
  begin[counts->size()] = static_cast<uint32_t>(entry_of.size());
  if (renormalised > 0) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", worst);
    Note("skin '" + mesh->controller_id + "': the weights of " + std::to_string(renormalised) +
         " vertices do not sum to 1 (off by up to " + text + ")" +
         (options_.normalize_weights ? "; normalised" : ""));
  }
  if (weightless > 0) {
    Note("skin '" + mesh->controller_id + "': " + std::to_string(weightless) +
         " vertices have no positive total weight; left as written");
  }
  // Per output vertex.
  mesh->influence_begin.reserve(local.positions.size() + 1);
  for (uint32_t sv : local.source_vertices) {
    mesh->influence_begin.push_back(static_cast<uint32_t>(mesh->influence_entries.size()));
    for (uint32_t i = begin[sv]; i < begin[sv + 1]; ++i) {
      const int entry = entry_of[i];
      mesh->influence_entries.push_back(entry);
      int joint = -1;
      if (matched != nullptr && entry >= 0 &&
          static_cast<size_t>(entry) < matched->joints.size()) {
        joint = matched->joints[static_cast<size_t>(entry)];
      }
      mesh->influence_joints.push_back(joint);
      mesh->influence_weights.push_back(weight_of[i]);
    }
  }
  mesh->influence_begin.push_back(static_cast<uint32_t>(mesh->influence_entries.size()));
  return {};
}

Result<void> GeometryReader::PlaceController(pugi::xml_node instance, pugi::xml_node node) {
  const std::string url = Attr(instance, "url");
  pugi::xml_node controller = ByUrl(ids_, url);
  pugi::xml_node skin;
  std::string morphs;  // morph controllers above the skin
  for (int level = 0; level < kMaxControllerChain && Is(controller, "controller"); ++level) {
    skin = Child(controller, "skin");
    if (skin) break;
    morphs += (morphs.empty() ? "'" : ", '") + Attr(controller, "id") + "'";
    controller = ByUrl(ids_, Attr(Child(controller, "morph"), "source"));
  }
  if (!skin) {
    Note("<instance_controller url=\"" + url + "\"> (line " + std::to_string(LineOf(instance)) +
         ") has no <skin>; skipped");
    return {};
  }
  ColladaMesh mesh;
  mesh.kind = ColladaMeshKind::kSkinned;
  mesh.controller_id = Attr(controller, "id");
  if (!morphs.empty()) {
    Note("skin '" + mesh.controller_id + "' is instanced through the morph " + morphs +
         "; the skin's mesh is read, morph targets are not applied");
  }
  // The skeleton reader's entry for this instance: skins come in the same
  // scene order, one per instanced skin with a JOINT input.
  const ColladaSkin* matched = nullptr;
  if (next_skin_ < skeleton_.skins.size() &&
      skeleton_.skins[next_skin_].instance_controller_url == url &&
      skeleton_.skins[next_skin_].controller_id == mesh.controller_id) {
    mesh.skin = static_cast<int>(next_skin_);
    matched = &skeleton_.skins[next_skin_++];
  }
  // The skin's source: a geometry, or a morph whose base geometry is used.
  const std::string source_url = Attr(skin, "source");
  pugi::xml_node geometry = ByUrl(ids_, source_url);
  for (int level = 0; level < kMaxControllerChain && Is(geometry, "controller"); ++level) {
    const pugi::xml_node morph = Child(geometry, "morph");
    if (!morph) break;
    Note("skin '" + mesh.controller_id + "': its source is the morph '" +
         Attr(geometry, "id") + "'; the base mesh is read, morph targets are not applied");
    geometry = ByUrl(ids_, Attr(morph, "source"));
  }
  if (!Is(geometry, "geometry")) {
    return Fail(At(ErrorCode::kParse,
                   "<skin source=\"" + source_url + "\"> names no <geometry> (or morph of one)",
                   skin));
  }
  auto local = ReadGeometry(geometry);
  if (!local) return Fail(local.error());

  // The JOINT source's entry count.
  size_t entries = 0;
  const pugi::xml_node joints = Child(skin, "joints");
  for (pugi::xml_node in = joints.first_child(); in; in = in.next_sibling()) {
    if (!Is(in, "input") || Attr(in, "semantic") != "JOINT") continue;
    const pugi::xml_node src = ByUrl(ids_, Attr(in, "source"));
    pugi::xml_node array;
    for (const char* name : {"Name_array", "IDREF_array", "SIDREF_array"}) {
      if (!array) array = Child(src, name);
    }
    std::string storage;
    entries = Tokens(TextView(array, &storage)).size();
    break;
  }
  if (matched != nullptr) {
    entries = matched->joint_names.size();
  } else if (!skeleton_.joints.empty()) {
    Note("skin '" + mesh.controller_id +
         "': the skeleton has no skin entry for it; its joints are unresolved (-1)");
  }
  Mat4 bind_shape = Mat4::Identity();
  if (const pugi::xml_node bsm = Child(skin, "bind_shape_matrix")) {
    auto v = ElementNumbers(bsm, 16, file_, utf8_);
    if (!v) return Fail(v.error());
    bind_shape = RowMajor4x4(v->data());
  }
  const Mat4& d = out_.document_to_model;
  const Mat4 d_inverse = d.inverse();
  const Mat4 unit = Linear(out_.unit_m * Mat3::Identity());
  mesh.inverse_bind_model.assign(entries, Mat4::Identity());
  if (matched != nullptr) {
    for (size_t j = 0; j < entries && j < matched->inverse_bind_matrices.size(); ++j) {
      mesh.inverse_bind_model[j] = unit * matched->inverse_bind_matrices[j] * d_inverse;
    }
  }
  auto weights = ReadWeights(skin, **local, entries, matched, &mesh);
  if (!weights) return Fail(weights.error());
  const Mat4 transform = d * bind_shape;
  if (!transform.allFinite()) {
    return Fail(At(ErrorCode::kParse, "the bind_shape_matrix overflows", skin));
  }
  return Emit(**local, instance, node, transform, std::move(mesh));
}

Result<void> GeometryReader::Walk(pugi::xml_node node, const Mat4& parent_world, int depth,
                                  int joint) {
  if (depth >= options_.max_depth) {
    return Fail(At(ErrorCode::kUnsupported,
                   "nodes nest deeper than " + std::to_string(options_.max_depth) + " levels",
                   node));
  }
  if (scene_count_ >= options_.max_scene_nodes) {
    return Fail(At(ErrorCode::kUnsupported,
                   "the visual scene has more than " + std::to_string(options_.max_scene_nodes) +
                       " nodes after instancing",
                   node));
  }
  auto local = TreeNodeLocal(doc_, node);
  if (!local) return Fail(local.error());
  const Mat4 world = parent_world * *local;
  const int index = scene_count_++;
  if (const auto it = joint_of_scene_.find(index); it != joint_of_scene_.end()) {
    const ColladaJoint& j = skeleton_.joints[static_cast<size_t>(it->second)];
    if (j.id != Attr(node, "id") || j.sid != Attr(node, "sid") ||
        j.collada_name != Attr(node, "name")) {
      return Fail(Error{ErrorCode::kInvalidArgument,
                        "the skeleton was not read from this document: its joint \"" + j.name +
                            "\" is not the visual scene's node " + std::to_string(index + 1),
                        file_, 0, 0, -1, {}});
    }
    joint = it->second;
  }
  path_.push_back(node.internal_object());
  for (pugi::xml_node c = node.first_child(); c; c = c.next_sibling()) {
    if (Is(c, "node")) {
      auto r = Walk(c, world, depth + 1, joint);
      if (!r) return r;
    } else if (Is(c, "instance_node")) {
      const std::string url = Attr(c, "url");
      if (url.empty() || url[0] != '#') continue;  // the skeleton reader notes it
      const pugi::xml_node target = ByUrl(ids_, url);
      if (!Is(target, "node")) {
        return Fail(At(ErrorCode::kParse,
                       "<instance_node url=\"" + url + "\"> names no <node>", c));
      }
      if (std::find(path_.begin(), path_.end(), target.internal_object()) != path_.end()) {
        return Fail(At(ErrorCode::kParse,
                       "<instance_node url=\"" + url +
                           "\"> instances a node that contains it (a cycle)",
                       c));
      }
      auto r = Walk(target, world, depth + 1, joint);
      if (!r) return r;
    } else if (Is(c, "instance_geometry")) {
      auto r = PlaceGeometry(c, node, world, joint);
      if (!r) return r;
    } else if (Is(c, "instance_controller")) {
      auto r = PlaceController(c, node);
      if (!r) return r;
    }
  }
  path_.pop_back();
  return {};
}

Result<ColladaGeometry> GeometryReader::Run() {
  const pugi::xml_node root = doc_.root;
  const Header& header = doc_.header;  // its notes are the skeleton's
  out_.version = header.version;
  out_.unit_m = header.unit_m;
  out_.up_axis = header.up_axis;
  out_.document_to_model = header.document_to_model;

  // Kinematics joints name no visual node (collada_reader.h): the meshes
  // stay where the visual scene puts them, on the model root.
  const bool kinematics = skeleton_.source == ColladaSkeletonSource::kKinematicsModels;
  if (kinematics) {
    Note("the skeleton comes from COLLADA 1.5 kinematics models, whose joints are no visual "
         "node: every mesh hangs from the model root where the visual scene places it");
  }
  for (size_t j = 0; j < skeleton_.joints.size() && !kinematics; ++j) {
    const int s = skeleton_.joints[j].scene_node;
    if (s < 0 || !joint_of_scene_.emplace(s, static_cast<int>(j)).second) {
      return Fail(Error{ErrorCode::kInvalidArgument,
                        "the skeleton was not read by ReadColladaSkeleton: joint \"" +
                            skeleton_.joints[j].name + "\" has no scene node of its own",
                        file_, 0, 0, -1, {}});
    }
  }

  bool instanced = false;
  auto found = InstancedVisualScene(root, ids_, file_, utf8_, &instanced);
  if (!found) return Fail(found.error());
  const pugi::xml_node scene = *found;
  if (!scene) {
    Note("the document has no <visual_scene>: no mesh is placed");
  } else {
    path_.push_back(scene.internal_object());
    for (pugi::xml_node c = scene.first_child(); c; c = c.next_sibling()) {
      if (!Is(c, "node")) continue;
      auto r = Walk(c, Mat4::Identity(), 1, -1);
      if (!r) return Fail(r.error());
    }
    path_.pop_back();
  }
  for (const auto& [s, j] : joint_of_scene_) {
    if (s >= scene_count_) {
      return Fail(Error{ErrorCode::kInvalidArgument,
                        "the skeleton was not read from this document: its joint \"" +
                            skeleton_.joints[static_cast<size_t>(j)].name +
                            "\" is past the visual scene's " + std::to_string(scene_count_) +
                            " nodes",
                        file_, 0, 0, -1, {}});
    }
  }
  return std::move(out_);
}

}  // namespace

Result<ColladaGeometry> ReadColladaGeometry(const ColladaDocument& document,
                                            const ColladaSkeleton& skeleton,
                                            const ColladaGeometryOptions& options) {
  GeometryReader reader(document.parsed(), skeleton, options);
  return reader.Run();
}

Result<ColladaGeometry> ReadColladaGeometry(std::string_view bytes,
                                            const std::string& file_for_errors,
                                            const ColladaSkeleton& skeleton,
                                            const ColladaGeometryOptions& options) {
  ParsedDocument doc;
  doc.file = file_for_errors;
  if (auto parsed = ParseDocument(bytes, &doc); !parsed) return Fail(parsed.error());
  GeometryReader reader(doc, skeleton, options);
  return reader.Run();
}

Result<ColladaGeometry> LoadColladaGeometry(const std::string& path,
                                            const ColladaGeometryOptions& options,
                                            const ColladaReadOptions& skeleton_options,
                                            ColladaSkeleton* skeleton_out) {
  auto document = ColladaDocument::Load(path);
  if (!document) return Fail(document.error());
  auto skeleton = ReadColladaSkeleton(*document, skeleton_options);
  ColladaSkeleton none;
  if (!skeleton) {
    // A document without joints is a figure without a skeleton: every mesh
    // hangs from the model root. Other skeleton errors are errors here too.
    const Error& e = skeleton.error();
    if (e.code != ErrorCode::kUnsupported || e.message.rfind("no skeleton", 0) != 0) {
      return Fail(e);
    }
  }
  const ColladaSkeleton& used = skeleton ? *skeleton : none;
  auto geometry = ReadColladaGeometry(*document, used, options);
  if (geometry && skeleton_out != nullptr) *skeleton_out = used;
  return geometry;
}

}  // namespace pb

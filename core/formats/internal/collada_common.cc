#include "core/formats/internal/collada_common.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include <Eigen/Geometry>
#include <fast_float/fast_float.h>
#include <Eigen/SVD>

#include "core/formats/internal/anvil_xml.h"

namespace pb::collada_internal {

namespace ax = anvil_internal;

std::string_view LocalName(pugi::xml_node node) {
  // One pass for the length and the last ':' (every reader asks this of
  // most elements it passes).
  const char* const name = node.name();
  const char* local = name;
  const char* p = name;
  for (; *p != '\0'; ++p) {
    if (*p == ':') local = p + 1;
  }
  return {local, static_cast<size_t>(p - local)};
}

bool Is(pugi::xml_node node, std::string_view local_name) {
  return node.type() == pugi::node_element && LocalName(node) == local_name;
}

pugi::xml_node Child(pugi::xml_node parent, std::string_view local_name) {
  for (pugi::xml_node c = parent.first_child(); c; c = c.next_sibling()) {
    if (Is(c, local_name)) return c;
  }
  return {};
}

std::string Text(pugi::xml_node node) {
  std::string text;
  for (pugi::xml_node c = node.first_child(); c; c = c.next_sibling()) {
    if (c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata) {
      text += c.value();
    }
  }
  return text;
}

using ax::IsXmlSpace;

std::string_view TextView(pugi::xml_node node, std::string* storage) {
  pugi::xml_node only;
  int texts = 0;
  for (pugi::xml_node c = node.first_child(); c; c = c.next_sibling()) {
    if (c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata) {
      only = c;
      ++texts;
    }
  }
  if (texts == 0) return {};
  if (texts == 1) return only.value();
  *storage = Text(node);
  return *storage;
}

std::string Attr(pugi::xml_node node, const char* name) {
  return node.attribute(name).value();
}

NodeNames NamesOf(pugi::xml_node node) {
  NodeNames out;
  bool id = false, sid = false, name = false, type = false;
  const auto take = [](bool* seen, std::string_view* field, const char* value) {
    if (*seen) return;
    *seen = true;
    *field = value;
  };
  for (pugi::xml_attribute a = node.first_attribute(); a; a = a.next_attribute()) {
    const std::string_view n = a.name();
    if (n == "id") {
      take(&id, &out.id, a.value());
    } else if (n == "sid") {
      take(&sid, &out.sid, a.value());
    } else if (n == "name") {
      take(&name, &out.name, a.value());
    } else if (n == "type") {
      take(&type, &out.type, a.value());
    }
  }
  return out;
}

bool ParseNumber(std::string_view token, double* value) {
  if (!token.empty() && token[0] == '+') token.remove_prefix(1);
  return ax::ParseFiniteDouble(token, value);
}

namespace {

// Powers of ten that a double holds exactly.
constexpr double kExactPowersOfTen[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                        1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                        1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

// A plain decimal ("-0.906307", "12", "0.70710678118654757") without
// std::from_chars, to the same bit: [-]D+[.D+] with at most 19 digits,
// ending at `end` or white space. Its digits, as an integer w, and the count
// k of digits after the point give the value w / 10^k:
// - w <= 2^53 (up to 15 digits, and most of 16): w and 10^k are exact
//   doubles, and one IEEE division rounds their quotient correctly
//   (Clinger's fast path);
// - else (our writer's 17-digit numbers): fast_float's Eisel-Lemire step,
//   which from_chars in libstdc++ also uses, gives the correctly rounded
//   double from (w, -k), or says it cannot decide.
// Anything else (an exponent, more digits, no digit before or after the
// point, a following character, an undecided case) is left to
// std::from_chars: false.
bool PlainDecimal(const char* p, const char* end, double* value, const char** stop) {
  if (p == end) return false;  // a lone '+'
  const bool negative = *p == '-';
  if (negative) ++p;
  uint64_t w = 0;
  const char* const first = p;
  while (p != end && static_cast<unsigned>(*p - '0') < 10 && p - first < 19) {
    w = 10 * w + static_cast<unsigned>(*p - '0');
    ++p;
  }
  if (p == first) return false;
  ptrdiff_t fraction = 0;
  if (p != end && *p == '.') {
    const char* const point = ++p;
    // Eight digits at a time while they fit in the 19.
    while (end - p >= 8 && p - first <= 12 && fast_float::is_made_of_eight_digits_fast(p)) {
      w = 100000000 * w + fast_float::parse_eight_digits_unrolled(p);
      p += 8;
    }
    while (p != end && static_cast<unsigned>(*p - '0') < 10 && p - first < 20) {
      w = 10 * w + static_cast<unsigned>(*p - '0');
      ++p;
    }
    fraction = p - point;
    if (fraction == 0) return false;
  }
  // The loops stop after 19 digits in all (w < 10^19 < 2^64), so a longer
  // token does not end here and goes to from_chars.
  if (p != end && !IsXmlSpace(*p)) return false;
  double magnitude = 0.0;
  if (w <= (uint64_t{1} << 53)) {
    magnitude = static_cast<double>(w) / kExactPowersOfTen[fraction];
  } else {
    using Double = fast_float::binary_format<double>;
    const fast_float::adjusted_mantissa am = fast_float::compute_float<Double>(-fraction, w);
    if (am.power2 < 0) return false;  // too close to call from 64 bits
    fast_float::to_float(false, am, magnitude);
  }
  *value = negative ? -magnitude : magnitude;
  *stop = p;
  return true;
}

}  // namespace

void ReadNumberList(std::string_view text, NumberList* out, size_t expected) {
  // Room for what the text can hold, growing geometrically: callers read
  // many short lists onto one.
  const size_t wanted = out->values.size() + std::min(expected, text.size() / 2 + 1);
  if (wanted > out->values.capacity()) {
    out->values.reserve(std::max(wanted, 2 * out->values.capacity()));
  }
  const char* p = text.data();
  const char* const end = text.data() + text.size();
  while (p != end) {
    if (IsXmlSpace(*p)) {
      ++p;
      continue;
    }
    // A token starts at p. ParseNumber(token) accepts exactly what
    // from_chars reads to the token's end (no whitespace is part of a
    // number, so reading on into the rest of the text changes nothing),
    // after one optional '+', when it is finite.
    const char* const start = p;
    double v = 0.0;
    const char* plain_stop = nullptr;
    if (PlainDecimal(*p == '+' ? p + 1 : p, end, &v, &plain_stop)) {
      out->values.push_back(v);
      p = plain_stop;
      continue;
    }
    const auto [stop, ec] = std::from_chars(*p == '+' ? p + 1 : p, end, v);
    if (ec == std::errc() && (stop == end || IsXmlSpace(*stop)) && std::isfinite(v)) {
      out->values.push_back(v);
      p = stop;
      continue;
    }
    while (p != end && !IsXmlSpace(*p)) ++p;
    out->values.push_back(std::numeric_limits<double>::quiet_NaN());
    out->bad.emplace_back(start, static_cast<size_t>(p - start));
  }
}

std::optional<std::string_view> FirstBad(const NumberList& list, size_t first, size_t count) {
  if (list.bad.empty()) return std::nullopt;
  size_t bad_before = 0;
  for (size_t i = 0; i < first + count; ++i) {
    if (!std::isnan(list.values[i])) continue;
    if (i >= first) return list.bad[bad_before];
    ++bad_before;
  }
  return std::nullopt;
}

Mat4 Translation(const Vec3& t) {
  Mat4 m = Mat4::Identity();
  m.topRightCorner<3, 1>() = t;
  return m;
}

Mat4 Linear(const Mat3& l) {
  Mat4 m = Mat4::Identity();
  m.topLeftCorner<3, 3>() = l;
  return m;
}

Mat4 RowMajor4x4(const double* v) {
  Mat4 m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = v[4 * r + c];
  }
  return m;
}

Mat3 NearestRotation(const Mat3& linear) {
  // Most joints are rigid: a rotation to rounding (columns orthonormal to
  // 1e-14, det > 0) is its own polar factor to within ~1e-14, so the SVD
  // (most of the cost of a joint) is skipped.
  const Mat3 gram = linear.transpose() * linear;
  if ((gram - Mat3::Identity()).cwiseAbs().maxCoeff() < 1e-14 && linear.determinant() > 0.0) {
    return linear;
  }
  // A document's <unit> scales every world matrix (Maya writes centimetres):
  // a rotation times s, to the same tolerance relative to s^2, is that
  // rotation divided by s.
  const double s2 = gram.trace() / 3.0;
  if (std::isnormal(s2) && (gram / s2 - Mat3::Identity()).cwiseAbs().maxCoeff() < 1e-14 &&
      linear.determinant() > 0.0) {
    return linear / std::sqrt(s2);
  }
  const Eigen::JacobiSVD<Mat3> svd(linear,
                                   Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 u = svd.matrixU();
  const Mat3& v = svd.matrixV();
  if ((u * v.transpose()).determinant() < 0.0) u.col(2) = -u.col(2);
  return u * v.transpose();
}

Quat ToQuat(const Mat3& rotation) {
  Quat q(rotation);
  q.normalize();
  return Canonicalize(q);
}

std::vector<Transform> RigidRests(const std::vector<Mat4>& world,
                                  const std::vector<int>& parent) {
  std::vector<Mat3> rotation(world.size());
  std::vector<Transform> rest(world.size());
  for (size_t j = 0; j < world.size(); ++j) {
    rotation[j] = NearestRotation(world[j].topLeftCorner<3, 3>());
    const Vec3 position = world[j].topRightCorner<3, 1>();
    if (parent[j] < 0) {
      rest[j] = Transform{position, ToQuat(rotation[j])};
    } else {
      const auto p = static_cast<size_t>(parent[j]);
      const Mat3 rp_t = rotation[p].transpose();
      rest[j] = Transform{rp_t * (position - world[p].topRightCorner<3, 1>()),
                          ToQuat(rp_t * rotation[j])};
    }
  }
  return rest;
}

size_t TransformValueCount(std::string_view n) {
  if (n == "translate" || n == "scale") return 3;
  if (n == "rotate") return 4;
  if (n == "matrix") return 16;
  if (n == "lookat") return 9;
  if (n == "skew") return 7;
  return 0;
}

bool IsTransformElement(pugi::xml_node e) {
  return e.type() == pugi::node_element && TransformValueCount(LocalName(e)) != 0;
}

tl::expected<Mat4, std::string> TransformMatrix(std::string_view name,
                                                const double* v) {
  using Unexpected = tl::unexpected<std::string>;
  if (name == "translate") return Translation(Vec3(v[0], v[1], v[2]));
  if (name == "rotate") {
    const Vec3 axis(v[0], v[1], v[2]);
    const double angle_rad = v[3] * std::numbers::pi / 180.0;
    if (axis.norm() == 0.0) {
      if (angle_rad == 0.0) return Mat4(Mat4::Identity());
      return Unexpected("<rotate> has a zero axis");
    }
    return Linear(AxisAngle(axis.normalized(), angle_rad).toRotationMatrix());
  }
  if (name == "scale") return Linear(Vec3(v[0], v[1], v[2]).asDiagonal());
  if (name == "matrix") return RowMajor4x4(v);
  if (name == "lookat") {
    // Eye, interest point, up: the node sits at the eye and looks down its
    // -Z at the interest point with +Y towards up (the camera convention
    // COLLADA's <lookat> is made for).
    const Vec3 eye(v[0], v[1], v[2]);
    const Vec3 interest(v[3], v[4], v[5]);
    const Vec3 up(v[6], v[7], v[8]);
    const Vec3 forward = interest - eye;
    const Vec3 right = forward.cross(up);
    if (forward.norm() == 0.0 || right.norm() <= 1e-12 * forward.norm() * up.norm() ||
        up.norm() == 0.0) {
      return Unexpected(
          "<lookat>: the eye equals the interest point, or the up vector is "
          "zero or parallel to the view direction");
    }
    const Vec3 f = forward.normalized();
    const Vec3 r = right.normalized();
    Mat3 l;
    l.col(0) = r;
    l.col(1) = r.cross(f);
    l.col(2) = -f;
    Mat4 m = Linear(l);
    m.topRightCorner<3, 1>() = eye;
    return m;
  }
  if (name == "skew") {
    // RenderMan's Skew(angle, a, b): points move parallel to b so that the
    // vector a turns by `angle` towards b. With n the unit part of a that is
    // perpendicular to b and alpha a's angle from n towards b:
    // p' = p + (tan(alpha + angle) - tan(alpha)) (n . p) b/|b|.
    const double angle_rad = v[0] * std::numbers::pi / 180.0;
    const Vec3 a(v[1], v[2], v[3]);
    const Vec3 b(v[4], v[5], v[6]);
    if (a.norm() == 0.0 || b.norm() == 0.0) {
      return Unexpected("<skew> has a zero axis");
    }
    const Vec3 bn = b.normalized();
    const Vec3 an = a.normalized();
    const Vec3 perpendicular = an - an.dot(bn) * bn;
    if (perpendicular.norm() <= 1e-12) {
      return Unexpected("<skew>: the rotation and translation axes are parallel");
    }
    const Vec3 n = perpendicular.normalized();
    const double alpha = std::atan2(an.dot(bn), an.dot(n));
    const double total = alpha + angle_rad;
    if (std::abs(total) >= std::numbers::pi / 2.0 - 1e-12) {
      return Unexpected(
          "<skew>: the angle turns the rotation axis onto or past the "
          "translation axis");
    }
    const double k = std::tan(total) - std::tan(alpha);
    return Linear(Mat3::Identity() + k * bn * n.transpose());
  }
  return Mat4(Mat4::Identity());
}

Error At(ErrorCode code, std::string message, const std::string& file,
         std::string_view utf8, pugi::xml_node node) {
  return ax::NodeError(code, std::move(message), file, utf8, node);
}

namespace {

// What is wrong with the numbers of element <kind>, read onto `list` from
// value `first` on (its `bad` holding this element's only): "" when there
// are `expected` of them (any count when 0), all finite.
std::string ElementNumbersProblem(std::string_view kind, size_t expected, const NumberList& list,
                                  size_t first) {
  const size_t read = list.values.size() - first;
  if (expected != 0 && read != expected) {
    return "<" + std::string(kind) + "> needs " + std::to_string(expected) + " numbers, has " +
           std::to_string(read);
  }
  if (!list.bad.empty()) {
    return "<" + std::string(kind) + ">: \"" + std::string(list.bad.front()) +
           "\" is not a finite number";
  }
  return {};
}

// ElementNumbers into `list`, cleared first so that its room is reused.
Result<void> ReadElementNumbers(pugi::xml_node node, size_t expected, NumberList* list,
                                const std::string& file, std::string_view utf8) {
  std::string storage;
  list->values.clear();
  list->bad.clear();
  ReadNumberList(TextView(node, &storage), list, expected);
  if (std::string problem = ElementNumbersProblem(LocalName(node), expected, *list, 0);
      !problem.empty()) {
    return Fail(At(ErrorCode::kParse, std::move(problem), file, utf8, node));
  }
  return {};
}

// ElementTransform of an element whose local name and TransformValueCount
// the caller has, with a list to read into (NodeLocalMatrix reuses one for
// all of a node's elements).
Result<Mat4> ElementTransformInto(pugi::xml_node e, std::string_view name, size_t count,
                                  NumberList* list, const std::string& file,
                                  std::string_view utf8) {
  if (count == 0) return Mat4(Mat4::Identity());
  if (auto r = ReadElementNumbers(e, count, list, file, utf8); !r) return Fail(r.error());
  auto m = TransformMatrix(name, list->values.data());
  if (!m) return Fail(At(ErrorCode::kParse, std::move(m.error()), file, utf8, e));
  return *m;
}

}  // namespace

Result<std::vector<double>> ElementNumbers(pugi::xml_node node, size_t expected,
                                           const std::string& file, std::string_view utf8) {
  NumberList list;
  if (auto r = ReadElementNumbers(node, expected, &list, file, utf8); !r) return Fail(r.error());
  return std::move(list.values);
}

Result<Mat4> ElementTransform(pugi::xml_node e, const std::string& file, std::string_view utf8) {
  NumberList list;
  const std::string_view name = LocalName(e);
  return ElementTransformInto(e, name, TransformValueCount(name), &list, file, utf8);
}

Result<Mat4> NodeLocalMatrix(pugi::xml_node node, const std::string& file,
                             std::string_view utf8) {
  Mat4 local = Mat4::Identity();
  NumberList list;
  for (pugi::xml_node c = node.first_child(); c; c = c.next_sibling()) {
    if (c.type() != pugi::node_element) continue;
    const std::string_view name = LocalName(c);
    const size_t count = TransformValueCount(name);
    if (count == 0) continue;
    auto m = ElementTransformInto(c, name, count, &list, file, utf8);
    if (!m) return Fail(m.error());
    local = local * *m;
  }
  return local;
}

Result<pugi::xml_node> InstancedVisualScene(
    pugi::xml_node root, const IdIndex& ids,
    const std::string& file, std::string_view utf8, bool* instanced) {
  const pugi::xml_node instance = Child(Child(root, "scene"), "instance_visual_scene");
  *instanced = static_cast<bool>(instance);
  if (!instance) return Child(Child(root, "library_visual_scenes"), "visual_scene");
  const pugi::xml_node scene = ByUrl(ids, Attr(instance, "url"));
  if (!Is(scene, "visual_scene")) {
    return Fail(At(ErrorCode::kParse,
                   "<instance_visual_scene url=\"" + Attr(instance, "url") +
                       "\"> names no <visual_scene>",
                   file, utf8, instance));
  }
  return scene;
}

Result<void> LoadDocument(std::string_view bytes, const std::string& file,
                          pugi::xml_document* doc, std::string* storage,
                          std::string_view* utf8) {
  if (bytes.size() >= 4 && bytes.substr(0, 4) == std::string_view("PK\x03\x04", 4)) {
    return Fail(Error{ErrorCode::kUnsupported,
                      "a zip archive (.zae): core reads no zip; extract the "
                      "document that manifest.xml names (the posebridge CLI "
                      "does) and read that",
                      file, 0, 0, 0, {}});
  }
  ax::TextEncoding encoding;
  auto text = ax::DecodeToUtf8View(bytes, &encoding, storage, file);
  if (!text) return Fail(text.error());
  *utf8 = *text;
  auto loaded = ax::LoadUtf8(doc, *utf8, file);
  if (!loaded) return Fail(loaded.error());
  const pugi::xml_node root = doc->document_element();
  if (!Is(root, "COLLADA")) {
    return Fail(At(ErrorCode::kParse,
                   "not a COLLADA document: the root element is <" +
                       std::string(root.name()) + ">",
                   file, *utf8, root));
  }
  return {};
}

Result<Header> ReadHeader(pugi::xml_node root, const std::string& file,
                          std::string_view utf8, std::vector<std::string>* notes) {
  Header out;
  const std::string xmlns = Attr(root, "xmlns");
  out.version_attribute = Attr(root, "version");
  const std::string& v = out.version_attribute;
  if (xmlns == kNamespace141) {
    out.version = "1.4.1";
    if (!v.empty() && v.rfind("1.4", 0) != 0) {
      notes->push_back("the root's version=\"" + v +
                       "\" does not match its COLLADA 1.4 namespace; read as 1.4.1");
    }
  } else if (xmlns == kNamespace150) {
    out.version = "1.5.0";
    if (!v.empty() && v.rfind("1.5", 0) != 0) {
      notes->push_back("the root's version=\"" + v +
                       "\" does not match its COLLADA 1.5 namespace; read as 1.5.0");
    }
  } else if (xmlns.empty() && (v.rfind("1.4", 0) == 0 || v.rfind("1.5", 0) == 0)) {
    out.version = v.rfind("1.4", 0) == 0 ? "1.4.1" : "1.5.0";
    notes->push_back("the root element has no COLLADA namespace; read as " +
                     out.version + " from version=\"" + v + "\"");
  } else {
    return Fail(At(ErrorCode::kUnsupported,
                   "COLLADA version \"" + v + "\" (namespace \"" + xmlns +
                       "\") is not supported: posebridge reads COLLADA 1.4.x "
                       "(" + std::string(kNamespace141) + ") and 1.5 (" +
                       std::string(kNamespace150) + ")",
                   file, utf8, root));
  }

  const pugi::xml_node asset = Child(root, "asset");
  const pugi::xml_node unit = Child(asset, "unit");
  const std::string meter = Attr(unit, "meter");
  if (!ax::TrimXmlSpace(meter).empty()) {
    double m = 0.0;
    if (!ax::ParseFiniteDouble(meter, &m) || m <= 0.0) {
      return Fail(At(ErrorCode::kParse,
                     "<unit meter=\"" + meter +
                         "\"> is not a positive finite number",
                     file, utf8, unit));
    }
    out.unit_m = m;
  }
  const pugi::xml_node up = Child(asset, "up_axis");
  const std::string up_text = Text(up);
  const std::string_view axis = ax::TrimXmlSpace(up_text);
  if (axis == "X_UP") {
    out.up_axis = ColladaUpAxis::kX;
  } else if (axis == "Z_UP") {
    out.up_axis = ColladaUpAxis::kZ;
  } else if (axis == "Y_UP" || axis.empty()) {
    out.up_axis = ColladaUpAxis::kY;
  } else {
    return Fail(At(ErrorCode::kParse,
                   "<up_axis> is \"" + std::string(axis) +
                       "\"; COLLADA allows X_UP, Y_UP and Z_UP",
                   file, utf8, up));
  }
  // COLLADA: X_UP has right -Y, up +X, in +Z; Z_UP has right +X, up +Z,
  // in -Y. Model space is Y_UP (right +X, up +Y, in +Z).
  Mat3 axes = Mat3::Identity();
  if (out.up_axis == ColladaUpAxis::kX) {
    axes << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  } else if (out.up_axis == ColladaUpAxis::kZ) {
    axes << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  }
  out.document_to_model = Linear(out.unit_m * axes);
  return out;
}

void IdIndex::Add(std::string_view id, pugi::xml_node node) {
  if (id.empty()) return;
  if (2 * (size_ + 1) > entries_.size()) Grow();
  const size_t hash = std::hash<std::string_view>()(id);
  const size_t mask = entries_.size() - 1;
  for (size_t i = hash & mask;; i = (i + 1) & mask) {
    Entry& e = entries_[i];
    if (e.id == nullptr) {
      e = Entry{id.data(), id.size(), hash, node};
      ++size_;
      return;
    }
    if (e.hash == hash && std::string_view(e.id, e.length) == id) return;
  }
}

pugi::xml_node IdIndex::Find(std::string_view id) const {
  if (entries_.empty() || id.empty()) return {};
  const size_t hash = std::hash<std::string_view>()(id);
  const size_t mask = entries_.size() - 1;
  for (size_t i = hash & mask;; i = (i + 1) & mask) {
    const Entry& e = entries_[i];
    if (e.id == nullptr) return {};
    if (e.hash == hash && std::string_view(e.id, e.length) == id) return e.node;
  }
}

void IdIndex::Grow() {
  std::vector<Entry> old = std::move(entries_);
  entries_.assign(old.empty() ? 64 : 2 * old.size(), Entry{});
  const size_t mask = entries_.size() - 1;
  for (const Entry& e : old) {
    if (e.id == nullptr) continue;
    size_t i = e.hash & mask;
    while (entries_[i].id != nullptr) i = (i + 1) & mask;
    entries_[i] = e;
  }
}

pugi::xml_node ByUrl(const IdIndex& ids,
                     std::string_view url) {
  url = ax::TrimXmlSpace(url);
  if (url.size() < 2 || url[0] != '#') return {};
  return ids.Find(url.substr(1));
}

namespace {

// pugixml's own traversal (iterative, inside the library) calls this once
// per node below the root, which costs a few calls into the library per
// node instead of one per step of a walk and per attribute.
class IdIndexer : public pugi::xml_tree_walker {
 public:
  explicit IdIndexer(IdIndex* ids) : ids_(ids) {}
  bool for_each(pugi::xml_node& node) override {
    if (node.type() == pugi::node_element) Add(node);
    return true;
  }
  void Add(pugi::xml_node node) {
    ids_->Add(node.attribute("id").value(), node);  // the first one wins
  }

 private:
  IdIndex* ids_;
};

}  // namespace

IdIndex IndexIds(pugi::xml_node root) {
  IdIndex ids;
  IdIndexer indexer(&ids);
  if (root.type() == pugi::node_element) indexer.Add(root);
  root.traverse(indexer);
  return ids;
}

const LineIndex& ParsedDocument::lines() const {
  std::call_once(lines_once_, [this] { lines_.emplace(utf8); });
  return *lines_;
}

int NodeTrees::Find(pugi::xml_node node) const {
  const auto it = index.find(node.internal_object());
  return it == index.end() ? -1 : it->second;
}

namespace {

// The transform elements of tree node `n` (the trees' last node), their
// numbers onto the trees' values, up to the first that does not read.
void ReadTreeNodeElements(pugi::xml_node n, std::string* storage, NodeTrees* trees) {
  NodeTrees::Node& node = trees->nodes.back();
  node.first_element = trees->elements.size();
  const size_t first_value = trees->values.size();
  NumberList list;
  list.values.swap(trees->values);  // read onto the end of the trees' values
  for (pugi::xml_node c = n.first_child(); c; c = c.next_sibling()) {
    if (c.type() != pugi::node_element) continue;
    const std::string_view kind = LocalName(c);
    const size_t expected = TransformValueCount(kind);
    if (expected == 0) continue;
    const size_t first = list.values.size();
    if (first - first_value + expected > static_cast<size_t>(std::numeric_limits<int>::max())) {
      node.problem = NodeTrees::Problem{
          ErrorCode::kUnsupported,
          "the node's transform elements hold more than " +
              std::to_string(std::numeric_limits<int>::max()) + " numbers",
          n};
      break;
    }
    ReadNumberList(TextView(c, storage), &list, expected);
    if (std::string problem = ElementNumbersProblem(kind, expected, list, first);
        !problem.empty()) {
      node.problem = NodeTrees::Problem{ErrorCode::kParse, std::move(problem), c};
      list.values.resize(first);
      break;
    }
    trees->elements.push_back(NodeTrees::Element{c, kind, first, expected});
  }
  list.values.swap(trees->values);
  node.element_count = trees->elements.size() - node.first_element;
}

NodeTrees ReadNodeTrees(const ParsedDocument& doc) {
  NodeTrees trees;
  struct Pending {
    pugi::xml_node node;
    int parent;
    bool in_visual_scene;
  };
  // Pre-order with a stack: children go on last first, so that nodes come
  // off in document order (parents before children).
  std::vector<Pending> stack;
  const auto push_nodes = [&stack](pugi::xml_node holder, int parent, bool in_visual_scene) {
    for (pugi::xml_node c = holder.last_child(); c; c = c.previous_sibling()) {
      if (Is(c, "node")) stack.push_back(Pending{c, parent, in_visual_scene});
    }
  };
  std::string storage;
  const auto read_trees = [&](pugi::xml_node holder, bool in_visual_scene) {
    push_nodes(holder, -1, in_visual_scene);
    while (!stack.empty()) {
      const Pending p = stack.back();
      stack.pop_back();
      const int index = static_cast<int>(trees.nodes.size());
      trees.index.emplace(p.node.internal_object(), index);
      NodeTrees::Node& node = trees.nodes.emplace_back();
      node.xml = p.node;
      node.parent = p.parent;
      node.in_visual_scene = p.in_visual_scene;
      ReadTreeNodeElements(p.node, &storage, &trees);
      push_nodes(p.node, index, p.in_visual_scene);
    }
  };
  for (pugi::xml_node lib = doc.root.first_child(); lib; lib = lib.next_sibling()) {
    if (Is(lib, "library_nodes")) {
      read_trees(lib, false);
    } else if (Is(lib, "library_visual_scenes")) {
      for (pugi::xml_node scene = lib.first_child(); scene; scene = scene.next_sibling()) {
        if (Is(scene, "visual_scene")) read_trees(scene, true);
      }
    }
  }
  return trees;
}

}  // namespace

const NodeTrees& ParsedDocument::node_trees() const {
  std::call_once(trees_once_,
                 [this] { trees_ = std::make_unique<NodeTrees>(ReadNodeTrees(*this)); });
  return *trees_;
}

Result<Mat4> TreeNodeLocal(const ParsedDocument& doc, pugi::xml_node node) {
  const NodeTrees& trees = doc.node_trees();
  const int i = trees.Find(node);
  if (i < 0) return NodeLocalMatrix(node, doc.file, doc.utf8);
  const NodeTrees::Node& n = trees.nodes[static_cast<size_t>(i)];
  Mat4 local = Mat4::Identity();
  for (size_t k = n.first_element; k < n.first_element + n.element_count; ++k) {
    const NodeTrees::Element& e = trees.elements[k];
    auto m = TransformMatrix(e.kind, trees.values.data() + e.first_value);
    if (!m) return Fail(At(ErrorCode::kParse, std::move(m.error()), doc.file, doc.utf8, e.xml));
    local = local * *m;
  }
  if (n.problem) return Fail(TreeNodeError(doc, *n.problem));
  return local;
}

Error TreeNodeError(const ParsedDocument& doc, const NodeTrees::Problem& problem) {
  return At(problem.code, problem.message, doc.file, doc.utf8, problem.at);
}

Result<void> ParseDocument(std::string_view bytes, ParsedDocument* out) {
  // LoadDocument decodes UTF-16 into its storage argument, which must not
  // be the text being decoded (out->storage, for owned text).
  std::string decoded;
  auto loaded = LoadDocument(bytes, out->file, &out->doc, &decoded, &out->utf8);
  if (!loaded) {
    out->utf8 = {};  // it may view `decoded`, which dies here
    return Fail(loaded.error());
  }
  if (!decoded.empty() && out->utf8.data() == decoded.data()) {
    out->storage = std::move(decoded);
    out->utf8 = out->storage;
  }
  out->root = out->doc.document_element();
  auto header = ReadHeader(out->root, out->file, out->utf8, &out->header_notes);
  if (!header) return Fail(header.error());
  out->header = std::move(header).value();
  out->ids = IndexIds(out->root);
  return {};
}

}  // namespace pb::collada_internal

#include "core/formats/anvil_annotation.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <pugixml.hpp>
#include <string>
#include <utility>

#include "core/formats/internal/anvil_xml.h"
#include "core/io/file.h"

namespace pb {
namespace {

using anvil_internal::FormatDouble;
using anvil_internal::ParseFiniteDouble;
using anvil_internal::ParseInt64;

bool Is(pugi::xml_node node, std::string_view name) {
  return node.type() == pugi::node_element && name == node.name();
}

bool IsTrackOrSet(pugi::xml_node node) {
  return Is(node, "track") || Is(node, "set");
}

// The <el>s of a track or set: its own, then (for subdivisions) those inside
// each <el-group>, in document order.
template <typename Fn>
void ForEachElement(pugi::xml_node track, Fn&& fn) {
  for (pugi::xml_node c = track.first_child(); c; c = c.next_sibling()) {
    if (Is(c, "el")) {
      fn(c);
    } else if (Is(c, "el-group")) {
      for (pugi::xml_node el : c.children("el")) fn(el);
    }
  }
}

std::optional<double> OptionalTime(pugi::xml_node el, const char* name) {
  double v = 0.0;
  const pugi::xml_attribute a = el.attribute(name);
  if (a && ParseFiniteDouble(a.value(), &v)) return v;
  return std::nullopt;
}

int64_t IndexOf(pugi::xml_node el) {
  int64_t index = 0;
  ParseInt64(el.attribute("index").value(), &index);
  return index;
}

void SetDouble(pugi::xml_node node, const char* name, double value) {
  node.append_attribute(name) = FormatDouble(value).c_str();
}

bool SameBits(const Vec3& a, const Vec3& b) {
  for (int i = 0; i < 3; ++i) {
    if (std::bit_cast<uint64_t>(a[i]) != std::bit_cast<uint64_t>(b[i]))
      return false;
  }
  return true;
}

}  // namespace

struct AnvilAnnotation::Impl {
  pugi::xml_document doc;
  // The parsed text as UTF-8 (original line ends): pugixml node offsets
  // index it, and errors turn them into lines and columns.
  std::string source;
  std::string file;
  anvil_internal::TextEncoding encoding;
  // What followed the root element in the file ("\n" or "\r\n\r\n" ...), with
  // LF line ends; ANVIL's own files differ here, so we keep it.
  std::string trailing = "\n";

  Error At(ErrorCode code, std::string message, pugi::xml_node node) const {
    return anvil_internal::NodeError(code, std::move(message), file, source,
                                     node);
  }
  Error Plain(ErrorCode code, std::string message) const {
    return Error{code, std::move(message), file, 0, 0, -1, {}};
  }

  pugi::xml_node Body() const { return doc.document_element().child("body"); }

  pugi::xml_node FindTrack(std::string_view name) const {
    for (pugi::xml_node t = Body().first_child(); t; t = t.next_sibling()) {
      if (IsTrackOrSet(t) && name == t.attribute("name").value()) return t;
    }
    return {};
  }

  Result<pugi::xml_node> FindElement(std::string_view track,
                                     int64_t index) const {
    const pugi::xml_node t = FindTrack(track);
    if (!t) {
      return tl::unexpected(Plain(ErrorCode::kNotFound,
                                  "no track \"" + std::string(track) + "\""));
    }
    pugi::xml_node found;
    int matches = 0;
    ForEachElement(t, [&](pugi::xml_node el) {
      if (IndexOf(el) == index) {
        if (matches++ == 0) found = el;
      }
    });
    if (matches == 0) {
      return tl::unexpected(
          Plain(ErrorCode::kNotFound, "track \"" + std::string(track) +
                                          "\" has no element with index " +
                                          std::to_string(index)));
    }
    if (matches > 1) {
      return tl::unexpected(At(ErrorCode::kInvalidArgument,
                               "track \"" + std::string(track) + "\" has " +
                                   std::to_string(matches) +
                                   " elements with index " +
                                   std::to_string(index),
                               found));
    }
    return found;
  }

  Result<void> Validate() const {
    const pugi::xml_node root = doc.document_element();
    if (!Is(root, "annotation")) {
      return Fail(
          At(ErrorCode::kParse,
             std::string("not an ANVIL annotation: the root element is <") +
                 root.name() + ">, expected <annotation>",
             root));
    }
    for (pugi::xml_node t = Body().first_child(); t; t = t.next_sibling()) {
      if (!IsTrackOrSet(t)) continue;
      if (std::string_view(t.attribute("name").value()).empty()) {
        return Fail(At(ErrorCode::kParse,
                       std::string("<") + t.name() + "> has no name", t));
      }
      Result<void> status;
      ForEachElement(t, [&](pugi::xml_node el) {
        if (!status) return;
        int64_t index = 0;
        const pugi::xml_attribute index_attr = el.attribute("index");
        if (!index_attr) {
          status = Fail(At(ErrorCode::kParse, "<el> has no index", el));
          return;
        }
        if (!ParseInt64(index_attr.value(), &index)) {
          status = Fail(At(ErrorCode::kParse,
                           std::string("index \"") + index_attr.value() +
                               "\" is not an integer",
                           el));
          return;
        }
        for (const char* name : {"start", "end", "time"}) {
          const pugi::xml_attribute a = el.attribute(name);
          double v = 0.0;
          if (a && !ParseFiniteDouble(a.value(), &v)) {
            status = Fail(At(ErrorCode::kParse,
                             std::string(name) + " \"" + a.value() +
                                 "\" is not a finite number",
                             el));
            return;
          }
        }
      });
      if (!status) return status;
    }
    return {};
  }
};

AnvilAnnotation::AnvilAnnotation(std::unique_ptr<Impl> impl)
    : impl_(std::move(impl)) {}
AnvilAnnotation::AnvilAnnotation(AnvilAnnotation&&) noexcept = default;
AnvilAnnotation& AnvilAnnotation::operator=(AnvilAnnotation&&) noexcept =
    default;
AnvilAnnotation::~AnvilAnnotation() = default;

Result<AnvilAnnotation> AnvilAnnotation::Load(const std::string& path) {
  Result<std::string> bytes = ReadFile(path);
  if (!bytes) return tl::unexpected(bytes.error());
  return Parse(*bytes, path);
}

Result<AnvilAnnotation> AnvilAnnotation::Parse(
    std::string_view bytes, const std::string& file_for_errors) {
  auto impl = std::make_unique<Impl>();
  impl->file = file_for_errors;
  Result<std::string> text =
      anvil_internal::DecodeToUtf8(bytes, &impl->encoding, file_for_errors);
  if (!text) return tl::unexpected(text.error());
  impl->source = std::move(*text);
  if (auto r =
          anvil_internal::LoadUtf8(&impl->doc, impl->source, file_for_errors);
      !r) {
    return tl::unexpected(r.error());
  }
  if (auto r = impl->Validate(); !r) return tl::unexpected(r.error());
  const std::string_view src = impl->source;
  const size_t last = src.find_last_not_of(" \t\r\n");
  impl->trailing.clear();
  if (last != std::string_view::npos) {
    for (char c : src.substr(last + 1)) {
      if (c != '\r') impl->trailing.push_back(c);
    }
  }
  return AnvilAnnotation(std::move(impl));
}

AnvilAnnotation AnvilAnnotation::Create(const std::string& spec_src,
                                        const std::string& video_src) {
  auto impl = std::make_unique<Impl>();
  pugi::xml_document& doc = impl->doc;
  pugi::xml_node decl = doc.append_child(pugi::node_declaration);
  decl.append_attribute("version") = "1.0";
  decl.append_attribute("encoding") = "UTF-8";
  pugi::xml_node root = doc.append_child("annotation");
  pugi::xml_node head = root.append_child("head");
  head.append_child("specification").append_attribute("src") = spec_src.c_str();
  pugi::xml_node video = head.append_child("video");
  video.append_attribute("src") = video_src.c_str();
  video.append_attribute("master") = "true";
  // ANVIL's own files record their encoding here too.
  pugi::xml_node info = head.append_child("info");
  info.append_attribute("key") = "encoding";
  info.append_attribute("type") = "String";
  info.text() = "UTF8";
  root.append_child("body");
  return AnvilAnnotation(std::move(impl));
}

std::string AnvilAnnotation::specification_src() const {
  return impl_->doc.document_element()
      .child("head")
      .child("specification")
      .attribute("src")
      .value();
}

std::vector<AnvilTrackInfo> AnvilAnnotation::Tracks() const {
  std::vector<AnvilTrackInfo> tracks;
  for (pugi::xml_node t = impl_->Body().first_child(); t;
       t = t.next_sibling()) {
    if (!IsTrackOrSet(t)) continue;
    AnvilTrackInfo info;
    info.name = t.attribute("name").value();
    info.type = Is(t, "set") ? "set" : t.attribute("type").value();
    ForEachElement(t, [&](pugi::xml_node el) {
      info.elements.push_back(
          AnvilElementInfo{IndexOf(el), OptionalTime(el, "start"),
                           OptionalTime(el, "end"), OptionalTime(el, "time")});
    });
    tracks.push_back(std::move(info));
  }
  return tracks;
}

Result<std::vector<AnvilElementDetail>> AnvilAnnotation::ElementDetails(
    std::string_view track) const {
  const pugi::xml_node t = impl_->FindTrack(track);
  if (!t) {
    return Fail(impl_->Plain(ErrorCode::kNotFound,
                             "no track \"" + std::string(track) + "\""));
  }
  auto optional_index = [](pugi::xml_node node,
                           const char* name) -> std::optional<int64_t> {
    int64_t v = 0;
    const pugi::xml_attribute a = node.attribute(name);
    if (a && ParseInt64(a.value(), &v)) return v;
    return std::nullopt;
  };
  std::vector<AnvilElementDetail> details;
  ForEachElement(t, [&](pugi::xml_node el) {
    AnvilElementDetail d;
    d.info = AnvilElementInfo{IndexOf(el), OptionalTime(el, "start"),
                              OptionalTime(el, "end"), OptionalTime(el, "time")};
    d.start_index = optional_index(el, "start");
    d.end_index = optional_index(el, "end");
    d.ref_index = optional_index(el, "ref");
    if (Is(el.parent(), "el-group")) {
      d.group_ref = optional_index(el.parent(), "ref");
    }
    for (pugi::xml_node a : el.children("attribute")) {
      AnvilAttributeValue value;
      value.name = a.attribute("name").value();
      for (pugi::xml_node c = a.first_child(); c; c = c.next_sibling()) {
        if (c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata) {
          value.text += c.value();
        } else if (Is(c, "value-link")) {
          int64_t index = 0;
          if (ParseInt64(c.attribute("ref-index").value(), &index)) {
            value.links.push_back(
                AnvilValueLink{c.attribute("ref-track").value(), index});
          }
        } else if (c.type() == pugi::node_element) {
          value.has_other_elements = true;
        }
      }
      value.text = std::string(anvil_internal::TrimXmlSpace(value.text));
      d.attributes.push_back(std::move(value));
    }
    details.push_back(std::move(d));
  });
  return details;
}

std::string AnvilAnnotation::TrackRef(std::string_view track) const {
  const pugi::xml_node t = impl_->FindTrack(track);
  return Is(t, "track") ? t.attribute("ref").value() : "";
}

std::string AnvilAnnotation::HeadInfo(std::string_view key) const {
  const pugi::xml_node head = impl_->doc.document_element().child("head");
  for (pugi::xml_node info : head.children("info")) {
    if (key == info.attribute("key").value()) {
      return std::string(anvil_internal::TrimXmlSpace(info.text().get()));
    }
  }
  return "";
}

std::string AnvilAnnotation::master_video_src() const {
  const pugi::xml_node head = impl_->doc.document_element().child("head");
  for (pugi::xml_node v : head.children("video")) {
    if (std::string_view(v.attribute("master").value()) == "true") {
      return v.attribute("src").value();
    }
  }
  return head.child("video").attribute("src").value();
}

Result<void> AnvilAnnotation::AddElement(std::string_view track, int64_t index,
                                         double start_s, double end_s) {
  Impl& m = *impl_;
  if (index < 0) {
    return Fail(
        m.Plain(ErrorCode::kInvalidArgument,
                "element index " + std::to_string(index) + " is negative"));
  }
  if (!std::isfinite(start_s) || !std::isfinite(end_s) || end_s < start_s) {
    return Fail(m.Plain(
        ErrorCode::kInvalidArgument,
        "element times must be finite with start <= end (start " +
            FormatDouble(start_s) + ", end " + FormatDouble(end_s) + ")"));
  }
  pugi::xml_node t = m.FindTrack(track);
  if (t && Is(t, "set")) {
    return Fail(m.At(
        ErrorCode::kUnsupported,
        "\"" + std::string(track) + "\" is a set; its elements have no times",
        t));
  }
  if (!t) {
    pugi::xml_node root = m.doc.document_element();
    pugi::xml_node body = root.child("body");
    if (!body) body = root.append_child("body");
    t = body.append_child("track");
    t.append_attribute("name") = std::string(track).c_str();
    t.append_attribute("type") = "primary";
  }
  const std::string_view type = t.attribute("type").value();
  if (type == "primarypoint" || type == "subdivision" || t.child("el-group")) {
    return Fail(m.At(ErrorCode::kUnsupported,
                     "cannot add a start/end element to the " +
                         std::string(type) + " track \"" + std::string(track) +
                         "\"",
                     t));
  }
  pugi::xml_node before;
  for (pugi::xml_node el : t.children("el")) {
    if (IndexOf(el) == index) {
      return Fail(m.At(ErrorCode::kInvalidArgument,
                       "track \"" + std::string(track) +
                           "\" already has an element " + "with index " +
                           std::to_string(index),
                       el));
    }
    const std::optional<double> start = OptionalTime(el, "start");
    if (!before && start && *start > start_s) before = el;
  }
  pugi::xml_node el =
      before ? t.insert_child_before("el", before) : t.append_child("el");
  el.append_attribute("index") = std::to_string(index).c_str();
  SetDouble(el, "start", start_s);
  SetDouble(el, "end", end_s);
  return {};
}

Result<KeyPoseTrack> AnvilAnnotation::ReadKeyPoses(
    const Skeleton& skeleton, std::string_view track, int64_t element_index,
    std::string_view attribute) const {
  const Impl& m = *impl_;
  Result<pugi::xml_node> el = m.FindElement(track, element_index);
  if (!el) return tl::unexpected(el.error());
  pugi::xml_node attr;
  for (pugi::xml_node a : el->children("attribute")) {
    if (attribute == a.attribute("name").value()) {
      attr = a;
      break;
    }
  }
  if (!attr) {
    return tl::unexpected(m.At(ErrorCode::kNotFound,
                               "element " + std::to_string(element_index) +
                                   " of track \"" + std::string(track) +
                                   "\" has no attribute \"" +
                                   std::string(attribute) + "\"",
                               *el));
  }
  if (anvil_internal::HasNonWhitespaceText(attr)) {
    return tl::unexpected(m.At(ErrorCode::kParse,
                               "attribute \"" + std::string(attribute) +
                                   "\" holds text, not <pose> elements",
                               attr));
  }
  auto parse_error = [&](std::string message, pugi::xml_node node) {
    return tl::unexpected(m.At(ErrorCode::kParse, std::move(message), node));
  };
  // Reads the named finite number attributes of `node` into `out`.
  auto read_numbers = [&](pugi::xml_node node,
                          std::initializer_list<const char*> names,
                          double* out) -> Result<void> {
    for (const char* name : names) {
      const pugi::xml_attribute a = node.attribute(name);
      if (!a) {
        return parse_error(std::string("<") + node.name() + "> has no " + name,
                           node);
      }
      if (!ParseFiniteDouble(a.value(), out)) {
        return parse_error(std::string("<") + node.name() + "> " + name +
                               " \"" + a.value() + "\" is not a finite number",
                           node);
      }
      ++out;
    }
    return {};
  };

  KeyPoseTrack keys;
  const auto num_joints = static_cast<size_t>(skeleton.num_joints());
  for (pugi::xml_node p = attr.first_child(); p; p = p.next_sibling()) {
    if (p.type() != pugi::node_element) continue;
    if (!Is(p, "pose")) {
      return parse_error(std::string("unexpected <") + p.name() +
                             "> in a pose attribute (expected <pose>)",
                         p);
    }
    KeyPose key;
    if (auto r = read_numbers(p, {"time"}, &key.time_s); !r)
      return tl::unexpected(r.error());
    if (const pugi::xml_attribute f = p.attribute("frame");
        f && !ParseInt64(f.value(), &key.frame)) {
      return parse_error(
          std::string("<pose> frame \"") + f.value() + "\" is not an integer",
          p);
    }
    key.pose = Pose::Rest(skeleton);
    std::vector<bool> seen(num_joints, false);
    bool seen_root = false;
    for (pugi::xml_node c = p.first_child(); c; c = c.next_sibling()) {
      if (c.type() != pugi::node_element) continue;
      if (Is(c, "joint")) {
        const std::string name = c.attribute("name").value();
        const std::optional<int> joint = skeleton.FindJoint(name);
        if (!joint) {
          return parse_error(name.empty() ? std::string("<joint> has no name")
                                          : "unknown joint \"" + name + "\"",
                             c);
        }
        const auto j = static_cast<size_t>(*joint);
        if (seen[j])
          return parse_error("joint \"" + name + "\" appears twice", c);
        seen[j] = true;
        double wxyz[4] = {0.0, 0.0, 0.0, 0.0};
        if (auto r = read_numbers(c, {"w", "x", "y", "z"}, wxyz); !r) {
          return tl::unexpected(r.error());
        }
        const Quat q = QuatFromWxyz(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
        if (wxyz[0] == 0.0 && wxyz[1] == 0.0 && wxyz[2] == 0.0 &&
            wxyz[3] == 0.0) {
          return parse_error(
              "joint \"" + name +
                  "\" has the all-zero quaternion (no orientation)",
              c);
        }
        if (!IsUnit(q)) {
          return parse_error(
              "joint \"" + name + "\" has a quaternion of length " +
                  FormatDouble(q.norm()) + ", not a unit quaternion",
              c);
        }
        key.pose.local_rotations[j] = q;
      } else if (Is(c, "root")) {
        if (seen_root) return parse_error("<pose> has two <root> elements", c);
        seen_root = true;
        double xyz[3] = {0.0, 0.0, 0.0};
        if (auto r = read_numbers(c, {"x", "y", "z"}, xyz); !r) {
          return tl::unexpected(r.error());
        }
        key.pose.root_translation_m = Vec3(xyz[0], xyz[1], xyz[2]);
      } else {
        return parse_error(std::string("unexpected <") + c.name() +
                               "> in a <pose> (expected <joint> or <root>)",
                           c);
      }
    }
    const auto existing = keys.keys();
    if (std::any_of(existing.begin(), existing.end(),
                    [&](const KeyPose& k) { return k.time_s == key.time_s; })) {
      return parse_error("two poses at time " + FormatDouble(key.time_s), p);
    }
    if (auto r = keys.Insert(skeleton, std::move(key)); !r) {
      return parse_error(r.error().message, p);
    }
  }
  return keys;
}

Result<void> AnvilAnnotation::WriteKeyPoses(const Skeleton& skeleton,
                                            std::string_view track,
                                            int64_t element_index,
                                            const KeyPoseTrack& keys,
                                            std::string_view attribute) {
  Impl& m = *impl_;
  Result<pugi::xml_node> found = m.FindElement(track, element_index);
  if (!found) return tl::unexpected(found.error());
  const auto num_joints = static_cast<size_t>(skeleton.num_joints());
  for (const KeyPose& k : keys.keys()) {
    if (k.pose.local_rotations.size() != num_joints) {
      return Fail(m.Plain(ErrorCode::kInvalidArgument,
                          "the key at " + FormatDouble(k.time_s) + " s has " +
                              std::to_string(k.pose.local_rotations.size()) +
                              " joint rotations, the skeleton has " +
                              std::to_string(num_joints)));
    }
  }
  pugi::xml_node el = *found;
  pugi::xml_node attr;
  for (pugi::xml_node a : el.children("attribute")) {
    if (attribute == a.attribute("name").value()) {
      attr = a;
      break;
    }
  }
  if (attr) {
    while (pugi::xml_node c = attr.first_child()) attr.remove_child(c);
  } else {
    attr = el.append_child("attribute");
    attr.append_attribute("name") = std::string(attribute).c_str();
  }
  anvil_internal::AppendKeyPoses(attr, skeleton, keys);
  return {};
}

namespace anvil_internal {

void AppendKeyPoses(pugi::xml_node attr, const Skeleton& skeleton, const KeyPoseTrack& keys) {
  const auto num_joints = static_cast<size_t>(skeleton.num_joints());
  const Vec3& rest_root = skeleton.rest_locals()[0].translation_m;
  for (const KeyPose& k : keys.keys()) {
    pugi::xml_node p = attr.append_child("pose");
    SetDouble(p, "time", k.time_s);
    p.append_attribute("frame") = std::to_string(k.frame).c_str();
    if (!SameBits(k.pose.root_translation_m, rest_root)) {
      pugi::xml_node r = p.append_child("root");
      SetDouble(r, "x", k.pose.root_translation_m.x());
      SetDouble(r, "y", k.pose.root_translation_m.y());
      SetDouble(r, "z", k.pose.root_translation_m.z());
    }
    for (size_t j = 0; j < num_joints; ++j) {
      const Quat& q = k.pose.local_rotations[j];
      pugi::xml_node joint = p.append_child("joint");
      joint.append_attribute("name") =
          skeleton.name(static_cast<int>(j)).c_str();
      SetDouble(joint, "w", q.w());
      SetDouble(joint, "x", q.x());
      SetDouble(joint, "y", q.y());
      SetDouble(joint, "z", q.z());
    }
  }
}

}  // namespace anvil_internal

std::string AnvilAnnotation::Serialize() const {
  std::string utf8 = anvil_internal::SaveUtf8(impl_->doc);
  const size_t last = utf8.find_last_not_of(" \t\r\n");
  utf8.resize(last == std::string::npos ? 0 : last + 1);
  utf8 += impl_->trailing;
  return anvil_internal::EncodeFromUtf8(utf8, impl_->encoding);
}

Result<void> AnvilAnnotation::Save(const std::string& path) const {
  return WriteFileAtomic(path, Serialize());
}

}  // namespace pb

#include "core/formats/anvil_spec.h"

#include <map>
#include <pugixml.hpp>
#include <set>
#include <utility>

#include "core/formats/internal/anvil_xml.h"
#include "core/io/file.h"

namespace pb {
namespace {

using anvil_internal::NodeError;
using anvil_internal::TrimXmlSpace;

constexpr const char* kDefaultSkeleton = "default";
constexpr std::string_view kRoot = "annotation-spec";
// ANVIL loads a spec with this misspelled root (see mySpec.xml in the shared
// conformance data), so we accept it too, with a warning.
constexpr std::string_view kMisspelledRoot = "annotaion-spec";

bool Is(pugi::xml_node node, std::string_view name) {
  return node.type() == pugi::node_element && name == node.name();
}

// The label of a <value-el>: its own text (not that of a nested <doc>),
// trimmed.
std::string ValueLabel(pugi::xml_node value_el) {
  std::string label;
  for (pugi::xml_node c = value_el.first_child(); c; c = c.next_sibling()) {
    if (c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata) {
      label += c.value();
    }
  }
  return std::string(TrimXmlSpace(label));
}

std::vector<std::string> ValueLabels(pugi::xml_node parent) {
  std::vector<std::string> labels;
  for (pugi::xml_node v : parent.children("value-el"))
    labels.push_back(ValueLabel(v));
  return labels;
}

class SpecReader {
 public:
  SpecReader(const std::string& file, std::string_view source)
      : file_(file), source_(source) {}

  Result<void> ReadHead(pugi::xml_node head) {
    for (pugi::xml_node def : head.children("valuetype-def")) {
      for (pugi::xml_node set : def.children("valueset")) {
        const std::string name = set.attribute("name").value();
        if (name.empty()) return Fail(Err("<valueset> has no name", set));
        valuesets_[name] = ValueLabels(set);
      }
    }
    return {};
  }

  Result<void> ReadBody(pugi::xml_node parent, const std::string& prefix) {
    for (pugi::xml_node n = parent.first_child(); n; n = n.next_sibling()) {
      if (n.type() != pugi::node_element) continue;
      if (Is(n, "group")) {
        const std::string name = n.attribute("name").value();
        if (name.empty()) return Fail(Err("<group> has no name", n));
        if (auto r = ReadBody(n, prefix + name + "."); !r) return r;
      } else if (Is(n, "track-spec") || Is(n, "set-spec")) {
        if (auto r = ReadTrack(n, prefix); !r) return r;
      }
      // Anything else (<doc>, future elements) is kept in the bytes only.
    }
    return {};
  }

  std::vector<AnvilTrackSpec> tracks;
  std::vector<std::string> warnings;

 private:
  Error Err(std::string message, pugi::xml_node node) const {
    return NodeError(ErrorCode::kParse, std::move(message), file_, source_,
                     node);
  }

  std::string Where(pugi::xml_node node) const {
    Error e = NodeError(ErrorCode::kParse, "", file_, source_, node);
    return "line " + std::to_string(e.line) + " (" + e.element_path + ")";
  }

  Result<void> ReadTrack(pugi::xml_node node, const std::string& prefix) {
    const bool is_set = Is(node, "set-spec");
    AnvilTrackSpec track;
    const std::string local = node.attribute("name").value();
    if (local.empty()) {
      return Fail(Err(std::string("<") + node.name() + "> has no name", node));
    }
    track.name = prefix + local;
    track.type = is_set ? "set" : node.attribute("type").value();
    track.ref = node.attribute("ref").value();
    if (track.type.empty()) {
      warnings.push_back("track-spec \"" + track.name + "\" has no type, at " +
                         Where(node));
    }
    std::set<std::string> seen;
    for (pugi::xml_node a : node.children("attribute")) {
      AnvilAttributeSpec attr;
      attr.name = a.attribute("name").value();
      if (attr.name.empty()) return Fail(Err("<attribute> has no name", a));
      if (!seen.insert(attr.name).second) {
        warnings.push_back("track \"" + track.name +
                           "\" declares attribute \"" + attr.name +
                           "\" twice, at " + Where(a));
      }
      attr.valuetype = a.attribute("valuetype").value();
      if (attr.valuetype == kTimestampedPoseValueType) {
        attr.skeleton = a.attribute("skeleton").value();
        if (attr.skeleton.empty()) attr.skeleton = kDefaultSkeleton;
      }
      if (a.child("value-el")) {
        attr.values = ValueLabels(a);
      } else if (auto it = valuesets_.find(attr.valuetype);
                 it != valuesets_.end()) {
        attr.values = it->second;
      }
      track.attributes.push_back(std::move(attr));
    }
    for (const AnvilTrackSpec& t : tracks) {
      if (t.name == track.name) {
        warnings.push_back("track \"" + track.name +
                           "\" is declared twice, at " + Where(node));
        break;
      }
    }
    tracks.push_back(std::move(track));
    return {};
  }

  const std::string& file_;
  std::string_view source_;
  std::map<std::string, std::vector<std::string>> valuesets_;
};

}  // namespace

const AnvilAttributeSpec* AnvilTrackSpec::FindAttribute(
    std::string_view attribute) const {
  for (const AnvilAttributeSpec& a : attributes) {
    if (a.name == attribute) return &a;
  }
  return nullptr;
}

Result<AnvilSpec> AnvilSpec::Load(const std::string& path) {
  Result<std::string> bytes = ReadFile(path);
  if (!bytes) return tl::unexpected(bytes.error());
  return Parse(*bytes, path);
}

Result<AnvilSpec> AnvilSpec::Parse(std::string_view bytes,
                                   const std::string& file_for_errors) {
  anvil_internal::TextEncoding encoding;
  Result<std::string> text =
      anvil_internal::DecodeToUtf8(bytes, &encoding, file_for_errors);
  if (!text) return tl::unexpected(text.error());
  pugi::xml_document doc;
  if (auto r = anvil_internal::LoadUtf8(&doc, *text, file_for_errors); !r) {
    return tl::unexpected(r.error());
  }
  AnvilSpec spec;
  const pugi::xml_node root = doc.document_element();
  const std::string_view root_name = root.name();
  if (root_name == kMisspelledRoot) {
    spec.warnings_.push_back(
        "root element is <" + std::string(kMisspelledRoot) + ">, expected <" +
        std::string(kRoot) + "> (accepted, as ANVIL does)");
  } else if (root_name != kRoot) {
    return Fail(NodeError(ErrorCode::kParse,
                          "not an ANVIL specification: the root element is <" +
                              std::string(root_name) + ">, expected <" +
                              std::string(kRoot) + ">",
                          file_for_errors, *text, root));
  }
  SpecReader reader(file_for_errors, *text);
  if (auto r = reader.ReadHead(root.child("head")); !r)
    return tl::unexpected(r.error());
  const pugi::xml_node body = root.child("body");
  if (!body) {
    spec.warnings_.push_back("the specification has no <body>, so no tracks");
  }
  if (auto r = reader.ReadBody(body, ""); !r) return tl::unexpected(r.error());
  spec.tracks_ = std::move(reader.tracks);
  spec.warnings_.insert(spec.warnings_.end(), reader.warnings.begin(),
                        reader.warnings.end());
  spec.bytes_ = std::string(bytes);
  return spec;
}

AnvilSpec AnvilSpec::MakePoseSpec(const std::string& track,
                                  const std::string& skeleton_or_empty) {
  const std::string skeleton = skeleton_or_empty.empty()
                                   ? std::string(kDefaultSkeleton)
                                   : skeleton_or_empty;
  pugi::xml_document doc;
  pugi::xml_node decl = doc.append_child(pugi::node_declaration);
  decl.append_attribute("version") = "1.0";
  decl.append_attribute("encoding") = "UTF-8";
  pugi::xml_node root = doc.append_child(std::string(kRoot).c_str());
  pugi::xml_node parent = root.append_child("body");
  std::string local = track;
  for (size_t dot = local.find('.'); dot != std::string::npos;
       dot = local.find('.')) {
    parent = parent.append_child("group");
    parent.append_attribute("name") = local.substr(0, dot).c_str();
    local.erase(0, dot + 1);
  }
  pugi::xml_node track_spec = parent.append_child("track-spec");
  track_spec.append_attribute("name") = local.c_str();
  track_spec.append_attribute("type") = "primary";
  pugi::xml_node attr = track_spec.append_child("attribute");
  attr.append_attribute("name") = "pose";
  attr.append_attribute("valuetype") =
      std::string(kTimestampedPoseValueType).c_str();
  attr.append_attribute("skeleton") = skeleton.c_str();

  AnvilSpec spec;
  spec.bytes_ = anvil_internal::SaveUtf8(doc);
  spec.tracks_.push_back(AnvilTrackSpec{
      track,
      "primary",
      "",
      {AnvilAttributeSpec{
          "pose", std::string(kTimestampedPoseValueType), skeleton, {}}}});
  return spec;
}

const AnvilTrackSpec* AnvilSpec::FindTrack(std::string_view name) const {
  for (const AnvilTrackSpec& t : tracks_) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

Result<void> AnvilSpec::Save(const std::string& path) const {
  return WriteFileAtomic(path, bytes_);
}

}  // namespace pb

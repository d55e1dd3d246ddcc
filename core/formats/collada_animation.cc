#include "core/formats/collada_animation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <unordered_map>
#include <unordered_set>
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

// Frame-number rounding slack, as in collada_writer.cc.
constexpr double kFrameEpsilon = 1e-9;
// At most this many matrices (samples x joints) per SampleColladaAnimation.
constexpr double kMaxSampledMatrices = 10'000'000.0;

using ax::Quoted;

// A <source> read through its accessor.
struct SourceData {
  int64_t count = 0;
  int64_t stride = 1;
  std::vector<double> numbers;      // count * stride, for float_array
  // For a Name_array (only INTERPOLATION reads one): count * stride
  // interpolations, -1 for a name posebridge does not read (the token is
  // looked up again for the error, at `first_name` + its index).
  std::vector<int8_t> interpolations;
  size_t first_name = 0;
  pugi::xml_node array;             // the array element (for errors)
  // The channel (index into ColladaAnimations::channels) that `numbers`
  // were moved into as its values, or -1 while they are here.
  int taken_by = -1;
};

// The interpolation each token of a Name_array names, as a
// ColladaInterpolation value, or -1 for another name.
std::vector<int8_t> InterpolationCodes(std::string_view text) {
  const std::vector<std::string_view> names = Tokens(text);
  std::vector<int8_t> codes(names.size(), -1);
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == "LINEAR") codes[i] = static_cast<int8_t>(ColladaInterpolation::kLinear);
    else if (names[i] == "STEP") codes[i] = static_cast<int8_t>(ColladaInterpolation::kStep);
    else if (names[i] == "BEZIER") codes[i] = static_cast<int8_t>(ColladaInterpolation::kBezier);
    else if (names[i] == "HERMITE") codes[i] = static_cast<int8_t>(ColladaInterpolation::kHermite);
  }
  return codes;
}

class AnimationReader {
 public:
  AnimationReader(const ParsedDocument& doc, const ColladaAnimationOptions& options)
      : doc_(doc), file_(doc.file), utf8_(doc.utf8), lines_(doc.lines()), ids_(doc.ids),
        options_(options), node_index_(doc.node_trees().index) {}

  Result<ColladaAnimations> Run();

 private:
  Error ErrorAt(ErrorCode code, std::string message, pugi::xml_node node) const {
    return At(code, std::move(message), file_, utf8_, node);
  }
  void Note(std::string note) { out_.notes.push_back(std::move(note)); }
  pugi::xml_node ById(std::string_view url) const;
  Result<void> ReadNodes();
  Result<void> ReadAnimation(pugi::xml_node animation, const std::string& id,
                             int depth);
  Result<void> ReadChannel(pugi::xml_node channel, const std::string& animation_id);
  // The source an <input> names, parsed once and cached; `current` is the
  // channel being read (see Restore).
  Result<SourceData*> ReadSource(pugi::xml_node input, bool names,
                                 const ColladaChannel& current);
  void Restore(SourceData* d, const ColladaChannel& current) const;
  Result<void> Charge(const SourceData& d, pugi::xml_node accessor);
  Result<void> ResolveTarget(pugi::xml_node channel, ColladaChannel* c, bool* skip);
  // FindSid(start, sid) for `start` at or below the <node> `scope` (the
  // element a target's id names), sparing the search when `sid` has a '.'
  // or '(' (where a member selector starts) and no gathered element has it.
  pugi::xml_node FindSidPart(pugi::xml_node scope, pugi::xml_node start,
                             std::string_view sid);
  Result<void> ReadClips(pugi::xml_node root);

  const ParsedDocument& doc_;
  const std::string& file_;
  std::string_view utf8_;  // the document as UTF-8
  const LineIndex& lines_;
  const IdIndex& ids_;
  ColladaAnimationOptions options_;
  ColladaAnimations out_;
  // <node> element -> its index in out_.nodes (the node trees' index).
  const std::unordered_map<const void*, int>& node_index_;
  // Transform element -> its index in its node's elements, for the nodes
  // that channels target (filled on a node's first channel: most elements
  // are never animated).
  std::unordered_map<const void*, int> element_index_;
  std::vector<bool> elements_indexed_;  // per node of out_.nodes
  // <animation> element -> the channels it holds, [first, last).
  std::unordered_map<const void*, std::pair<int, int>> animation_channels_;
  int64_t values_ = 0;  // source values stored, over every use of every source
  // Parsed <source>s, by (element, as names): channels often share one, and
  // re-reading a large array for each would be quadratic.
  std::unordered_map<const void*, SourceData> sources_[2];
  // The element sids that have a '.' or '(' (almost always none) below the
  // <node>s that targets name so far, and those nodes and the ones below
  // them (each gathered with everything below it). A part of a target with
  // a '.' ("rotateX.ANGLE") is first looked up as a whole sid, which would
  // otherwise search the node's whole subtree for every channel: quadratic
  // in a chain of joints. Gathering visits each element below the targeted
  // nodes once, whatever the order of the channels; the search still runs
  // when a gathered element anywhere has the sid.
  std::unordered_set<std::string_view> selector_sids_;  // views into the document
  std::unordered_set<const void*> walked_;               // <node> elements
  int64_t clip_channels_ = 0;  // channel entries over all clips
  bool noted_missing_tangents_ = false;
  bool noted_missing_interpolation_ = false;
};

pugi::xml_node AnimationReader::ById(std::string_view url) const { return ByUrl(ids_, url); }

// The document's node trees (NodeTrees: read once per document, their
// numbers shared with the skeleton and geometry readers), with the names,
// sids and lines the channels and callers look up; the first node whose
// transform elements do not read, in document order, is the error.
Result<void> AnimationReader::ReadNodes() {
  const NodeTrees& trees = doc_.node_trees();
  out_.nodes.reserve(trees.nodes.size());
  size_t line_cursor = 0;
  for (const NodeTrees::Node& t : trees.nodes) {
    if (t.problem) return Fail(TreeNodeError(doc_, *t.problem));
    ColladaNode& node = out_.nodes.emplace_back();
    const NodeNames names = NamesOf(t.xml);
    node.id = names.id;
    node.sid = names.sid;
    node.name = names.name;
    node.line = lines_.LineOf(t.xml, &line_cursor);
    node.parent = t.parent;
    node.in_visual_scene = t.in_visual_scene;
    if (t.element_count == 0) continue;
    const auto first = trees.elements.begin() + static_cast<ptrdiff_t>(t.first_element);
    const auto last = first + static_cast<ptrdiff_t>(t.element_count);
    const size_t first_value = first->first_value;
    node.elements.reserve(t.element_count);
    for (auto e = first; e != last; ++e) {
      ColladaTransformElement& out = node.elements.emplace_back();
      out.kind = std::string(e->kind);
      out.sid = e->xml.attribute("sid").value();
      out.line = lines_.LineOf(e->xml, &line_cursor);
      out.first = static_cast<int>(e->first_value - first_value);
      out.count = static_cast<int>(e->count);
    }
    const auto values = trees.values.begin();
    node.values.assign(values + static_cast<ptrdiff_t>(first_value),
                       values + static_cast<ptrdiff_t>((last - 1)->first_value + (last - 1)->count));
  }
  return {};
}

// An OUTPUT source's numbers move into the first channel that reads them
// (each channel usually has its own sources, so nothing is copied); a later
// read of the same source copies them back from that channel, which may be
// the one being read.
void AnimationReader::Restore(SourceData* d, const ColladaChannel& current) const {
  if (d->taken_by < 0) return;
  const auto i = static_cast<size_t>(d->taken_by);
  d->numbers = i < out_.channels.size() ? out_.channels[i].values : current.values;
  d->taken_by = -1;
}

Result<SourceData*> AnimationReader::ReadSource(pugi::xml_node input, bool names,
                                                const ColladaChannel& current) {
  const std::string_view semantic = AttrView(input, "semantic");
  const std::string_view url = AttrView(input, "source");
  const pugi::xml_node source = ById(url);
  if (!Is(source, "source")) {
    return Fail(ErrorAt(ErrorCode::kParse,
                        "<input semantic=" + Quoted(semantic) + " source=" +
                            Quoted(url) + "> names no <source>",
                        input));
  }
  const pugi::xml_node accessor = Child(Child(source, "technique_common"), "accessor");
  if (!accessor) {
    return Fail(ErrorAt(ErrorCode::kParse,
                        "<source id=" + Quoted(Attr(source, "id")) +
                            "> has no <technique_common><accessor>",
                        source));
  }
  if (auto hit = sources_[names].find(source.internal_object()); hit != sources_[names].end()) {
    if (auto charged = Charge(hit->second, accessor); !charged) return Fail(charged.error());
    Restore(&hit->second, current);
    return &hit->second;
  }
  SourceData d;
  const std::string_view array_url = AttrView(accessor, "source");
  d.array = ById(array_url);
  if (!d.array) {
    // Some exporters leave out the accessor's source; the source's only
    // array is meant.
    if (array_url.empty()) d.array = Child(source, names ? "Name_array" : "float_array");
  }
  const char* want = names ? "Name_array" : "float_array";
  if (!Is(d.array, want)) {
    return Fail(ErrorAt(ErrorCode::kParse,
                        "<accessor source=" + Quoted(array_url) + "> names no <" +
                            want + "> (the " + std::string(semantic) + " source needs one)",
                        accessor));
  }
  auto read_int = [&](const char* attr, int64_t fallback, int64_t min,
                      int64_t* value) -> Result<void> {
    const std::string_view text = AttrView(accessor, attr);
    if (ax::TrimXmlSpace(text).empty()) {
      *value = fallback;
      return {};
    }
    if (!ax::ParseInt64(text, value) || *value < min) {
      return Fail(ErrorAt(ErrorCode::kParse,
                          "<accessor " + std::string(attr) + "=" + Quoted(text) +
                              "> is not an integer >= " + std::to_string(min),
                          accessor));
    }
    return {};
  };
  int64_t offset = 0;
  if (auto r = read_int("count", -1, 0, &d.count); !r) return Fail(r.error());
  if (auto r = read_int("stride", 1, 1, &d.stride); !r) return Fail(r.error());
  if (auto r = read_int("offset", 0, 0, &offset); !r) return Fail(r.error());
  if (d.count < 0) {
    return Fail(ErrorAt(ErrorCode::kParse, "<accessor> has no count", accessor));
  }
  std::string storage;
  const std::string_view text = TextView(d.array, &storage);
  // Names are split below; numbers are read here in one pass, and only the
  // accessor's range of them has to be numbers.
  NumberList list;
  std::vector<int8_t> codes;  // one per token of a Name_array
  if (names) {
    codes = InterpolationCodes(text);
  } else {
    // The array's count attribute, when it is right, saves regrowing.
    int64_t declared = 0;
    if (!ax::ParseInt64(AttrView(d.array, "count"), &declared)) declared = 0;
    ReadNumberList(text, &list, static_cast<size_t>(std::max<int64_t>(declared, 0)));
  }
  const auto size =
      static_cast<int64_t>(names ? codes.size() : list.values.size());
  // offset + count * stride <= size, without overflow.
  if (offset > size || d.stride > size + 1 ||
      (d.count > 0 && d.count > (size - offset) / d.stride)) {
    return Fail(ErrorAt(ErrorCode::kParse,
                        "<accessor count=\"" + std::to_string(d.count) +
                            "\" stride=\"" + std::to_string(d.stride) +
                            "\" offset=\"" + std::to_string(offset) + "\"> needs " +
                            "more values than its <" + want + "> holds (" +
                            std::to_string(size) + ")",
                        accessor));
  }
  if (auto charged = Charge(d, accessor); !charged) return Fail(charged.error());
  const auto n = static_cast<size_t>(d.count * d.stride);
  const auto first = static_cast<size_t>(offset);
  if (names) {
    d.first_name = first;
    if (first == 0 && n == codes.size()) {
      d.interpolations = std::move(codes);
    } else {
      const auto begin = codes.begin() + static_cast<ptrdiff_t>(first);
      d.interpolations.assign(begin, begin + static_cast<ptrdiff_t>(n));
    }
  } else {
    if (const auto bad = FirstBad(list, first, n)) {
      return Fail(ErrorAt(ErrorCode::kParse,
                          "<float_array>: " + Quoted(*bad) + " is not a finite number",
                          d.array));
    }
    if (first == 0 && n == list.values.size()) {
      d.numbers = std::move(list.values);
    } else {
      const auto begin = list.values.begin() + static_cast<ptrdiff_t>(first);
      d.numbers.assign(begin, begin + static_cast<ptrdiff_t>(n));
    }
  }
  return &sources_[names].emplace(source.internal_object(), std::move(d)).first->second;
}

Result<void> AnimationReader::Charge(const SourceData& d, pugi::xml_node accessor) {
  // Every use stores its own copy: count the values, stride included.
  values_ += d.count * d.stride;
  if (values_ > options_.max_keys) {
    return Fail(ErrorAt(ErrorCode::kUnsupported,
                        "the animations have more than " + std::to_string(options_.max_keys) +
                            " keys (source values, counted per channel that uses them) in all",
                        accessor));
  }
  return {};
}

// The element with sid `sid` at or below `start`: its children first, then
// breadth-first further down.
pugi::xml_node FindSid(pugi::xml_node start, std::string_view sid) {
  if (sid.empty()) return {};  // "a//b": no element has an empty sid
  for (pugi::xml_node c = start.first_child(); c; c = c.next_sibling()) {
    if (c.type() == pugi::node_element && c.attribute("sid").value() == sid) return c;
  }
  std::vector<pugi::xml_node> level{start};
  while (!level.empty()) {
    std::vector<pugi::xml_node> next;
    for (pugi::xml_node n : level) {
      for (pugi::xml_node c = n.first_child(); c; c = c.next_sibling()) {
        if (c.type() != pugi::node_element) continue;
        if (c.attribute("sid").value() == sid) return c;
        next.push_back(c);
      }
    }
    level = std::move(next);
  }
  return {};
}

pugi::xml_node AnimationReader::FindSidPart(pugi::xml_node scope, pugi::xml_node start,
                                            std::string_view sid) {
  const auto has_selector_char = [](std::string_view s) {
    return s.find_first_of(".(") != std::string_view::npos;
  };
  if (!has_selector_char(sid)) return FindSid(start, sid);
  if (walked_.insert(scope.internal_object()).second) {
    // Gather scope and everything below it, except the <node>s gathered
    // before (with everything below them): each node is walked once, and
    // each other element with the node it belongs to.
    std::vector<pugi::xml_node> pending{scope};
    while (!pending.empty()) {
      const pugi::xml_node n = pending.back();
      pending.pop_back();
      const std::string_view own = n.attribute("sid").value();
      if (has_selector_char(own)) selector_sids_.insert(own);
      for (pugi::xml_node c = n.first_child(); c; c = c.next_sibling()) {
        if (c.type() != pugi::node_element) continue;
        if (LocalName(c) == "node" && !walked_.insert(c.internal_object()).second) continue;
        pending.push_back(c);
      }
    }
  }
  // Everything below scope, so below start, has been gathered: when no
  // gathered element has the sid, FindSid would find none.
  if (selector_sids_.count(sid) == 0) return {};
  return FindSid(start, sid);
}

// Parses a member selector (".X", ".ANGLE", "(i)", "(i)(j)") of an element
// with `count` values into [first, first + size). Returns an error message
// ("" when fine).
std::string ParseSelector(std::string_view selector, std::string_view kind,
                          size_t count, int* first, int* size) {
  *size = 1;
  if (selector.empty()) {
    *first = 0;
    *size = static_cast<int>(count);
    return "";
  }
  int index = -1;
  if (selector[0] == '.') {
    const std::string_view m = selector.substr(1);
    if (m == "X") index = 0;
    else if (m == "Y") index = 1;
    else if (m == "Z") index = 2;
    else if (m == "W") index = 3;
    else if (m == "ANGLE") {
      if (kind != "rotate") return "the member .ANGLE belongs to <rotate>, not <" + std::string(kind) + ">";
      index = 3;
    } else {
      return "the member selector " + Quoted(selector) +
             " is not one posebridge reads (.X .Y .Z .W .ANGLE (i) (i)(j))";
    }
  } else {
    std::vector<int64_t> indices;
    std::string_view rest = selector;
    while (!rest.empty()) {
      const size_t close = rest.find(')');
      int64_t i = 0;
      if (rest[0] != '(' || close == std::string_view::npos ||
          !ax::ParseInt64(rest.substr(1, close - 1), &i) || i < 0 || indices.size() >= 2) {
        return "the member selector " + Quoted(selector) +
               " is not one posebridge reads (.X .Y .Z .W .ANGLE (i) (i)(j))";
      }
      indices.push_back(i);
      rest.remove_prefix(close + 1);
    }
    if (indices.size() == 2) {
      if (kind != "matrix") {
        return "the selector " + Quoted(selector) + " (row, column) needs a <matrix>, not <" +
               std::string(kind) + ">";
      }
      if (indices[0] > 3 || indices[1] > 3) {
        return "the matrix element " + Quoted(selector) + " lies outside the 4x4 matrix";
      }
      index = static_cast<int>(4 * indices[0] + indices[1]);
    } else {
      if (indices[0] >= static_cast<int64_t>(count)) {
        return "the selector " + Quoted(selector) + " names value " +
               std::to_string(indices[0]) + " of a <" + std::string(kind) + ">, which has " +
               std::to_string(count);
      }
      index = static_cast<int>(indices[0]);
    }
  }
  if (index >= static_cast<int>(count)) {
    return "the member " + Quoted(selector) + " names value " + std::to_string(index) +
           " of a <" + std::string(kind) + ">, which has " + std::to_string(count);
  }
  *first = index;
  return "";
}

Result<void> AnimationReader::ResolveTarget(pugi::xml_node channel, ColladaChannel* c,
                                            bool* skip) {
  const std::string& target = c->target;
  const size_t slash = target.find('/');
  const std::string id = target.substr(0, slash);
  if (id.empty() || slash == std::string::npos || slash + 1 >= target.size()) {
    return Fail(ErrorAt(ErrorCode::kParse,
                        "<channel target=" + Quoted(target) +
                            ">: a target is \"id/sid\" with an optional member "
                            "selector",
                        channel));
  }
  const pugi::xml_node named = ids_.Find(id);  // every part is looked up below it
  if (!named) {
    return Fail(ErrorAt(ErrorCode::kParse,
                        "<channel target=" + Quoted(target) + ">: no element has the id " +
                            Quoted(id),
                        channel));
  }
  pugi::xml_node n = named;
  if (!Is(n, "node")) {
    Note("channel " + Quoted(target) + " (line " + std::to_string(c->line) +
         ") animates a <" + std::string(LocalName(n)) +
         ">, not a node; kept out of the channels");
    *skip = true;
    return {};
  }
  std::string_view rest = std::string_view(target).substr(slash + 1);
  std::string_view selector;
  while (!rest.empty()) {
    const size_t next = rest.find('/');
    std::string_view sid = rest.substr(0, next);
    rest = next == std::string_view::npos ? std::string_view() : rest.substr(next + 1);
    pugi::xml_node found = FindSidPart(named, n, sid);
    if (!found && rest.empty()) {
      // The last part may end in a member selector.
      size_t cut = sid.find('(');
      if (cut == std::string_view::npos) cut = sid.rfind('.');
      if (cut != std::string_view::npos && cut > 0) {
        selector = sid.substr(cut);
        sid = sid.substr(0, cut);
        found = FindSid(n, sid);
      }
    }
    if (!found) {
      return Fail(ErrorAt(ErrorCode::kParse,
                          "<channel target=" + Quoted(target) + ">: no element with sid " +
                              Quoted(sid) + " below the element with id " + Quoted(id),
                          channel));
    }
    n = found;
  }
  const bool transform = IsTransformElement(n) && Is(n.parent(), "node");
  const auto owner = transform ? node_index_.find(n.parent().internal_object()) : node_index_.end();
  if (transform && owner == node_index_.end()) {
    Note("channel " + Quoted(target) + " (line " + std::to_string(c->line) +
         ") animates a node outside the node trees of <library_visual_scenes> and "
         "<library_nodes>, where COLLADA puts nodes; kept out of the channels");
    *skip = true;
    return {};
  }
  if (owner == node_index_.end()) {
    Note("channel " + Quoted(target) + " (line " + std::to_string(c->line) +
         ") animates a <" + std::string(LocalName(n)) +
         ">, not a transform element of a node; kept out of the channels");
    *skip = true;
    return {};
  }
  c->node = owner->second;
  if (!elements_indexed_[static_cast<size_t>(c->node)]) {
    // Numbered as ReadNodes numbered the node's elements.
    int k = 0;
    for (pugi::xml_node e = n.parent().first_child(); e; e = e.next_sibling()) {
      if (IsTransformElement(e)) element_index_[e.internal_object()] = k++;
    }
    elements_indexed_[static_cast<size_t>(c->node)] = true;
  }
  c->element = element_index_.at(n.internal_object());
  const ColladaTransformElement& element =
      out_.nodes[static_cast<size_t>(c->node)].elements[static_cast<size_t>(c->element)];
  const std::string message = ParseSelector(selector, element.kind,
                                            static_cast<size_t>(element.count),
                                            &c->first_value, &c->value_count);
  if (!message.empty()) {
    return Fail(ErrorAt(ErrorCode::kUnsupported,
                        "<channel target=" + Quoted(target) + ">: " + message, channel));
  }
  return {};
}

Result<void> AnimationReader::ReadChannel(pugi::xml_node channel,
                                          const std::string& animation_id) {
  if (static_cast<int64_t>(out_.channels.size()) >= options_.max_channels) {
    return Fail(ErrorAt(ErrorCode::kUnsupported,
                        "the document has more than " +
                            std::to_string(options_.max_channels) + " channels",
                        channel));
  }
  ColladaChannel c;
  c.target = Attr(channel, "target");
  c.animation_id = animation_id;
  c.line = lines_.LineOf(channel);
  const std::string_view url = AttrView(channel, "source");
  const pugi::xml_node sampler = ById(url);
  if (!Is(sampler, "sampler")) {
    return Fail(ErrorAt(ErrorCode::kParse,
                        "<channel source=" + Quoted(url) + "> names no <sampler>",
                        channel));
  }
  bool skip = false;
  if (auto r = ResolveTarget(channel, &c, &skip); !r) return r;
  if (skip) return {};
  const auto vc = static_cast<int64_t>(c.value_count);

  pugi::xml_node inputs[5];  // INPUT, OUTPUT, INTERPOLATION, IN_, OUT_TANGENT
  const char* semantics[5] = {"INPUT", "OUTPUT", "INTERPOLATION", "IN_TANGENT",
                              "OUT_TANGENT"};
  for (pugi::xml_node in = sampler.first_child(); in; in = in.next_sibling()) {
    if (!Is(in, "input")) continue;
    const std::string_view semantic = AttrView(in, "semantic");
    for (int k = 0; k < 5; ++k) {
      if (semantic == semantics[k] && !inputs[k]) inputs[k] = in;
    }
  }
  for (int k = 0; k < 2; ++k) {
    if (!inputs[k]) {
      return Fail(ErrorAt(ErrorCode::kParse,
                          "<sampler id=" + Quoted(Attr(sampler, "id")) +
                              "> has no <input semantic=\"" + semantics[k] + "\">",
                          sampler));
    }
  }
  auto read_input = ReadSource(inputs[0], false, c);
  if (!read_input) return Fail(read_input.error());
  const SourceData* input = *read_input;
  const int64_t keys = input->count;
  c.times_s.reserve(static_cast<size_t>(keys));
  for (int64_t k = 0; k < keys; ++k) {
    const double t = input->numbers[static_cast<size_t>(k * input->stride)];
    if (!c.times_s.empty() && t < c.times_s.back()) {
      return Fail(ErrorAt(ErrorCode::kParse,
                          "INPUT times decrease: key " + std::to_string(k) + " at " +
                              ax::FormatDouble(t) + " s comes after " +
                              ax::FormatDouble(c.times_s.back()) + " s",
                          input->array));
    }
    c.times_s.push_back(t);
  }
  auto check_count = [&](const SourceData& d, pugi::xml_node in) -> Result<void> {
    if (d.count != keys) {
      return Fail(ErrorAt(ErrorCode::kParse,
                          "the " + Attr(in, "semantic") + " source has " +
                              std::to_string(d.count) + " keys; INPUT has " +
                              std::to_string(keys),
                          in));
    }
    return {};
  };
  auto read_output = ReadSource(inputs[1], false, c);
  if (!read_output) return Fail(read_output.error());
  SourceData* output = *read_output;
  if (auto r = check_count(*output, inputs[1]); !r) return Fail(r.error());
  if (output->stride != vc) {
    return Fail(ErrorAt(ErrorCode::kParse,
                        "<channel target=" + Quoted(c.target) + "> sets " +
                            std::to_string(vc) + " value(s); its OUTPUT source has stride " +
                            std::to_string(output->stride),
                        channel));
  }
  // From here on this channel is always pushed (every later failure fails
  // the whole read), so taken_by names it; Restore relies on that.
  c.values = std::move(output->numbers);
  output->taken_by = static_cast<int>(out_.channels.size());

  c.interpolations.assign(static_cast<size_t>(keys), ColladaInterpolation::kLinear);
  if (inputs[2]) {
    auto read_interp = ReadSource(inputs[2], true, c);
    if (!read_interp) return Fail(read_interp.error());
    const SourceData* interp = *read_interp;
    if (auto r = check_count(*interp, inputs[2]); !r) return Fail(r.error());
    for (int64_t k = 0; k < keys; ++k) {
      const auto index = static_cast<size_t>(k * interp->stride);
      const int8_t code = interp->interpolations[index];
      if (code < 0) {
        std::string storage;
        const std::vector<std::string_view> tokens = Tokens(TextView(interp->array, &storage));
        return Fail(ErrorAt(ErrorCode::kUnsupported,
                            "interpolation " + Quoted(tokens[interp->first_name + index]) +
                                " (key " + std::to_string(k) +
                                ") is not supported: posebridge reads LINEAR, STEP, "
                                "BEZIER and HERMITE",
                            interp->array));
      }
      c.interpolations[static_cast<size_t>(k)] = static_cast<ColladaInterpolation>(code);
    }
  } else if (!noted_missing_interpolation_) {
    noted_missing_interpolation_ = true;
    Note("sampler " + Quoted(Attr(sampler, "id")) +
         " has no INTERPOLATION input; its keys are read as LINEAR");
  }

  const bool curved = std::any_of(
      c.interpolations.begin(), c.interpolations.end(), [](ColladaInterpolation i) {
        return i == ColladaInterpolation::kBezier || i == ColladaInterpolation::kHermite;
      });
  if (curved && inputs[3] && inputs[4]) {
    for (int side = 0; side < 2; ++side) {
      pugi::xml_node in = inputs[3 + side];
      auto read_tangent = ReadSource(in, false, c);
      if (!read_tangent) return Fail(read_tangent.error());
      const SourceData* tangent = *read_tangent;
      if (auto r = check_count(*tangent, in); !r) return Fail(r.error());
      const bool one_d = tangent->stride == vc;
      if (!one_d && tangent->stride != 2 * vc) {
        return Fail(ErrorAt(ErrorCode::kParse,
                            "the " + Attr(in, "semantic") + " source has stride " +
                                std::to_string(tangent->stride) + "; a channel of " +
                                std::to_string(vc) + " value(s) needs " +
                                std::to_string(vc) + " (1-D tangents) or " +
                                std::to_string(2 * vc) + " (time, value pairs)",
                            in));
      }
      std::vector<double>& points = side == 0 ? c.in_tangents : c.out_tangents;
      points.resize(static_cast<size_t>(keys * 2 * vc));
      for (int64_t k = 0; k < keys; ++k) {
        const auto ku = static_cast<size_t>(k);
        const double t = c.times_s[ku];
        // The neighbour on the tangent's side, or one second away at the ends
        // (as FCollada does; an end tangent is never used for evaluation).
        const double other = side == 0 ? (k > 0 ? c.times_s[ku - 1] : t - 1.0)
                                       : (k + 1 < keys ? c.times_s[ku + 1] : t + 1.0);
        for (int64_t v = 0; v < vc; ++v) {
          const size_t at = static_cast<size_t>((k * vc + v) * 2);
          const double* row = tangent->numbers.data() + k * tangent->stride;
          if (one_d) {
            const double value = c.values[static_cast<size_t>(k * vc + v)];
            points[at] = (other + 2.0 * t) / 3.0;
            points[at + 1] = side == 0 ? value - row[v] : value + row[v];
          } else {
            points[at] = row[2 * v];
            points[at + 1] = row[2 * v + 1];
          }
        }
      }
    }
  } else if (curved && !noted_missing_tangents_) {
    noted_missing_tangents_ = true;
    Note("channel " + Quoted(c.target) +
         " has BEZIER or HERMITE keys without IN_TANGENT and OUT_TANGENT; "
         "flat control points at the thirds are used");
  }

  const int index = static_cast<int>(out_.channels.size());
  out_.nodes[static_cast<size_t>(c.node)].channels.push_back(index);
  out_.channels.push_back(std::move(c));
  return {};
}

Result<void> AnimationReader::ReadAnimation(pugi::xml_node animation,
                                            const std::string& outer_id, int depth) {
  if (depth > options_.max_depth) {
    return Fail(ErrorAt(ErrorCode::kUnsupported,
                        "<animation>s nest deeper than " +
                            std::to_string(options_.max_depth) + " levels",
                        animation));
  }
  const std::string own = Attr(animation, "id");
  const std::string& id = own.empty() ? outer_id : own;
  const int first = static_cast<int>(out_.channels.size());
  for (pugi::xml_node c = animation.first_child(); c; c = c.next_sibling()) {
    if (Is(c, "channel")) {
      if (auto r = ReadChannel(c, id); !r) return r;
    } else if (Is(c, "animation")) {
      if (auto r = ReadAnimation(c, id, depth + 1); !r) return r;
    }
  }
  animation_channels_[animation.internal_object()] = {
      first, static_cast<int>(out_.channels.size())};
  return {};
}

Result<void> AnimationReader::ReadClips(pugi::xml_node root) {
  for (pugi::xml_node lib = root.first_child(); lib; lib = lib.next_sibling()) {
    if (!Is(lib, "library_animation_clips")) continue;
    std::vector<std::pair<int, int>> ranges;
    for (pugi::xml_node clip = lib.first_child(); clip; clip = clip.next_sibling()) {
      if (!Is(clip, "animation_clip")) continue;
      ColladaClip out;
      out.id = Attr(clip, "id");
      out.name = Attr(clip, "name");
      bool has_end = false;
      for (const char* attr : {"start", "end"}) {
        const std::string text = Attr(clip, attr);
        double v = 0.0;
        if (ax::TrimXmlSpace(text).empty()) continue;
        if (!ParseNumber(ax::TrimXmlSpace(text), &v)) {
          return Fail(ErrorAt(ErrorCode::kParse,
                              "<animation_clip " + std::string(attr) + "=" + Quoted(text) +
                                  "> is not a finite number",
                              clip));
        }
        if (attr[0] == 's') {
          out.start_s = v;
        } else {
          out.end_s = v;
          has_end = true;
        }
      }
      for (pugi::xml_node in = clip.first_child(); in; in = in.next_sibling()) {
        if (!Is(in, "instance_animation")) continue;
        const std::string url = Attr(in, "url");
        out.animation_urls.push_back(url);
        if (!url.empty() && url[0] != '#') {
          Note("clip " + Quoted(out.name.empty() ? out.id : out.name) +
               ": <instance_animation url=" + Quoted(url) +
               "> refers to another document; skipped");
          continue;
        }
        const pugi::xml_node a = ById(url);
        const auto it = animation_channels_.find(a.internal_object());
        if (!Is(a, "animation") || it == animation_channels_.end()) {
          return Fail(ErrorAt(ErrorCode::kParse,
                              "<instance_animation url=" + Quoted(url) +
                                  "> names no <animation> of <library_animations>",
                              in));
        }
        ranges.push_back(it->second);
      }
      // The union of the animations' channel ranges, each channel once.
      std::sort(ranges.begin(), ranges.end());
      int next = 0;
      for (const auto& [first, last] : ranges) {
        for (int ch = std::max(first, next); ch < last; ++ch) out.channels.push_back(ch);
        next = std::max(next, last);
      }
      ranges.clear();
      clip_channels_ += static_cast<int64_t>(out.channels.size());
      if (clip_channels_ > options_.max_keys) {
        return Fail(ErrorAt(ErrorCode::kUnsupported,
                            "the animation clips hold more than " +
                                std::to_string(options_.max_keys) + " channels in all",
                            clip));
      }
      if (!has_end) {
        out.end_s = out.start_s;
        for (int ch : out.channels) {
          const auto& t = out_.channels[static_cast<size_t>(ch)].times_s;
          if (!t.empty()) out.end_s = std::max(out.end_s, t.back());
        }
      }
      if (out.end_s < out.start_s) {
        return Fail(ErrorAt(ErrorCode::kParse,
                            "<animation_clip> ends (" + ax::FormatDouble(out.end_s) +
                                " s) before it starts (" + ax::FormatDouble(out.start_s) +
                                " s)",
                            clip));
      }
      out_.clips.push_back(std::move(out));
    }
  }
  return {};
}

Result<ColladaAnimations> AnimationReader::Run() {
  const pugi::xml_node root = doc_.root;
  const Header& header = doc_.header;
  out_.notes = doc_.header_notes;
  out_.file = file_;
  out_.version = header.version;
  out_.unit_m = header.unit_m;
  out_.up_axis = header.up_axis;
  out_.document_to_model = header.document_to_model;
  if (auto r = ReadNodes(); !r) return Fail(r.error());
  elements_indexed_.assign(out_.nodes.size(), false);
  for (pugi::xml_node lib = root.first_child(); lib; lib = lib.next_sibling()) {
    if (!Is(lib, "library_animations")) continue;
    for (pugi::xml_node a = lib.first_child(); a; a = a.next_sibling()) {
      if (!Is(a, "animation")) continue;
      if (auto r = ReadAnimation(a, "", 1); !r) return Fail(r.error());
    }
  }
  if (auto r = ReadClips(root); !r) return Fail(r.error());
  bool any = false;
  for (const ColladaChannel& c : out_.channels) {
    if (c.times_s.empty()) continue;
    out_.start_s = any ? std::min(out_.start_s, c.times_s.front()) : c.times_s.front();
    out_.end_s = any ? std::max(out_.end_s, c.times_s.back()) : c.times_s.back();
    any = true;
  }
  return std::move(out_);
}

double Bezier(double p0, double c0, double c1, double p1, double s) {
  const double r = 1.0 - s;
  return r * r * r * p0 + 3.0 * r * r * s * c0 + 3.0 * r * s * s * c1 + s * s * s * p1;
}

// The curve parameter s in [0, 1] where the Bezier time X(s) = t, with
// X(0) = t0 <= t <= t1 = X(1): bisection keeps X(lo) <= t < X(hi), so it
// ends on a solution even when the control times make X non-monotone.
double SolveBezierTime(double t0, double c0, double c1, double t1, double t) {
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    if (Bezier(t0, c0, c1, t1, mid) <= t) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

void EvaluateInto(const ColladaChannel& c, double t, double* out) {
  const size_t n = c.times_s.size();
  const auto vc = static_cast<size_t>(c.value_count);
  if (n == 0) return;
  if (!(t > c.times_s.front())) {  // also NaN
    std::copy_n(c.values.begin(), vc, out);
    return;
  }
  if (t >= c.times_s.back()) {
    std::copy_n(c.values.begin() + static_cast<ptrdiff_t>((n - 1) * vc), vc, out);
    return;
  }
  const size_t i = static_cast<size_t>(
                       std::upper_bound(c.times_s.begin(), c.times_s.end(), t) -
                       c.times_s.begin()) - 1;
  const double t0 = c.times_s[i];
  const double t1 = c.times_s[i + 1];
  const double* v0 = c.values.data() + i * vc;
  const double* v1 = v0 + vc;
  if (t == t0) {  // exactly at a key: its value, not a curve's rounding of it
    std::copy_n(v0, vc, out);
    return;
  }
  const double u = (t - t0) / (t1 - t0);
  const bool has_tangents = !c.in_tangents.empty() && !c.out_tangents.empty();
  for (size_t k = 0; k < vc; ++k) {
    double value = v0[k];
    switch (c.interpolations[i]) {
      case ColladaInterpolation::kStep:
        break;
      case ColladaInterpolation::kLinear:
        value = v0[k] + (v1[k] - v0[k]) * u;
        break;
      case ColladaInterpolation::kBezier:
      case ColladaInterpolation::kHermite: {
        double c0x = (2.0 * t0 + t1) / 3.0, c0y = v0[k];
        double c1x = (t0 + 2.0 * t1) / 3.0, c1y = v1[k];
        if (has_tangents) {
          c0x = c.out_tangents[(i * vc + k) * 2];
          c0y = c.out_tangents[(i * vc + k) * 2 + 1];
          c1x = c.in_tangents[((i + 1) * vc + k) * 2];
          c1y = c.in_tangents[((i + 1) * vc + k) * 2 + 1];
        }
        if (c.interpolations[i] == ColladaInterpolation::kBezier) {
          const double s = SolveBezierTime(t0, c0x, c1x, t1, t);
          value = Bezier(v0[k], c0y, c1y, v1[k], s);
        } else {
          const double m0 = 3.0 * (c0y - v0[k]);
          const double m1 = 3.0 * (v1[k] - c1y);
          const double s = u, s2 = s * s, s3 = s2 * s;
          value = (2 * s3 - 3 * s2 + 1) * v0[k] + (s3 - 2 * s2 + s) * m0 +
                  (-2 * s3 + 3 * s2) * v1[k] + (s3 - s2) * m1;
        }
        break;
      }
    }
    out[k] = value;
  }
}

Result<Mat4> LocalAt(const ColladaAnimations& a, int node, double t,
                     const std::vector<bool>* active) {
  const ColladaNode& n = a.nodes[static_cast<size_t>(node)];
  std::vector<double> values = n.values;
  for (int ch : n.channels) {
    if (active != nullptr && !(*active)[static_cast<size_t>(ch)]) continue;
    const ColladaChannel& c = a.channels[static_cast<size_t>(ch)];
    const ColladaTransformElement& e = n.elements[static_cast<size_t>(c.element)];
    EvaluateInto(c, t, values.data() + e.first + c.first_value);
  }
  Mat4 local = Mat4::Identity();
  for (size_t e = 0; e < n.elements.size(); ++e) {
    auto m = TransformMatrix(n.elements[e].kind, values.data() + n.elements[e].first);
    if (!m) {
      return Fail(Error{ErrorCode::kParse,
                        "node " + Quoted(n.id.empty() ? n.name : n.id) + " at " +
                            ax::FormatDouble(t) + " s: " + m.error(),
                        a.file, n.elements[e].line, 0, -1, {}});
    }
    local = local * *m;
  }
  return local;
}

std::vector<bool> ActiveMask(const ColladaAnimations& a, const std::vector<int>* channels) {
  std::vector<bool> mask(a.channels.size(), channels == nullptr);
  if (channels != nullptr) {
    for (int c : *channels) {
      if (c >= 0 && static_cast<size_t>(c) < mask.size()) mask[static_cast<size_t>(c)] = true;
    }
  }
  return mask;
}

// How each joint's world matrix is built at time t (document space):
// world[j] = world[parent] * fixed * product of the local matrices of `chain`
// (top down). For a joint reached through the <node> elements that contain
// it, `fixed` is the identity; otherwise (instance_node, no matching node)
// it is the rest transform the skeleton reader found in between.
struct JointPlan {
  std::vector<int> chain;
  Mat4 fixed = Mat4::Identity();
};

class PoseSampler {
 public:
  PoseSampler(const ColladaSkeleton& collada, const ColladaAnimations& a)
      : collada_(collada), a_(a) {}

  Result<void> Plan(const Skeleton& skeleton);
  Result<Pose> At(double t, const std::vector<bool>& active);
  std::vector<std::string> Animated(const std::vector<bool>& active) const;

 private:
  const ColladaSkeleton& collada_;
  const ColladaAnimations& a_;
  std::vector<JointPlan> plans_;
};

Result<void> PoseSampler::Plan(const Skeleton& skeleton) {
  const size_t n = collada_.joints.size();
  if (static_cast<size_t>(skeleton.num_joints()) != n) {
    return Fail(ErrorCode::kInvalidArgument,
                "the skeleton has " + std::to_string(skeleton.num_joints()) +
                    " joints; the COLLADA skeleton has " + std::to_string(n));
  }
  for (size_t j = 0; j < n; ++j) {
    if (skeleton.name(static_cast<int>(j)) != collada_.joints[j].name ||
        skeleton.parent(static_cast<int>(j)) != collada_.joints[j].parent) {
      return Fail(ErrorCode::kInvalidArgument,
                  "joint " + std::to_string(j) + " of the skeleton (" +
                      skeleton.name(static_cast<int>(j)) +
                      ") is not the COLLADA skeleton's (" + collada_.joints[j].name +
                      "): sample the skeleton BuildSkeleton() made of it");
    }
  }
  std::unordered_map<std::string, int> by_id;
  std::unordered_map<int64_t, std::vector<int>> by_line;
  for (size_t i = 0; i < a_.nodes.size(); ++i) {
    const ColladaNode& node = a_.nodes[i];
    if (!node.id.empty()) by_id.emplace(node.id, static_cast<int>(i));
    by_line[node.line].push_back(static_cast<int>(i));
  }
  std::vector<int> node_of(n, -1);
  const Mat4 to_document = a_.document_to_model.inverse();
  plans_.assign(n, JointPlan{});
  for (size_t j = 0; j < n; ++j) {
    const ColladaJoint& joint = collada_.joints[j];
    if (!joint.id.empty()) {
      if (const auto it = by_id.find(joint.id); it != by_id.end()) node_of[j] = it->second;
    } else if (const auto it = by_line.find(joint.line); it != by_line.end()) {
      for (int i : it->second) {
        const ColladaNode& node = a_.nodes[static_cast<size_t>(i)];
        if (node.sid == joint.sid && node.name == joint.collada_name) {
          node_of[j] = i;
          break;
        }
      }
    }
    JointPlan& plan = plans_[j];
    const int stop = joint.parent >= 0 ? node_of[static_cast<size_t>(joint.parent)] : -1;
    bool exact = false;
    if (node_of[j] >= 0) {
      std::vector<int> chain;
      int k = node_of[j];
      for (; k >= 0 && k != stop; k = a_.nodes[static_cast<size_t>(k)].parent) {
        chain.push_back(k);
      }
      exact = joint.parent >= 0
                  ? (k == stop && stop >= 0)
                  : !chain.empty() && a_.nodes[static_cast<size_t>(chain.back())].in_visual_scene;
      if (exact) plan.chain.assign(chain.rbegin(), chain.rend());
    }
    if (!exact) {
      const Mat4 world_rest = to_document * joint.model_matrix;
      const Mat4 parent_rest =
          joint.parent >= 0
              ? Mat4(to_document * collada_.joints[static_cast<size_t>(joint.parent)].model_matrix)
              : Mat4(Mat4::Identity());
      Mat4 local_rest = Mat4::Identity();
      if (node_of[j] >= 0) {
        std::vector<bool> none(a_.channels.size(), false);
        auto rest = LocalAt(a_, node_of[j], 0.0, &none);
        if (!rest) return Fail(rest.error());
        local_rest = *rest;
        plan.chain = {node_of[j]};
      }
      plan.fixed = parent_rest.inverse() * world_rest * local_rest.inverse();
      if (!plan.fixed.allFinite()) {
        return Fail(ErrorCode::kParse,
                    "joint " + Quoted(joint.name) +
                        ": its rest transforms are singular, so its animation "
                        "cannot be placed relative to its parent");
      }
    }
  }
  return {};
}

Result<Pose> PoseSampler::At(double t, const std::vector<bool>& active) {
  const size_t n = collada_.joints.size();
  std::vector<Mat4> world(n);
  std::vector<Mat3> rotation(n);
  std::unordered_map<int, Mat4> local_cache;
  Pose pose;
  pose.local_rotations.resize(n, Quat::Identity());
  for (size_t j = 0; j < n; ++j) {
    const ColladaJoint& joint = collada_.joints[j];
    Mat4 w = joint.parent >= 0 ? world[static_cast<size_t>(joint.parent)]
                               : Mat4(Mat4::Identity());
    w = w * plans_[j].fixed;
    for (int k : plans_[j].chain) {
      auto it = local_cache.find(k);
      if (it == local_cache.end()) {
        auto l = LocalAt(a_, k, t, &active);
        if (!l) return Fail(l.error());
        it = local_cache.emplace(k, *l).first;
      }
      w = w * it->second;
    }
    world[j] = w;
    const Mat4 model = a_.document_to_model * w;
    if (!model.allFinite()) {
      return Fail(ErrorCode::kParse, "joint " + Quoted(joint.name) + " at " +
                                         ax::FormatDouble(t) +
                                         " s: its world transform is not finite");
    }
    rotation[j] = NearestRotation(model.topLeftCorner<3, 3>());
    const Mat3 local = joint.parent >= 0
                           ? Mat3(rotation[static_cast<size_t>(joint.parent)].transpose() *
                                  rotation[j])
                           : rotation[j];
    pose.local_rotations[j] = ToQuat(local);
    if (j == 0) pose.root_translation_m = model.topRightCorner<3, 1>();
  }
  return pose;
}

std::vector<std::string> PoseSampler::Animated(const std::vector<bool>& active) const {
  std::vector<std::string> out;
  for (size_t j = 0; j < plans_.size(); ++j) {
    bool moved = false;
    for (int k : plans_[j].chain) {
      for (int ch : a_.nodes[static_cast<size_t>(k)].channels) {
        moved = moved || active[static_cast<size_t>(ch)];
      }
    }
    if (moved) out.push_back(collada_.joints[j].name);
  }
  return out;
}

}  // namespace

Result<ColladaAnimations> ReadColladaAnimations(const ColladaDocument& document,
                                                const ColladaAnimationOptions& options) {
  AnimationReader reader(document.parsed(), options);
  return reader.Run();
}

Result<ColladaAnimations> ReadColladaAnimations(std::string_view bytes,
                                                const std::string& file_for_errors,
                                                const ColladaAnimationOptions& options) {
  ParsedDocument doc;
  doc.file = file_for_errors;
  if (auto parsed = ParseDocument(bytes, &doc); !parsed) return Fail(parsed.error());
  AnimationReader reader(doc, options);
  return reader.Run();
}

Result<ColladaAnimations> LoadColladaAnimations(const std::string& path,
                                                const ColladaAnimationOptions& options) {
  auto bytes = ReadFile(path);
  if (!bytes) return Fail(bytes.error());
  return ReadColladaAnimations(*bytes, path, options);
}

std::vector<double> EvaluateChannel(const ColladaChannel& channel, double t_s) {
  std::vector<double> out(static_cast<size_t>(channel.value_count), 0.0);
  EvaluateInto(channel, t_s, out.data());
  return out;
}

Result<Eigen::Matrix4d> NodeLocalMatrixAt(const ColladaAnimations& animations, int node,
                                          double t_s, const std::vector<int>* channels) {
  if (node < 0 || static_cast<size_t>(node) >= animations.nodes.size()) {
    return Fail(ErrorCode::kInvalidArgument,
                "node index " + std::to_string(node) + " is out of range");
  }
  const std::vector<bool> mask = ActiveMask(animations, channels);
  return LocalAt(animations, node, t_s, &mask);
}

Result<Pose> ColladaPoseAt(const ColladaSkeleton& collada, const Skeleton& skeleton,
                           const ColladaAnimations& animations, double t_s,
                           const std::vector<int>* channels) {
  PoseSampler sampler(collada, animations);
  if (auto r = sampler.Plan(skeleton); !r) return Fail(r.error());
  return sampler.At(t_s, ActiveMask(animations, channels));
}

Result<ColladaSampledPoses> SampleColladaAnimation(const ColladaSkeleton& collada,
                                                   const Skeleton& skeleton,
                                                   const ColladaAnimations& animations,
                                                   const ColladaSampleOptions& options) {
  if (!std::isfinite(options.fps) || options.fps <= 0.0) {
    return Fail(ErrorCode::kInvalidArgument,
                "COLLADA sampling: fps must be finite and > 0, got " +
                    ax::FormatDouble(std::isfinite(options.fps) ? options.fps : 0.0));
  }
  double start = animations.start_s, end = animations.end_s;
  std::vector<bool> active(animations.channels.size(), true);
  if (!options.clip.empty()) {
    const ColladaClip* clip = nullptr;
    std::string names;
    for (const ColladaClip& c : animations.clips) {
      if (c.id == options.clip || c.name == options.clip) {
        clip = &c;
        break;
      }
      names += (names.empty() ? "" : ", ") + (c.name.empty() ? c.id : c.name);
    }
    if (clip == nullptr) {
      return Fail(ErrorCode::kNotFound,
                  "no animation clip has the id or name " + Quoted(options.clip) +
                      (names.empty() ? " (the document has no clip)"
                                     : " (clips: " + names + ")"));
    }
    start = clip->start_s;
    end = clip->end_s;
    active = ActiveMask(animations, &clip->channels);
  }
  start = options.start_s.value_or(start);
  end = options.end_s.value_or(end);
  if (!std::isfinite(start) || !std::isfinite(end) || end < start) {
    return Fail(ErrorCode::kInvalidArgument,
                "COLLADA sampling: the time range must be finite with end >= start");
  }
  const double first = std::floor(start * options.fps + kFrameEpsilon);
  const double last = std::max(first, std::ceil(end * options.fps - kFrameEpsilon));
  const double count = last - first + 1.0;
  if (!(count * std::max<double>(1.0, static_cast<double>(collada.joints.size())) <=
        kMaxSampledMatrices)) {
    return Fail(ErrorCode::kInvalidArgument,
                "COLLADA sampling: " + ax::FormatDouble(count) +
                    " frames are too many; lower fps or shorten the range");
  }
  PoseSampler sampler(collada, animations);
  if (auto r = sampler.Plan(skeleton); !r) return Fail(r.error());
  ColladaSampledPoses out;
  out.animated_joints = sampler.Animated(active);
  const auto frames = static_cast<size_t>(count);
  out.times_s.reserve(frames);
  out.poses.reserve(frames);
  for (size_t i = 0; i < frames; ++i) {
    const double t = (first + static_cast<double>(i)) / options.fps;
    auto pose = sampler.At(t, active);
    if (!pose) return Fail(pose.error());
    out.times_s.push_back(t);
    out.poses.push_back(std::move(*pose));
  }
  return out;
}

}  // namespace pb

#include "gui/studio_model.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

namespace pb::gui {

StudioModel::StudioModel(Skeleton skeleton)
    : skeleton_(std::move(skeleton)), pose_(Pose::Rest(skeleton_)) {
  SetView(View::kFront, 1280, 800);
}

Result<void> StudioModel::Open(const std::string& anvil_path) {
  auto doc = AnvilAnnotation::Load(anvil_path);
  if (!doc) return Fail(doc.error());
  std::vector<PoseElement> elements;
  std::vector<KeyPoseTrack> tracks;
  for (const AnvilTrackInfo& track : doc->Tracks()) {
    if (track.type == "set") continue;
    for (const AnvilElementInfo& e : track.elements) {
      auto keys = doc->ReadKeyPoses(skeleton_, track.name, e.index);
      if (!keys) {
        if (keys.error().code == ErrorCode::kNotFound) continue;  // no pose attribute
        return Fail(keys.error().file.empty() ? keys.error().InFile(anvil_path) : keys.error());
      }
      if (keys->empty()) continue;
      PoseElement element{track.name, e.index, keys->keys().size(), keys->keys().front().time_s,
                          keys->keys().back().time_s};
      const double start = e.start_s.value_or(e.time_s.value_or(element.first_key_s));
      const double end = e.end_s.value_or(e.time_s.value_or(element.last_key_s));
      element.range_start_s = std::min(start, element.first_key_s);
      element.range_end_s = std::max(end, element.last_key_s);
      // Frames of times past this would not fit an int64 at kMaxFps.
      if (!(std::abs(element.range_start_s) <= kMaxTimeS) ||
          !(std::abs(element.range_end_s) <= kMaxTimeS)) {
        return Fail(Error{ErrorCode::kUnsupported,
                          "track '" + track.name + "' element " + std::to_string(e.index) +
                              ": a time beyond 1e9 s (the studio's limit)",
                          {}, 0, 0, -1, {}}
                        .InFile(anvil_path));
      }
      elements.push_back(element);
      tracks.push_back(std::move(*keys));
    }
  }
  const std::optional<double> fps = FileFps(tracks);
  path_ = anvil_path;
  save_path_ = anvil_path;
  doc_ = std::move(*doc);
  fps_ = fps.value_or(25.0);
  bool framed = false;
  for (const KeyPoseTrack& t : tracks) {
    for (const KeyPose& k : t.keys()) framed = framed || k.frame != 0;
  }
  fps_source_ = fps       ? "the file's keys"
                : framed ? "the default: the file's key frames fit no one rate"
                         : "the default: the file's keys have no frame numbers";
  unsaved_ = false;
  dirty_.assign(tracks.size(), false);
  undo_.clear();
  redo_.clear();
  elements_ = std::move(elements);
  tracks_ = std::move(tracks);
  selected_.reset();
  playing_ = false;
  if (!elements_.empty()) return Select(0);
  pose_ = Pose::Rest(skeleton_);
  return {};
}

std::optional<double> FileFps(const std::vector<KeyPoseTrack>& tracks) {
  // The key with the largest frame gives the rate most precisely.
  const KeyPose* top = nullptr;
  for (const KeyPoseTrack& t : tracks) {
    for (const KeyPose& k : t.keys()) {
      if (k.frame > 0 && k.time_s > 0.0 && (top == nullptr || k.frame > top->frame)) top = &k;
    }
  }
  if (top == nullptr) return std::nullopt;
  double fps = static_cast<double>(top->frame) / top->time_s;
  // A video rate, when it is one to within 0.5 % (1.7999999999999998 s at
  // frame 45 is 25 fps): the nearest one (29.97 and 30 are 0.1 % apart).
  double nearest = fps, gap = 0.005;
  for (const double standard : {23.976, 24.0, 25.0, 29.97, 30.0, 48.0, 50.0, 59.94, 60.0}) {
    if (std::abs(fps - standard) / standard <= gap) {
      gap = std::abs(fps - standard) / standard;
      nearest = standard;
    }
  }
  fps = nearest;
  if (!std::isfinite(fps) || fps < kMinFps || fps > kMaxFps) return std::nullopt;
  // Every key within a frame of where that rate puts it, or it is no rate
  // (compared in double: a time or frame far out does not overflow).
  for (const KeyPoseTrack& t : tracks) {
    for (const KeyPose& k : t.keys()) {
      if (!(std::abs(k.time_s * fps - static_cast<double>(k.frame)) <= 1.5)) return std::nullopt;
    }
  }
  return fps;
}

Result<void> StudioModel::Select(size_t i) {
  if (i >= elements_.size()) {
    return Fail(ErrorCode::kNotFound, "there is no key-pose element " + std::to_string(i));
  }
  selected_ = i;
  time_s_ = elements_[i].first_key_s;
  UpdatePose();
  // Framed anew in the current view: another element may stand elsewhere.
  SetView(view_, static_cast<int>(camera_.width_mm), static_cast<int>(camera_.height_mm));
  return {};
}

Result<void> StudioModel::Select(const std::string& track, int64_t index) {
  for (size_t i = 0; i < elements_.size(); ++i) {
    if (elements_[i].track == track && elements_[i].index == index) return Select(i);
  }
  return Fail(ErrorCode::kNotFound,
              "track '" + track + "' element " + std::to_string(index) + " holds no key pose");
}

void StudioModel::SetInterpolation(Interpolation interpolation) {
  interpolation_ = interpolation;
  UpdatePose();
}

void StudioModel::SetTime(double t_s) {
  if (!selected_ || !std::isfinite(t_s)) return;
  const PoseElement& e = elements_[*selected_];
  time_s_ = std::clamp(t_s, e.range_start_s, e.range_end_s);
  UpdatePose();
}

void StudioModel::Advance(double dt_s) {
  if (!playing_ || !selected_ || !(dt_s > 0.0) || !std::isfinite(dt_s)) return;
  const PoseElement& e = elements_[*selected_];
  const double length = e.range_end_s - e.range_start_s;
  double t = time_s_ + dt_s;
  if (length <= 0.0) {
    t = e.range_start_s;
  } else if (t > e.range_end_s) {
    t = e.range_start_s + std::fmod(t - e.range_start_s, length);
  }
  time_s_ = t;
  UpdatePose();
}

void StudioModel::UpdatePose() {
  if (!selected_) {
    pose_ = Pose::Rest(skeleton_);
    return;
  }
  // Sample fails only on a non-finite time, which SetTime/Advance rule out.
  (void)tracks_[*selected_].Sample(skeleton_, time_s_, interpolation_, &pose_);
}

void StudioModel::SetFps(double fps) {
  if (std::isfinite(fps) && fps >= kMinFps && fps <= kMaxFps) {
    fps_ = fps;
    fps_source_ = "set";
  }
}

void StudioModel::SetLivePose(std::optional<Pose> pose) { live_pose_ = std::move(pose); }

void StudioModel::SetLive(bool on) { live_ = on; }

int64_t StudioModel::FrameOf(double t_s) const {
  // Times are within kMaxTimeS (Open), so the product fits an int64.
  return std::llround(t_s * fps_);
}

int64_t StudioModel::TargetFrame() const {
  int64_t frame = FrameOf(time_s_);
  if (!selected_) return frame;
  // Within the range, when a frame of it is there.
  const PoseElement& e = elements_[*selected_];
  if (static_cast<double>(frame) / fps_ > e.range_end_s &&
      static_cast<double>(frame - 1) / fps_ >= e.range_start_s) {
    --frame;
  } else if (static_cast<double>(frame) / fps_ < e.range_start_s &&
             static_cast<double>(frame + 1) / fps_ <= e.range_end_s) {
    ++frame;
  }
  return frame;
}

std::optional<size_t> StudioModel::KeyAtTime() const {
  if (!selected_) return std::nullopt;
  const int64_t frame = TargetFrame();
  const std::span<const KeyPose> keys = tracks_[*selected_].keys();
  std::optional<size_t> nearest;
  for (size_t i = 0; i < keys.size(); ++i) {
    if (FrameOf(keys[i].time_s) != frame) continue;
    if (!nearest ||
        std::abs(keys[i].time_s - time_s_) < std::abs(keys[*nearest].time_s - time_s_)) {
      nearest = i;
    }
  }
  return nearest;
}

void StudioModel::UpdateElement(size_t i) {
  PoseElement& e = elements_[i];
  const std::span<const KeyPose> keys = tracks_[i].keys();
  e.keys = keys.size();
  e.first_key_s = keys.front().time_s;
  e.last_key_s = keys.back().time_s;
  e.range_start_s = std::min(e.range_start_s, e.first_key_s);
  e.range_end_s = std::max(e.range_end_s, e.last_key_s);
}

Result<void> StudioModel::Save() {
  for (size_t i = 0; i < elements_.size(); ++i) {
    if (!dirty_[i]) continue;
    const PoseElement& e = elements_[i];
    if (auto written = doc_->WriteKeyPoses(skeleton_, e.track, e.index, tracks_[i]); !written) {
      unsaved_ = true;
      return Fail(written.error());
    }
  }
  if (auto saved = doc_->Save(save_path_); !saved) {
    unsaved_ = true;
    return Fail(saved.error());
  }
  dirty_.assign(elements_.size(), false);
  unsaved_ = false;
  return {};
}

Result<void> StudioModel::SaveAgain() {
  if (!doc_) return Fail(ErrorCode::kInvalidArgument, "no annotation is open");
  return Save();
}

void StudioModel::Remember(KeyPoseTrack before) {
  dirty_[*selected_] = true;
  undo_.push_back(Edit{*selected_, std::move(before), time_s_});
  redo_.clear();
  // Each entry holds a whole element's keys: at most kMaxUndo entries, and
  // at most kMaxUndoKeys keys in all (a long capture session's element
  // would otherwise cost memory that grows with the square of its keys).
  size_t keys = 0;
  for (const Edit& e : undo_) keys += e.keys.size();
  while (undo_.size() > 1 && (undo_.size() > kMaxUndo || keys > kMaxUndoKeys)) {
    keys -= undo_.front().keys.size();
    undo_.erase(undo_.begin());
  }
}

Result<void> StudioModel::Restore(std::vector<Edit>* from, std::vector<Edit>* to,
                                  const char* what) {
  if (from->empty()) return Fail(ErrorCode::kNotFound, std::string("nothing to ") + what);
  Edit edit = std::move(from->back());
  from->pop_back();
  to->push_back(Edit{edit.element, tracks_[edit.element], edit.time_s});
  tracks_[edit.element] = std::move(edit.keys);
  dirty_[edit.element] = true;
  selected_ = edit.element;
  UpdateElement(edit.element);
  time_s_ = std::clamp(edit.time_s, elements_[edit.element].range_start_s,
                       elements_[edit.element].range_end_s);
  UpdatePose();
  return Save();
}

Result<void> StudioModel::Undo() { return Restore(&undo_, &redo_, "undo"); }

Result<void> StudioModel::Redo() { return Restore(&redo_, &undo_, "redo"); }

Result<double> StudioModel::SetKey() { return PutKey(nullptr); }

Result<double> StudioModel::SetKey(const Pose& pose) { return PutKey(&pose); }

Result<double> StudioModel::PutKey(const Pose* given) {
  if (!selected_) {
    return Fail(ErrorCode::kInvalidArgument, "no element is selected to set a key pose in");
  }
  if (given == nullptr && live_ && !live_pose_) {
    return Fail(ErrorCode::kNotFound,
                "live, but there is no pose from the puppet (none sent yet, or it is "
                "unplugged); turn live off to key the pose shown");
  }
  KeyPoseTrack& track = tracks_[*selected_];
  const KeyPoseTrack before = track;
  const int64_t frame = TargetFrame();
  KeyPose key;
  if (const std::optional<size_t> at = KeyAtTime()) {
    // A key on the frame keeps its own time and frame number (a file's keys
    // need not sit on our frames).
    key.time_s = track.keys()[*at].time_s;
    key.frame = track.keys()[*at].frame;
  } else {
    key.time_s = static_cast<double>(frame) / fps_;
    key.frame = frame;
  }
  // The time moves onto the key, and the pose shown there is taken, before
  // any key goes: it is the pose the annotator saw.
  time_s_ = key.time_s;
  UpdatePose();
  key.pose = given != nullptr ? *given : pose();
  // Every key on the frame goes; the new one takes their place.
  for (size_t i = track.size(); i-- > 0;) {
    if (FrameOf(track.keys()[i].time_s) == frame) track.Remove(i);
  }
  if (auto inserted = track.Insert(skeleton_, key); !inserted) {
    track = before;
    UpdatePose();
    return Fail(inserted.error());
  }
  Remember(before);
  UpdateElement(*selected_);
  UpdatePose();
  if (auto saved = Save(); !saved) return Fail(saved.error());
  return key.time_s;
}

Result<void> StudioModel::DeleteKey() {
  if (!selected_) return Fail(ErrorCode::kInvalidArgument, "no element is selected");
  const std::optional<size_t> at = KeyAtTime();
  const PoseElement& e = elements_[*selected_];
  if (!at) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.3f", time_s_);
    return Fail(ErrorCode::kNotFound, "track '" + e.track + "' element " +
                                          std::to_string(e.index) +
                                          " has no key pose on the frame at " + buf + " s");
  }
  KeyPoseTrack& track = tracks_[*selected_];
  if (track.size() == 1) {
    return Fail(ErrorCode::kInvalidArgument,
                "the element's only key pose stays (an element keeps one; remove the element "
                "in ANVIL)");
  }
  Remember(track);
  track.Remove(*at);
  UpdateElement(*selected_);
  UpdatePose();
  return Save();
}

void StudioModel::SetView(View view, int width, int height) {
  view_ = view;
  auto figure = BuildFigure(skeleton_, pose_, RenderStyle{}, meshes());
  if (figure) camera_ = FigureCamera(*figure, view, std::max(width, 1), std::max(height, 1));
}

void StudioModel::Resize(int width, int height) {
  camera_.width_mm = std::max(width, 1);
  camera_.height_mm = std::max(height, 1);
}

void StudioModel::Orbit(double dx_px, double dy_px) {
  constexpr double kRadPerPx = 0.5 * std::numbers::pi / 180.0;
  camera_.Orbit(-dx_px * kRadPerPx, dy_px * kRadPerPx);
}

void StudioModel::Zoom(double factor) { camera_.Zoom(factor); }

namespace {

std::vector<std::string> Words(std::string_view line) {
  std::vector<std::string> out;
  std::istringstream in{std::string(line)};
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

std::optional<double> Number(const std::string& s) {
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

}  // namespace

Result<std::vector<StudioAction>> ParseStudioScript(std::string_view text,
                                                    const std::string& file_for_errors) {
  std::vector<StudioAction> actions;
  int64_t line_no = 0;
  size_t at = 0;
  while (at <= text.size()) {
    size_t end = text.find('\n', at);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(at, end - at);
    at = end + 1;
    ++line_no;
    const std::vector<std::string> w = Words(line);
    if (w.empty() || w[0][0] == '#') continue;
    const auto fail = [&](const std::string& what) {
      return Fail(
          Error{ErrorCode::kParse, "'" + w[0] + "': " + what, file_for_errors, line_no, 0, -1, {}});
    };
    StudioAction a;
    a.line = line_no;
    const std::string& verb = w[0];
    const auto want = [&](size_t n) { return w.size() == n + 1; };
    if (verb == "select") {
      if (!want(2)) return fail("wants TRACK INDEX");
      int64_t index = 0;
      const auto [stop, ec] = std::from_chars(w[2].data(), w[2].data() + w[2].size(), index);
      if (ec != std::errc() || stop != w[2].data() + w[2].size()) {
        return fail("INDEX '" + w[2] + "' is not an integer");
      }
      a.kind = StudioAction::Kind::kSelect;
      a.text = w[1];
      a.index = index;
    } else if (verb == "time" || verb == "advance" || verb == "zoom") {
      if (!want(1)) return fail("wants one number");
      const auto v = Number(w[1]);
      if (!v) return fail("'" + w[1] + "' is not a finite number");
      if (verb == "zoom" && !(*v > 0.0)) return fail("the factor must be > 0");
      a.kind = verb == "time"      ? StudioAction::Kind::kTime
               : verb == "advance" ? StudioAction::Kind::kAdvance
                                   : StudioAction::Kind::kZoom;
      a.a = *v;
    } else if (verb == "orbit") {
      if (!want(2)) return fail("wants DX DY (pixels)");
      const auto x = Number(w[1]), y = Number(w[2]);
      if (!x || !y) return fail("DX and DY must be finite numbers");
      a.kind = StudioAction::Kind::kOrbit;
      a.a = *x;
      a.b = *y;
    } else if (verb == "interpolation") {
      if (!want(1)) return fail("wants slerp, nlerp or spline");
      if (auto i = ParseInterpolation(w[1]); !i) return fail(i.error().message);
      a.kind = StudioAction::Kind::kInterpolation;
      a.text = w[1];
    } else if (verb == "view") {
      if (!want(1)) return fail("wants front, side or top");
      if (auto v = ParseView(w[1]); !v) return fail(v.error().message);
      a.kind = StudioAction::Kind::kView;
      a.text = w[1];
    } else if (verb == "panels") {
      if (!want(1) || (w[1] != "on" && w[1] != "off")) return fail("wants on or off");
      a.kind = StudioAction::Kind::kPanels;
      a.on = w[1] == "on";
    } else if (verb == "screenshot") {
      if (!want(1)) return fail("wants FILE.png");
      a.kind = StudioAction::Kind::kScreenshot;
      a.text = w[1];
    } else if (verb == "live") {
      if (!want(1) || (w[1] != "on" && w[1] != "off")) return fail("wants on or off");
      a.kind = StudioAction::Kind::kLive;
      a.on = w[1] == "on";
    } else if (verb == "play" || verb == "pause" || verb == "quit" || verb == "key" ||
               verb == "delete-key" || verb == "undo" || verb == "redo" ||
               verb == "wait-puppet") {
      if (!want(0)) return fail("takes no argument");
      a.kind = verb == "play"         ? StudioAction::Kind::kPlay
               : verb == "pause"      ? StudioAction::Kind::kPause
               : verb == "key"        ? StudioAction::Kind::kKey
               : verb == "delete-key" ? StudioAction::Kind::kDeleteKey
               : verb == "undo"       ? StudioAction::Kind::kUndo
               : verb == "redo"       ? StudioAction::Kind::kRedo
               : verb == "wait-puppet" ? StudioAction::Kind::kWaitPuppet
                                      : StudioAction::Kind::kQuit;
    } else {
      return Fail(Error{ErrorCode::kParse,
                        "unknown action '" + verb +
                            "' (select, time, interpolation, play, pause, advance, view, orbit, "
                            "zoom, key, delete-key, undo, redo, live, wait-puppet, panels, "
                            "screenshot, quit)",
                        file_for_errors,
                        line_no,
                        0,
                        -1,
                        {}});
    }
    actions.push_back(std::move(a));
  }
  return actions;
}

Result<void> ApplyStudioAction(const StudioAction& action, int width, int height,
                               StudioModel* model) {
  switch (action.kind) {
    case StudioAction::Kind::kSelect:
      return model->Select(action.text, action.index);
    case StudioAction::Kind::kTime:
      model->SetTime(action.a);
      return {};
    case StudioAction::Kind::kInterpolation: {
      auto i = ParseInterpolation(action.text);
      if (!i) return Fail(i.error());
      model->SetInterpolation(*i);
      return {};
    }
    case StudioAction::Kind::kPlay:
      model->SetPlaying(true);
      return {};
    case StudioAction::Kind::kPause:
      model->SetPlaying(false);
      return {};
    case StudioAction::Kind::kAdvance:
      model->Advance(action.a);
      return {};
    case StudioAction::Kind::kView: {
      auto v = ParseView(action.text);
      if (!v) return Fail(v.error());
      model->SetView(*v, width, height);
      return {};
    }
    case StudioAction::Kind::kOrbit:
      model->Orbit(action.a, action.b);
      return {};
    case StudioAction::Kind::kZoom:
      model->Zoom(action.a);
      return {};
    case StudioAction::Kind::kKey: {
      auto t = model->SetKey();
      if (!t) return Fail(t.error());
      return {};
    }
    case StudioAction::Kind::kDeleteKey:
      return model->DeleteKey();
    case StudioAction::Kind::kUndo:
      return model->Undo();
    case StudioAction::Kind::kRedo:
      return model->Redo();
    case StudioAction::Kind::kLive:
      model->SetLive(action.on);
      return {};
    case StudioAction::Kind::kWaitPuppet:
    case StudioAction::Kind::kPanels:
    case StudioAction::Kind::kScreenshot:
    case StudioAction::Kind::kQuit:
      return {};
  }
  return {};
}

}  // namespace pb::gui

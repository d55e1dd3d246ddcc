#include "gui/studio_model.h"

#include <algorithm>
#include <charconv>
#include <cmath>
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
      elements.push_back(PoseElement{track.name, e.index, keys->keys().size(),
                                     keys->keys().front().time_s, keys->keys().back().time_s});
      tracks.push_back(std::move(*keys));
    }
  }
  path_ = anvil_path;
  elements_ = std::move(elements);
  tracks_ = std::move(tracks);
  selected_.reset();
  playing_ = false;
  if (!elements_.empty()) return Select(0);
  pose_ = Pose::Rest(skeleton_);
  return {};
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
  time_s_ = std::clamp(t_s, e.first_key_s, e.last_key_s);
  UpdatePose();
}

void StudioModel::Advance(double dt_s) {
  if (!playing_ || !selected_ || !(dt_s > 0.0) || !std::isfinite(dt_s)) return;
  const PoseElement& e = elements_[*selected_];
  const double length = e.last_key_s - e.first_key_s;
  double t = time_s_ + dt_s;
  if (length <= 0.0) {
    t = e.first_key_s;
  } else if (t > e.last_key_s) {
    t = e.first_key_s + std::fmod(t - e.first_key_s, length);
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
    } else if (verb == "play" || verb == "pause" || verb == "quit") {
      if (!want(0)) return fail("takes no argument");
      a.kind = verb == "play"    ? StudioAction::Kind::kPlay
               : verb == "pause" ? StudioAction::Kind::kPause
                                 : StudioAction::Kind::kQuit;
    } else {
      return Fail(Error{ErrorCode::kParse,
                        "unknown action '" + verb +
                            "' (select, time, interpolation, play, pause, advance, view, orbit, "
                            "zoom, panels, screenshot, quit)",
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
    case StudioAction::Kind::kPanels:
    case StudioAction::Kind::kScreenshot:
    case StudioAction::Kind::kQuit:
      return {};
  }
  return {};
}

}  // namespace pb::gui

// gui/studio_model.h: what the pose studio shows and does, without a window:
// the annotation's key-pose elements, the selected one played back, and the
// camera. The studio's panels (gui/studio_main.cc) and its --script both
// drive the studio through this, and the tests drive it directly.
//
// The studio plays key poses back; it does not edit them yet.
//
// Thread safety: a plain value, one thread at a time.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/animation/interpolation.h"
#include "core/animation/key_pose_track.h"
#include "core/animation/pose.h"
#include "core/formats/anvil_annotation.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"
#include "core/view/camera.h"
#include "gui/figure_meshes.h"
#include "gui/skeleton_renderer.h"

namespace pb::gui {

// An annotation element that holds key poses.
struct PoseElement {
  std::string track;
  int64_t index = 0;
  size_t keys = 0;
  double first_key_s = 0.0;  // video time
  double last_key_s = 0.0;
};

class StudioModel {
 public:
  explicit StudioModel(Skeleton skeleton);

  // Reads the annotation and every element's key poses ("pose" attribute)
  // and selects the first element that has some. Fails, keeping what was
  // open, when the file does not read or one element's poses do not
  // (with the file, line and element path of the error).
  Result<void> Open(const std::string& anvil_path);

  const Skeleton& skeleton() const { return skeleton_; }
  // A COLLADA skeleton's meshes, bound to skeleton() (gui/figure_meshes.h),
  // drawn posed with it; null for none.
  void SetMeshes(std::optional<FigureMeshes> meshes) { meshes_ = std::move(meshes); }
  const FigureMeshes* meshes() const { return meshes_ ? &*meshes_ : nullptr; }
  const std::string& path() const { return path_; }
  const std::vector<PoseElement>& elements() const { return elements_; }
  // The selected element (index into elements()), or nullopt.
  std::optional<size_t> selected() const { return selected_; }

  // Selects elements()[i], moves the time to its first key, and frames it
  // in the current view (as SetView).
  Result<void> Select(size_t i);
  // Selects the element `index` of `track`.
  Result<void> Select(const std::string& track, int64_t index);

  Interpolation interpolation() const { return interpolation_; }
  void SetInterpolation(Interpolation interpolation);

  // Video time, kept within the selected element's first and last key.
  double time_s() const { return time_s_; }
  void SetTime(double t_s);
  bool playing() const { return playing_; }
  void SetPlaying(bool playing) { playing_ = playing; }
  // Moves the time on by dt_s while playing, from the last key back to the
  // first.
  void Advance(double dt_s);

  // The pose at time_s() (the rest pose with nothing selected).
  const Pose& pose() const { return pose_; }

  // The camera: a standard view framing the figure (SetView, as `posebridge
  // render` frames it), turned and zoomed from there.
  const Camera& camera() const { return camera_; }
  View view() const { return view_; }
  // Frames the current pose in `view` on a width x height framebuffer.
  void SetView(View view, int width, int height);
  // Keeps the camera, on a framebuffer of a new size.
  void Resize(int width, int height);
  // Turns the eye about the target (a mouse drag of dx, dy pixels turns it
  // by 0.5 degrees a pixel) and magnifies by `factor`.
  void Orbit(double dx_px, double dy_px);
  void Zoom(double factor);

 private:
  void UpdatePose();

  Skeleton skeleton_;
  std::optional<FigureMeshes> meshes_;
  std::string path_;
  std::vector<PoseElement> elements_;
  std::vector<KeyPoseTrack> tracks_;  // per element
  std::optional<size_t> selected_;
  Interpolation interpolation_ = Interpolation::kSlerp;
  double time_s_ = 0.0;
  bool playing_ = false;
  Pose pose_;
  View view_ = View::kFront;
  Camera camera_;
};

// One line of a studio script (--script FILE): what the panels' controls
// do, one action a line, run one per frame:
//   select TRACK INDEX | time S | interpolation slerp|nlerp|spline |
//   play | pause | advance S | view front|side|top | orbit DX DY | zoom F |
//   panels on|off | screenshot FILE.png | quit
// Empty lines and lines starting with '#' are skipped.
struct StudioAction {
  enum class Kind {
    kSelect,
    kTime,
    kInterpolation,
    kPlay,
    kPause,
    kAdvance,
    kView,
    kOrbit,
    kZoom,
    kPanels,
    kScreenshot,
    kQuit
  };
  Kind kind = Kind::kQuit;
  std::string text;         // track, interpolation, view, file
  double a = 0.0, b = 0.0;  // numbers
  int64_t index = 0;
  bool on = true;
  int64_t line = 0;  // in the script, for errors
};

// The script's actions; fails (kParse, file and line) on an unknown action
// or a malformed argument.
Result<std::vector<StudioAction>> ParseStudioScript(std::string_view text,
                                                    const std::string& file_for_errors);

// Applies one action that changes the model (not panels, screenshot, quit:
// the studio's loop does those). `width`/`height`: the framebuffer.
Result<void> ApplyStudioAction(const StudioAction& action, int width, int height,
                               StudioModel* model);

}  // namespace pb::gui

// gui/studio_model.h: what the pose studio shows and does, without a window:
// the annotation's key-pose elements, the selected one played back, and the
// camera. The studio's panels (gui/studio_main.cc) and its --script both
// drive the studio through this, and the tests drive it directly.
//
// The studio plays key poses back and edits them: a key pose set at the
// current time (the pose shown, which is the puppet's when the studio is
// live), or one taken away. Every edit is saved at once, atomically, to the
// annotation (or to the file SetSavePath names), as `posebridge capture`
// saves after every key. An edit a save could not write stays here, marked
// unsaved(), until a save succeeds.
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

// The frame rates the studio takes (--fps, and a file's keys).
inline constexpr double kMinFps = 1.0;
inline constexpr double kMaxFps = 1000.0;
// The times the studio opens (|t| at most; 31 years of video).
inline constexpr double kMaxTimeS = 1e9;
// What Undo keeps: the last kMaxUndo edits, with at most kMaxUndoKeys key
// poses in all.
inline constexpr size_t kMaxUndo = 1000;
inline constexpr size_t kMaxUndoKeys = 100000;

// An annotation element that holds key poses.
struct PoseElement {
  std::string track;
  int64_t index = 0;
  size_t keys = 0;
  double first_key_s = 0.0;  // video time
  double last_key_s = 0.0;
  // The times the studio scrubs and plays over: the element's span (its
  // start and end, where the file gives them) and its keys together.
  double range_start_s = 0.0;
  double range_end_s = 0.0;
};

class StudioModel {
 public:
  explicit StudioModel(Skeleton skeleton);

  // Reads the annotation and every element's key poses ("pose" attribute)
  // and selects the first element that has some. Fails, keeping what was
  // open, when the file does not read or one element's poses do not
  // (with the file, line and element path of the error), and with
  // kUnsupported for a time beyond kMaxTimeS. Edits are saved
  // to `anvil_path` from then on, and new keys are numbered at the frame
  // rate the file's keys show (FileFps), else 25 fps.
  Result<void> Open(const std::string& anvil_path);

  // Where edits are saved (default: the file Open read).
  void SetSavePath(std::string path) { save_path_ = std::move(path); }
  const std::string& save_path() const { return save_path_; }
  // The video's frame rate: new keys sit on its frames. SetFps ignores a
  // rate outside [kMinFps, kMaxFps].
  double fps() const { return fps_; }
  void SetFps(double fps);
  // Where fps() comes from, for the panel ("the file's keys", "set", ...).
  const std::string& fps_source() const { return fps_source_; }

  // Sets pose() as the key pose of the selected element at the video frame
  // nearest to time_s() (within the element's range when it holds a frame),
  // and saves. A key on that frame is replaced, keeping its own time and
  // frame number (the nearest one, when several share the frame; the others
  // go). The time moves onto the key first. Fails with kInvalidArgument
  // when nothing is selected, with kNotFound when live() is on without a
  // live pose, and with the save's error (the edit is kept, and saved with
  // the next save; the file keeps what it held). Returns the key's time.
  Result<double> SetKey();
  // The same with `pose` (a pose the puppet's capture button took).
  Result<double> SetKey(const Pose& pose);
  // Takes away the selected element's key on the frame nearest to time_s()
  // (the one nearest to time_s() when several share the frame), and saves.
  // Fails with kNotFound when no key is on that frame (the message names
  // the element), and with kInvalidArgument for the element's only key (an
  // element keeps one) or with nothing selected.
  Result<void> DeleteKey();
  // Takes the last edit back (SetKey or DeleteKey, of any element: that
  // element is selected again, at the edit's time) and saves; Redo does it
  // again. An edit clears what Redo would do. Fails with kNotFound when
  // there is nothing to take back (or redo), and with the save's error
  // (the undo is kept, as an edit is). The last kMaxUndo edits are kept
  // (fewer when they hold over kMaxUndoKeys keys).
  Result<void> Undo();
  Result<void> Redo();
  bool can_undo() const { return !undo_.empty(); }
  bool can_redo() const { return !redo_.empty(); }

  // The selected element's key on the frame nearest to time_s(), if any.
  std::optional<size_t> KeyAtTime() const;
  const KeyPoseTrack* selected_keys() const {
    return selected_ ? &tracks_[*selected_] : nullptr;
  }
  // An edit that the last save did not write (see SetKey).
  bool unsaved() const { return unsaved_; }
  // Saves every edit again (after a failed save, e.g. to a disk that is
  // back); fails as a save fails, or with kInvalidArgument with nothing open.
  Result<void> SaveAgain();

  // The puppet's pose (gui/live_puppet.h), shown instead of the key poses
  // while live() is on; nullopt until its first frame.
  void SetLivePose(std::optional<Pose> pose);
  bool has_live_pose() const { return live_pose_.has_value(); }
  bool live() const { return live_; }
  void SetLive(bool on);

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

  // Video time, kept within the selected element's range.
  double time_s() const { return time_s_; }
  void SetTime(double t_s);
  bool playing() const { return playing_; }
  void SetPlaying(bool playing) { playing_ = playing; }
  // Moves the time on by dt_s while playing, from the end of the range
  // back to its start.
  void Advance(double dt_s);

  // What the studio shows: the puppet's pose when live() and there is one,
  // else the key poses' pose at time_s() (the rest pose with nothing
  // selected).
  const Pose& pose() const { return live_ && live_pose_ ? *live_pose_ : pose_; }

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
  void UpdateElement(size_t i);
  int64_t FrameOf(double t_s) const;
  // The frame SetKey keys and KeyAtTime looks at: the one nearest to
  // time_s(), moved inside the selected element's range when it has one.
  int64_t TargetFrame() const;
  // An edit of the selected element: its keys before it go on the undo
  // list, and what Redo would do is gone.
  void Remember(KeyPoseTrack before);
  // Undo's and Redo's work: `from`'s last entry swapped in, its inverse on
  // `to`.
  struct Edit {
    size_t element = 0;
    KeyPoseTrack keys;  // the element's keys before the edit
    double time_s = 0.0;
  };
  Result<void> Restore(std::vector<Edit>* from, std::vector<Edit>* to, const char* what);
  // SetKey's work: `pose`, or pose() at the frame's time when null.
  Result<double> PutKey(const Pose* pose);
  Result<void> Save();

  Skeleton skeleton_;
  std::optional<AnvilAnnotation> doc_;
  std::string save_path_;
  double fps_ = 25.0;
  std::string fps_source_ = "the default";
  bool unsaved_ = false;
  std::vector<bool> dirty_;  // per element: edited since the last save
  std::vector<Edit> undo_, redo_;
  std::optional<Pose> live_pose_;
  bool live_ = false;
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

// The frame rate `tracks`' keys were numbered at: frame / time of the key
// with the largest frame (a standard video rate when within 0.5 % of one),
// when every key lies within one frame of where that rate puts it;
// nullopt when no key has a frame, or the keys fit no one rate.
std::optional<double> FileFps(const std::vector<KeyPoseTrack>& tracks);

// One line of a studio script (--script FILE): what the panels' controls
// do, one action a line, run one per frame:
//   select TRACK INDEX | time S | interpolation slerp|nlerp|spline |
//   play | pause | advance S | view front|side|top | orbit DX DY | zoom F |
//   key | delete-key | undo | redo | live on|off | wait-puppet |
//   panels on|off | screenshot FILE.png | quit
// (key: SetKey; delete-key: DeleteKey; wait-puppet: the studio's loop runs
// frames until the puppet's recording has ended, and reads the puppet only
// then, so that a recording plays at a known point of the script.)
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
    kKey,
    kDeleteKey,
    kUndo,
    kRedo,
    kLive,
    kWaitPuppet,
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

// Applies one action that changes the model (not panels, screenshot,
// wait-puppet, quit: the studio's loop does those). `width`/`height`: the framebuffer.
Result<void> ApplyStudioAction(const StudioAction& action, int width, int height,
                               StudioModel* model);

}  // namespace pb::gui

// The pose studio: its model (no window) and the real program under Xvfb,
// driven by a script, whose screenshot shows what `posebridge render` draws.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <limits>
#include <thread>

#include "core/io/file.h"
#include "core/skeleton/default_humanoid.h"
#include "gui/image.h"
#include "gui/live_puppet.h"
#include "protocols/hid/hid_recording.h"
#include "protocols/mapping/mapping_file.h"
#include "simulators/fault_injection.h"
#include "simulators/virtual_puppet.h"
#include "gui/studio_model.h"
#include "tests/helpers/test_data.h"

namespace pb::gui {
namespace {

const std::string kAnvil = testing::SourcePath("examples/gestures.anvil");

TEST(StudioModel, ListsTheElementsWithKeyPosesAndPlaysOneBack) {
  StudioModel model(DefaultHumanoid());
  EXPECT_FALSE(model.selected().has_value());
  ASSERT_TRUE(model.Open(kAnvil).has_value());
  auto doc = AnvilAnnotation::Load(kAnvil);
  const Skeleton skeleton = DefaultHumanoid();
  ASSERT_GE(model.elements().size(), 2u);
  for (const PoseElement& e : model.elements()) {
    auto keys = doc->ReadKeyPoses(skeleton, e.track, e.index);
    ASSERT_TRUE(keys.has_value());
    EXPECT_EQ(e.keys, keys->keys().size());
    EXPECT_EQ(e.first_key_s, keys->keys().front().time_s);
    EXPECT_EQ(e.last_key_s, keys->keys().back().time_s);
  }
  // The range is the element's span and its keys together: element 0 is
  // 1-2.4 s with keys at 1, 1.6 and 2.2 s.
  EXPECT_EQ(model.elements()[0].range_start_s, 1.0);
  EXPECT_EQ(model.elements()[0].range_end_s, 2.4);
  EXPECT_EQ(model.elements()[0].last_key_s, 2.2);
  ASSERT_EQ(model.selected(), std::optional<size_t>(0));
  const PoseElement e = model.elements()[0];
  EXPECT_EQ(model.time_s(), e.first_key_s);

  // The pose is the track's sample at the time, clamped to the range.
  const double mid = 0.5 * (e.first_key_s + e.last_key_s);
  model.SetTime(mid);
  auto want = doc->ReadKeyPoses(skeleton, e.track, e.index)->Sample(skeleton, mid);
  ASSERT_TRUE(want.has_value());
  for (size_t j = 0; j < want->local_rotations.size(); ++j) {
    EXPECT_EQ(model.pose().local_rotations[j].coeffs(), want->local_rotations[j].coeffs()) << j;
  }
  model.SetTime(e.range_end_s + 10.0);
  EXPECT_EQ(model.time_s(), e.range_end_s);
  model.SetTime(e.range_start_s - 10.0);
  EXPECT_EQ(model.time_s(), e.range_start_s);

  // Playing wraps from the range's end to its start; paused, time stands.
  model.SetTime(e.range_end_s - 0.1);
  model.Advance(0.3);
  EXPECT_EQ(model.time_s(), e.range_end_s - 0.1);
  model.SetPlaying(true);
  model.Advance(0.3);
  EXPECT_NEAR(model.time_s(), e.range_start_s + 0.2, 1e-9);

  // Selecting frames the element's first key in the current view.
  ASSERT_TRUE(model.Select(size_t{1}).has_value());
  auto first = BuildFigure(model.skeleton(), model.pose(), RenderStyle{});
  ASSERT_TRUE(first.has_value());
  const Camera framed =
      FigureCamera(*first, model.view(), static_cast<int>(model.camera().width_mm),
                   static_cast<int>(model.camera().height_mm));
  EXPECT_EQ(model.camera().target_m, framed.target_m);
  EXPECT_EQ(model.camera().ortho_height_m, framed.ortho_height_m);
  EXPECT_TRUE(model.Select(e.track, e.index).has_value());
  EXPECT_FALSE(model.Select("gesture", 99).has_value());
  EXPECT_FALSE(model.Select(size_t{99}).has_value());
}

TEST(StudioModel, AFileThatDoesNotReadKeepsWhatWasOpen) {
  StudioModel model(DefaultHumanoid());
  ASSERT_TRUE(model.Open(kAnvil).has_value());
  const size_t n = model.elements().size();
  const std::string dir = testing::TempDir("studio-bad");
  ASSERT_TRUE(WriteFileAtomic(dir + "/bad.anvil", "<annotation><body>").has_value());
  auto r = model.Open(dir + "/bad.anvil");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().file, dir + "/bad.anvil");
  EXPECT_EQ(model.path(), kAnvil);
  EXPECT_EQ(model.elements().size(), n);
}

TEST(StudioModel, TheStandardViewsFrameAsRenderDoes) {
  StudioModel model(DefaultHumanoid());
  ASSERT_TRUE(model.Open(kAnvil).has_value());
  model.SetTime(1.44);
  model.SetView(View::kSide, 640, 480);
  auto figure = BuildFigure(model.skeleton(), model.pose(), RenderStyle{});
  ASSERT_TRUE(figure.has_value());
  const Camera want = FigureCamera(*figure, View::kSide, 640, 480);
  EXPECT_EQ(model.camera().yaw_rad, want.yaw_rad);
  EXPECT_EQ(model.camera().ortho_height_m, want.ortho_height_m);
  EXPECT_EQ(model.camera().target_m, want.target_m);
  // A drag to the right turns the eye to the left (yaw down), by half a
  // degree a pixel; a zoom of 2 halves the height shown.
  model.Orbit(20.0, 0.0);
  EXPECT_NEAR(model.camera().yaw_rad, want.yaw_rad - 10.0 * std::numbers::pi / 180.0, 1e-12);
  model.Zoom(2.0);
  EXPECT_NEAR(model.camera().ortho_height_m, 0.5 * want.ortho_height_m, 1e-12);
}

// A copy of the example annotation to edit, in its own directory.
std::string EditableCopy(const std::string& dir) {
  const std::string path = dir + "/gestures.anvil";
  std::filesystem::copy_file(kAnvil, path, std::filesystem::copy_options::overwrite_existing);
  return path;
}

// The selected element's keys (a copy; empty with nothing selected).
KeyPoseTrack Keys(const StudioModel& model) {
  const KeyPoseTrack* keys = model.selected_keys();
  return keys != nullptr ? *keys : KeyPoseTrack{};
}

void ExpectSamePose(const Pose& got, const Pose& want, const std::string& what) {
  ASSERT_EQ(got.local_rotations.size(), want.local_rotations.size()) << what;
  for (size_t j = 0; j < want.local_rotations.size(); ++j) {
    EXPECT_LT((got.local_rotations[j].coeffs() - want.local_rotations[j].coeffs()).norm(), 1e-12)
        << what << ", joint " << j;
  }
  EXPECT_LT((got.root_translation_m - want.root_translation_m).norm(), 1e-12) << what;
}

// What the file on disk holds: the original annotation with exactly `keys`
// written into the element, byte for byte (nothing else in it changes).
void ExpectFileHolds(const std::string& path, const std::string& original_path,
                     const std::string& track, int64_t index, const KeyPoseTrack& keys) {
  auto want = AnvilAnnotation::Load(original_path);
  ASSERT_TRUE(want.has_value());
  ASSERT_TRUE(want->WriteKeyPoses(DefaultHumanoid(), track, index, keys).has_value());
  EXPECT_EQ(ReadFile(path).value_or(""), want->Serialize()) << path;
}

TEST(StudioModel, SetsAndDeletesKeysOnFramesAndSavesEveryEdit) {
  const std::string dir = testing::TempDir("studio-edit");
  const std::string path = EditableCopy(dir);
  const Skeleton skeleton = DefaultHumanoid();
  StudioModel model(DefaultHumanoid());
  EXPECT_EQ(model.SetKey().error().code, ErrorCode::kInvalidArgument);  // nothing open
  ASSERT_TRUE(model.Open(path).has_value());
  EXPECT_EQ(model.save_path(), path);
  EXPECT_EQ(model.fps(), 25.0);  // the file's first key: time 1, frame 25
  ASSERT_TRUE(model.Select("gesture", 0).has_value());
  const KeyPoseTrack before = Keys(model);
  ASSERT_EQ(before.size(), 3u);

  // Between keys, on no frame: the key goes to the nearest frame (1.305 s
  // is frame 32.6, so 33, 1.32 s) with the pose interpolated there.
  model.SetTime(1.305);
  EXPECT_FALSE(model.KeyAtTime().has_value());
  const Pose at_frame = *before.Sample(skeleton, 1.32);
  auto t = model.SetKey();
  ASSERT_TRUE(t.has_value()) << t.error().ToString();
  EXPECT_EQ(*t, 33.0 / 25.0);
  EXPECT_EQ(model.time_s(), 33.0 / 25.0);
  EXPECT_FALSE(model.unsaved());
  ASSERT_EQ(Keys(model).size(), 4u);
  EXPECT_EQ(model.elements()[0].keys, 4u);
  const KeyPose added = Keys(model).keys()[1];
  EXPECT_EQ(added.frame, 33);
  ExpectSamePose(added.pose, at_frame, "the new key");
  ExpectFileHolds(path, kAnvil, "gesture", 0, Keys(model));
  // Read back by a fresh model, the key is there.
  StudioModel reread(DefaultHumanoid());
  ASSERT_TRUE(reread.Open(path).has_value());
  ASSERT_TRUE(reread.Select("gesture", 0).has_value());
  ASSERT_EQ(Keys(reread).size(), 4u);
  ExpectSamePose(Keys(reread).keys()[1].pose, at_frame, "the key read back");

  // On a key, with live off, the pose shown is the key's own, and setting
  // the key keeps it (the pose is taken before the key is replaced).
  model.SetTime(2.2);
  ASSERT_TRUE(model.SetKey().has_value());
  ExpectSamePose(Keys(model).keys().back().pose, before.keys().back().pose, "a key set on itself");

  // Live, the pose shown (and keyed) is the puppet's; a key on the same
  // frame is replaced.
  Pose raised = Pose::Rest(skeleton);
  raised.local_rotations[static_cast<size_t>(*skeleton.FindJoint("l_shoulder"))] =
      Quat(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()));
  EXPECT_FALSE(model.live());
  model.SetLive(true);  // live, with no pose from the puppet yet: no key
  auto no_pose = model.SetKey();
  ASSERT_FALSE(no_pose.has_value());
  EXPECT_EQ(no_pose.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(Keys(model).size(), 4u);
  model.SetLivePose(raised);
  ExpectSamePose(model.pose(), raised, "live");
  model.SetTime(1.61);  // frame 40.25: the key at 1.6 s (frame 40)
  ASSERT_TRUE(model.KeyAtTime().has_value());
  ASSERT_TRUE(model.SetKey().has_value());
  ASSERT_EQ(Keys(model).size(), 4u);
  ExpectSamePose(Keys(model).keys()[2].pose, raised, "the replaced key");
  EXPECT_EQ(Keys(model).keys()[2].time_s, 1.6);
  model.SetLive(false);
  ExpectFileHolds(path, kAnvil, "gesture", 0, Keys(model));

  // A captured pose keys as given, whatever is shown.
  model.SetTime(2.4);
  ASSERT_TRUE(model.SetKey(raised).has_value());
  EXPECT_EQ(model.elements()[0].last_key_s, 2.4);
  ExpectSamePose(Keys(model).keys().back().pose, raised, "the captured key");

  // Deleting: the frame's key goes; no key on a frame is kNotFound.
  model.SetTime(1.32);
  ASSERT_TRUE(model.DeleteKey().has_value());
  EXPECT_EQ(Keys(model).size(), 4u);
  EXPECT_EQ(model.DeleteKey().error().code, ErrorCode::kNotFound);
  ExpectFileHolds(path, kAnvil, "gesture", 0, Keys(model));
  for (double at : {1.6, 2.2, 2.4}) {
    model.SetTime(at);
    ASSERT_TRUE(model.DeleteKey().has_value()) << at;
  }
  model.SetTime(1.0);
  auto last = model.DeleteKey();
  ASSERT_FALSE(last.has_value());
  EXPECT_EQ(last.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(last.error().message.find("only key pose"), std::string::npos);
  EXPECT_EQ(Keys(model).size(), 1u);
}

KeyPoseTrack TrackAt(const std::vector<std::pair<double, int64_t>>& keys) {
  const Skeleton skeleton = DefaultHumanoid();
  KeyPoseTrack track;
  for (const auto& [t, frame] : keys) {
    EXPECT_TRUE(track.Insert(skeleton, KeyPose{t, frame, Pose::Rest(skeleton)}).has_value());
  }
  return track;
}

TEST(StudioModel, TakesTheFrameRateTheKeysShowOrNone) {
  EXPECT_EQ(FileFps({TrackAt({{0.0, 0}, {1.0, 25}, {3.2, 80}})}), 25.0);
  // As `posebridge capture` writes them: the time of the device's frame.
  EXPECT_EQ(FileFps({TrackAt({{1.7999999999999998, 45}}), TrackAt({{3.41, 85}})}), 25.0);
  EXPECT_EQ(FileFps({TrackAt({{1.0, 30}, {2.5, 75}})}), 30.0);
  EXPECT_EQ(FileFps({TrackAt({{1.001, 30}, {100.1, 3000}})}), 29.97);
  EXPECT_NEAR(*FileFps({TrackAt({{2.0, 37}})}), 18.5, 1e-12);  // no standard rate
  EXPECT_EQ(FileFps({TrackAt({{0.0, 0}, {1.0, 0}})}), std::nullopt);  // no frames
  EXPECT_EQ(FileFps({TrackAt({{1.0, 25}, {2.0, 75}})}), std::nullopt);  // no one rate
  EXPECT_EQ(FileFps({TrackAt({{1.0, 5000}})}), std::nullopt);  // over 1000 fps
  EXPECT_EQ(FileFps({}), std::nullopt);
  // Far out, compared without overflow: 1e300 s is no frame of 25 fps.
  EXPECT_EQ(FileFps({TrackAt({{1.0, 25}, {1e300, 0}})}), std::nullopt);
  EXPECT_EQ(FileFps({TrackAt({{1.0, 25}, {2.0, std::numeric_limits<int64_t>::min()}})}),
            std::nullopt);

  // A file numbered at 30 fps keys new poses at 30 fps.
  const std::string dir = testing::TempDir("studio-fps");
  std::string text = ReadFile(kAnvil).value_or("");
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"frame=\"25\"", "frame=\"30\""},
           {"frame=\"40\"", "frame=\"48\""},
           {"frame=\"55\"", "frame=\"66\""},
           {"frame=\"70\"", "frame=\"84\""},
           {"frame=\"80\"", "frame=\"96\""}}) {
    const size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  }
  ASSERT_TRUE(WriteFileAtomic(dir + "/thirty.anvil", text).has_value());
  // A time past the studio's 1e9 s is refused, naming the file and element.
  std::string far = text;
  const size_t at = far.find("time=\"3.2\"");
  ASSERT_NE(at, std::string::npos);
  far.replace(at, std::string("time=\"3.2\"").size(), "time=\"3.2e12\"");
  ASSERT_TRUE(WriteFileAtomic(dir + "/far.anvil", far).has_value());
  StudioModel refused(DefaultHumanoid());
  auto opened = refused.Open(dir + "/far.anvil");
  ASSERT_FALSE(opened.has_value());
  EXPECT_EQ(opened.error().code, ErrorCode::kUnsupported) << opened.error().ToString();
  EXPECT_NE(opened.error().ToString().find("far.anvil"), std::string::npos);
  EXPECT_NE(opened.error().ToString().find("element 1: a time beyond 1e9 s"), std::string::npos)
      << opened.error().ToString();
  StudioModel model(DefaultHumanoid());
  ASSERT_TRUE(model.Open(dir + "/thirty.anvil").has_value());
  EXPECT_EQ(model.fps(), 30.0);
  EXPECT_EQ(model.fps_source(), "the file's keys");
  model.SetTime(1.3);  // frame 39
  ASSERT_TRUE(model.SetKey().has_value());
  EXPECT_EQ(Keys(model).keys()[1].frame, 39);
  EXPECT_EQ(Keys(model).keys()[1].time_s, 1.3);
  model.SetFps(0.5);  // out of range: ignored
  EXPECT_EQ(model.fps(), 30.0);
  model.SetFps(50.0);
  EXPECT_EQ(model.fps(), 50.0);
  EXPECT_EQ(model.fps_source(), "set");
}

// Keys off our frames (a file's own times): replacing one keeps its time
// and frame and drops any other on the frame; deleting takes the nearest.
// New keys snap onto frames inside the element's range.
TEST(StudioModel, KeysOffTheFramesKeepTheirTimesAndNewKeysStayInTheRange) {
  const std::string dir = testing::TempDir("studio-offframe");
  const std::string path = EditableCopy(dir);
  const Skeleton skeleton = DefaultHumanoid();
  {
    auto doc = AnvilAnnotation::Load(path);
    ASSERT_TRUE(doc.has_value());
    auto keys = doc->ReadKeyPoses(skeleton, "gesture", 0);
    ASSERT_TRUE(keys.has_value());
    ASSERT_TRUE(keys->Insert(skeleton, KeyPose{1.012, 25, keys->keys()[1].pose}).has_value());
    ASSERT_TRUE(keys->Insert(skeleton, KeyPose{1.59, 40, keys->keys()[0].pose}).has_value());
    ASSERT_TRUE(keys->Insert(skeleton, KeyPose{2.31, 58, keys->keys()[0].pose}).has_value());
    ASSERT_TRUE(doc->WriteKeyPoses(skeleton, "gesture", 0, *keys).has_value());
    ASSERT_TRUE(doc->Save(path).has_value());
  }
  StudioModel model(DefaultHumanoid());
  ASSERT_TRUE(model.Open(path).has_value());
  ASSERT_EQ(model.fps(), 25.0);
  ASSERT_EQ(Keys(model).size(), 6u);  // 1, 1.012, 1.59, 1.6, 2.2, 2.31
  model.SetTime(1.011);
  ASSERT_EQ(model.KeyAtTime(), std::optional<size_t>(1));  // 1.012, the nearer
  ASSERT_TRUE(model.SetKey().has_value());
  ASSERT_EQ(Keys(model).size(), 5u);  // 1.0 went with it
  EXPECT_EQ(Keys(model).keys()[0].time_s, 1.012);
  EXPECT_EQ(Keys(model).keys()[0].frame, 25);
  EXPECT_EQ(model.time_s(), 1.012);
  model.SetTime(1.599);
  ASSERT_TRUE(model.DeleteKey().has_value());  // 1.6, the nearer of 1.59 and 1.6
  ASSERT_EQ(Keys(model).size(), 4u);
  EXPECT_EQ(Keys(model).keys()[1].time_s, 1.59);
  auto none = model.DeleteKey();
  ASSERT_TRUE(none.has_value());  // then 1.59, the one left on the frame
  none = model.DeleteKey();
  ASSERT_FALSE(none.has_value());
  EXPECT_NE(none.error().message.find("track 'gesture' element 0 has no key pose"),
            std::string::npos)
      << none.error().message;

  // At 7 fps the range's end (2.4 s) is frame 16.8: the key goes to frame
  // 16, inside, not 17 (2.43 s), past the element's end. Frame 16 holds
  // the key at 2.31 s (16.17 frames), which is replaced, keeping its time.
  model.SetFps(7.0);
  model.SetTime(2.4);
  ASSERT_EQ(model.KeyAtTime(), std::optional<size_t>(2));
  auto t = model.SetKey();
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(*t, 2.31);
  EXPECT_EQ(Keys(model).size(), 3u);
  EXPECT_EQ(model.elements()[0].range_end_s, 2.4);
  // Between keys, a new key at 2 s (frame 14) lands on the frame's time.
  model.SetTime(2.0);
  t = model.SetKey();
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(*t, 14.0 / 7.0);
  EXPECT_EQ(Keys(model).size(), 4u);
}

// Undo and redo step through the edits of any element, each saved.
TEST(StudioModel, UndoAndRedoStepThroughTheEditsAndSaveEach) {
  const std::string dir = testing::TempDir("studio-undo");
  const std::string path = EditableCopy(dir);
  StudioModel model(DefaultHumanoid());
  ASSERT_TRUE(model.Open(path).has_value());
  EXPECT_FALSE(model.can_undo());
  EXPECT_EQ(model.Undo().error().code, ErrorCode::kNotFound);
  EXPECT_EQ(model.Redo().error().code, ErrorCode::kNotFound);
  ASSERT_TRUE(model.Select("gesture", 0).has_value());
  const KeyPoseTrack original0 = Keys(model);
  model.SetTime(1.3);
  ASSERT_TRUE(model.SetKey().has_value());  // edit 1: element 0, a key at 1.32 s
  const KeyPoseTrack keyed0 = Keys(model);
  ASSERT_TRUE(model.Select("gesture", 1).has_value());
  const KeyPoseTrack original1 = Keys(model);
  model.SetTime(3.2);
  ASSERT_TRUE(model.DeleteKey().has_value());  // edit 2: element 1 loses its 3.2 s key
  ASSERT_EQ(Keys(model).size(), original1.size() - 1);

  ASSERT_TRUE(model.Undo().has_value());  // edit 2 back
  EXPECT_EQ(Keys(model).size(), original1.size());
  EXPECT_EQ(model.time_s(), 3.2);
  // On disk: element 1 as it was, element 0 still with its new key.
  ExpectFileHolds(path, kAnvil, "gesture", 0, keyed0);
  ASSERT_TRUE(model.Undo().has_value());  // edit 1 back: element 0 is selected again
  EXPECT_EQ(model.elements()[*model.selected()].index, 0);
  EXPECT_EQ(Keys(model).size(), original0.size());
  EXPECT_EQ(ReadFile(path).value_or(""), ReadFile(kAnvil).value_or("x"));
  EXPECT_FALSE(model.can_undo());
  ASSERT_TRUE(model.can_redo());

  ASSERT_TRUE(model.Redo().has_value());  // edit 1 again
  EXPECT_EQ(Keys(model).size(), keyed0.size());
  ExpectFileHolds(path, kAnvil, "gesture", 0, keyed0);
  // A new edit drops what Redo would have done (edit 2).
  model.SetTime(2.0);
  ASSERT_TRUE(model.SetKey().has_value());
  EXPECT_FALSE(model.can_redo());
  EXPECT_EQ(model.Redo().error().code, ErrorCode::kNotFound);
  ASSERT_TRUE(model.Undo().has_value());
  ExpectFileHolds(path, kAnvil, "gesture", 0, keyed0);
}

TEST(StudioModel, AnEditThatCannotBeSavedIsKeptAndSavedWithTheNext) {
  const std::string dir = testing::TempDir("studio-unsaved");
  const std::string path = EditableCopy(dir);
  const std::string original = ReadFile(path).value_or("");
  StudioModel model(DefaultHumanoid());
  ASSERT_TRUE(model.Open(path).has_value());
  ASSERT_TRUE(model.Select("gesture", 1).has_value());
  // -o into a directory that is not there.
  model.SetSavePath(dir + "/missing/out.anvil");
  model.SetTime(3.0);
  auto t = model.SetKey();
  ASSERT_FALSE(t.has_value());
  EXPECT_NE(t.error().ToString().find("missing/out.anvil"), std::string::npos)
      << t.error().ToString();
  EXPECT_TRUE(model.unsaved());
  EXPECT_TRUE(model.KeyAtTime().has_value());  // kept
  EXPECT_EQ(ReadFile(path).value_or(""), original);
  // Saving again to the same place fails the same way, and keeps the edit.
  EXPECT_FALSE(model.SaveAgain().has_value());
  EXPECT_TRUE(model.unsaved());
  // Saved elsewhere, the next edit writes both; the annotation read stays.
  const std::string out = dir + "/out.anvil";
  model.SetSavePath(out);
  model.SetTime(3.2);
  ASSERT_TRUE(model.SetKey().has_value());
  EXPECT_FALSE(model.unsaved());
  EXPECT_EQ(ReadFile(path).value_or(""), original);
  ExpectFileHolds(out, kAnvil, "gesture", 1, Keys(model));
  StudioModel reread(DefaultHumanoid());
  ASSERT_TRUE(reread.Open(out).has_value());
  ASSERT_TRUE(reread.Select("gesture", 1).has_value());
  reread.SetTime(3.0);
  EXPECT_TRUE(reread.KeyAtTime().has_value());
  reread.SetTime(3.2);
  EXPECT_TRUE(reread.KeyAtTime().has_value());
}

// The key poses `posebridge capture` wrote into a new annotation, from the
// virtual puppet unless `extra` names a --replay.
KeyPoseTrack CapturedByCli(const std::string& dir, const std::string& name,
                           const std::string& extra) {
  const std::string out = dir + "/" + name + ".anvil";
  const std::string source =
      extra.find("--replay") == std::string::npos ? "--device sim:virtual-puppet " : "";
  const std::string command = std::string(PB_BINARY_DIR) + "/cli/posebridge capture " + source +
                              extra + " -o " + out + " > " + dir + "/" + name + ".txt 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  auto doc = AnvilAnnotation::Load(out);
  EXPECT_TRUE(doc.has_value());
  if (!doc) return {};
  auto keys = doc->ReadKeyPoses(DefaultHumanoid(), "gesture", 0);
  EXPECT_TRUE(keys.has_value());
  return keys ? *keys : KeyPoseTrack{};
}

// The live puppet sees what `posebridge capture` sees of the same session:
// the pose at each press of the capture button, and the last frame's.
TEST(LivePuppet, TakesThePosesOfTheCapturePressesAsCaptureDoes) {
  const std::string dir = testing::TempDir("studio-live");
  const KeyPoseTrack pressed = CapturedByCli(dir, "pressed", "");
  const KeyPoseTrack last = CapturedByCli(dir, "last", "--at 4");
  ASSERT_EQ(pressed.size(), 4u);
  ASSERT_EQ(last.size(), 1u);

  const Skeleton skeleton = DefaultHumanoid();
  ReplayOptions fast;
  fast.fast = true;
  auto puppet = LivePuppet::Open("sim:virtual-puppet", skeleton, fast);
  ASSERT_TRUE(puppet.has_value()) << puppet.error().ToString();
  EXPECT_FALSE(puppet->pose().has_value());
  std::vector<Pose> captured;
  for (int polls = 0; polls < 1000 && !puppet->ended(); ++polls) {
    ASSERT_TRUE(puppet->Poll().has_value());
    for (PuppetPress& p : puppet->TakePresses()) {
      EXPECT_EQ(p.button, PuppetPress::Button::kCapture);
      captured.push_back(std::move(p.pose));
    }
  }
  ASSERT_TRUE(puppet->ended());
  EXPECT_EQ(puppet->frames(), 201);
  ASSERT_EQ(captured.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    ExpectSamePose(captured[i], pressed.keys()[i].pose, "press " + std::to_string(i));
  }
  ASSERT_TRUE(puppet->pose().has_value());
  ExpectSamePose(*puppet->pose(), last.keys()[0].pose, "the last frame");
  EXPECT_TRUE(puppet->TakePresses().empty());
  ASSERT_TRUE(puppet->Poll().has_value());  // after the end: nothing more

  // The undo button, in order among the captures: the wave session with
  // undo pressed at 2.2 s, between the presses at 1.8 and 2.6 s.
  PuppetScript script = WaveScript();
  script.undo_presses_s = {2.2};
  auto recording = RecordVirtualPuppet(DefaultPuppetSpec(), script);
  ASSERT_TRUE(recording.has_value());
  const std::string hid = dir + "/undo.hid";
  ASSERT_TRUE(WriteFileAtomic(hid, SerializeHidRecording(*recording)).has_value());
  auto replayed = LivePuppet::Open("replay:" + hid, skeleton, fast);
  ASSERT_TRUE(replayed.has_value()) << replayed.error().ToString();
  std::vector<PuppetPress::Button> buttons;
  for (int polls = 0; polls < 1000 && !replayed->ended(); ++polls) {
    ASSERT_TRUE(replayed->Poll().has_value());
    for (const PuppetPress& p : replayed->TakePresses()) buttons.push_back(p.button);
  }
  using B = PuppetPress::Button;
  EXPECT_EQ(buttons, (std::vector<B>{B::kCapture, B::kCapture, B::kUndo, B::kCapture,
                                     B::kCapture}));

  // Unplugged from 2 to 3 s: away, with no pose (so none is keyed), and the
  // device's notes say so; then back, with poses again.
  ReplayOptions unplugged = fast;
  auto plan = ParseFaultPlan("disconnect=2,reconnect=3");
  ASSERT_TRUE(plan.has_value());
  unplugged.faults = *plan;
  auto replug = LivePuppet::Open("replay:" + hid, skeleton, unplugged);
  ASSERT_TRUE(replug.has_value()) << replug.error().ToString();
  bool was_away = false, pose_while_away = false, back = false;
  std::vector<std::string> notes;
  for (int polls = 0; polls < 100000 && !replug->ended(); ++polls) {
    ASSERT_TRUE(replug->Poll().has_value());
    for (std::string& n : replug->TakeNotes()) notes.push_back(std::move(n));
    if (replug->away()) {
      was_away = true;
      pose_while_away = pose_while_away || replug->pose().has_value();
    } else if (was_away && replug->pose().has_value()) {
      back = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_TRUE(replug->ended());
  EXPECT_TRUE(was_away);
  EXPECT_FALSE(pose_while_away);
  EXPECT_TRUE(back);
  ASSERT_EQ(notes.size(), 2u);
  EXPECT_NE(notes[0].find("disconnected at t=2.000 s"), std::string::npos) << notes[0];
  EXPECT_NE(notes[1].find("back after"), std::string::npos) << notes[1];

  // A DIY board through its mapping file (filtered, as mapped boards are
  // by default): its capture press and its last frame, as capture sees them.
  const std::string board = testing::SourcePath("examples/as5600-six-axis.hid");
  const std::string map = testing::SourcePath("examples/as5600-six-axis.map");
  const std::string replay = "--replay " + board + " --mapping " + map;
  const KeyPoseTrack board_pressed = CapturedByCli(dir, "board-pressed", replay);
  const KeyPoseTrack board_last = CapturedByCli(dir, "board-last", replay + " --at 3");
  ASSERT_EQ(board_pressed.size(), 1u);
  ASSERT_EQ(board_last.size(), 1u);
  auto mapping = LoadMappingFile(map);
  ASSERT_TRUE(mapping.has_value());
  OpenOptions mapped;
  mapped.replay = fast;
  mapped.mapping = &*mapping;
  auto diy = LivePuppet::Open("replay:" + board, skeleton, mapped);
  ASSERT_TRUE(diy.has_value()) << diy.error().ToString();
  std::vector<PuppetPress> board_presses;
  for (int polls = 0; polls < 1000 && !diy->ended(); ++polls) {
    ASSERT_TRUE(diy->Poll().has_value());
    for (PuppetPress& p : diy->TakePresses()) board_presses.push_back(std::move(p));
  }
  ASSERT_EQ(board_presses.size(), 1u);
  ExpectSamePose(board_presses[0].pose, board_pressed.keys()[0].pose, "the board's press");
  ASSERT_TRUE(diy->pose().has_value());
  ExpectSamePose(*diy->pose(), board_last.keys()[0].pose, "the board's last frame");

  auto missing = LivePuppet::Open("replay:" + dir + "/none.hid", skeleton, fast);
  ASSERT_FALSE(missing.has_value());
  EXPECT_NE(missing.error().ToString().find("none.hid"), std::string::npos);
}

TEST(StudioScript, ReadsEveryActionAndNamesTheLineOfABadOne) {
  auto s = ParseStudioScript(
      "# a comment\n\nselect gesture 1\ntime 1.5\ninterpolation spline\nplay\nadvance 0.04\n"
      "pause\nview top\norbit 10 -5\nzoom 1.5\npanels off\nscreenshot a.png\nquit\n",
      "s.txt");
  ASSERT_TRUE(s.has_value()) << s.error().ToString();
  ASSERT_EQ(s->size(), 12u);
  EXPECT_EQ((*s)[0].kind, StudioAction::Kind::kSelect);
  EXPECT_EQ((*s)[0].text, "gesture");
  EXPECT_EQ((*s)[0].index, 1);
  EXPECT_EQ((*s)[0].line, 3);
  EXPECT_EQ((*s)[7].kind, StudioAction::Kind::kOrbit);
  EXPECT_EQ((*s)[7].b, -5.0);
  EXPECT_FALSE((*s)[9].on);
  EXPECT_EQ((*s)[10].text, "a.png");
  EXPECT_EQ((*s)[11].kind, StudioAction::Kind::kQuit);
  auto edits =
      ParseStudioScript("key\ndelete-key\nlive off\nwait-puppet\nundo\nredo\n", "e.txt");
  ASSERT_TRUE(edits.has_value()) << edits.error().ToString();
  ASSERT_EQ(edits->size(), 6u);
  EXPECT_EQ((*edits)[4].kind, StudioAction::Kind::kUndo);
  EXPECT_EQ((*edits)[5].kind, StudioAction::Kind::kRedo);
  EXPECT_EQ((*edits)[0].kind, StudioAction::Kind::kKey);
  EXPECT_EQ((*edits)[1].kind, StudioAction::Kind::kDeleteKey);
  EXPECT_EQ((*edits)[2].kind, StudioAction::Kind::kLive);
  EXPECT_FALSE((*edits)[2].on);
  EXPECT_EQ((*edits)[3].kind, StudioAction::Kind::kWaitPuppet);
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"time\n", "s.txt:1: 'time': wants one number"},
      {"\n\ntime soon\n", "s.txt:3: 'time': 'soon' is not a finite number"},
      {"select gesture 1.5\n", "INDEX '1.5' is not an integer"},
      {"select gesture 1e300\n", "INDEX '1e300' is not an integer"},
      {"select gesture 99999999999999999999\n", "is not an integer"},
      {"view back\n", "unknown view 'back'"},
      {"zoom 0\n", "the factor must be > 0"},
      {"jump\n", "s.txt:1: unknown action 'jump'"},
      {"panels maybe\n", "wants on or off"},
      {"play now\n", "takes no argument"},
      {"key 1\n", "'key': takes no argument"},
      {"live maybe\n", "'live': wants on or off"},
      {"wait-puppet 3\n", "takes no argument"},
  };
  for (const auto& [text, message] : bad) {
    auto r = ParseStudioScript(text, "s.txt");
    ASSERT_FALSE(r.has_value()) << text;
    EXPECT_NE(r.error().ToString().find(message), std::string::npos) << r.error().ToString();
  }
}

#ifdef PB_HAVE_STUDIO
std::string StudioPath() { return std::string(PB_BINARY_DIR) + "/gui/posebridge-studio"; }

// Leak checking off in the studio's own process under AddressSanitizer:
// Mesa's GL driver and libX11, unloaded at exit, leave allocations
// LeakSanitizer can neither attribute nor suppress ("<unknown module>").
// The studio's state is leak-checked in this process by the tests above.
std::string ChildEnv() {
  const char* asan = std::getenv("ASAN_OPTIONS");
  return "ASAN_OPTIONS='" + std::string(asan ? asan : "") + ":detect_leaks=0' ";
}

TEST(StudioProgram, WithoutADisplayItSaysSoAndPointsToRender) {
  const std::string dir = testing::TempDir("studio-nodisplay");
  const std::string command = "env -u DISPLAY -u WAYLAND_DISPLAY " + ChildEnv() + StudioPath() +
                              " " + kAnvil + " 2>" + dir + "/err.txt";
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status)) << command;
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string err = ReadFile(dir + "/err.txt").value_or("");
  EXPECT_NE(err.find("no display"), std::string::npos) << err;
  EXPECT_NE(err.find("posebridge render"), std::string::npos) << err;
  // A bad script is reported before any window opens.
  ASSERT_TRUE(WriteFileAtomic(dir + "/bad.txt", "select gesture 0\nfly\n").has_value());
  const int bad = std::system((ChildEnv() + StudioPath() + " " + kAnvil + " --script " + dir +
                               "/bad.txt 2>" + dir + "/err2.txt")
                                  .c_str());
  EXPECT_EQ(WEXITSTATUS(bad), 1);
  EXPECT_NE(ReadFile(dir + "/err2.txt").value_or("").find("bad.txt:2: unknown action 'fly'"),
            std::string::npos);
}

// Editing and puppet options: usage errors exit 2, a device that does not
// open exits 1 naming it, before any window (so without a display too).
TEST(StudioProgram, RejectsBadEditingAndPuppetOptions) {
  const std::string dir = testing::TempDir("studio-options");
  const std::string in = EditableCopy(dir);
  ASSERT_TRUE(WriteFileAtomic(dir + "/other.anvil", "<annotation/>\n").has_value());
  ASSERT_TRUE(WriteFileAtomic(dir + "/bad.map", "bogus\n").has_value());
  std::filesystem::create_symlink(in, dir + "/link.anvil");
  struct Case {
    std::string args;
    int code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"-o " + dir + "/out.anvil", 2, "-o goes with an annotation to edit"},
      {in + " --fast", 2, "--fast goes with --device"},
      {in + " --fps 0.5", 2, "--fps wants a frame rate from 1 to 1000"},
      {in + " -o " + dir + "/no/such/dir/out.anvil", 1, "there is no directory"},
      {in + " -o " + dir, 1, "is a directory"},
      {in + " -o " + dir + "/other.anvil", 1, "exists and holds another annotation"},
      {in + " -o " + in, 1, "is the annotation itself"},
      {in + " -o " + dir + "/./gestures.anvil", 1, "is the annotation itself"},
      {in + " -o " + dir + "/link.anvil", 1, "is a symbolic link"},
      {dir + "/missing.anvil -o " + dir + "/other.anvil", 1, "missing.anvil"},
      {in + " --fps 25x", 2, "not '25x'"},
      {in + " --device", 2, "--device needs a URI"},
      {in + " --device replay:" + dir + "/none.hid", 1, "none.hid"},
      {in + " --device bogus:thing", 1, "bogus:thing"},
      {in + " --mapping x.map", 2, "--mapping goes with --device"},
      {in + " --no-calibration", 2, "--no-calibration goes with --device"},
      {in + " --device sim:virtual-puppet --calibration a.cal --no-calibration", 2,
       "--no-calibration excludes --calibration"},
      {in + " --device sim:virtual-puppet --mapping " + dir + "/bad.map", 1,
       "bad.map:1:1: expected 'key = value'"},
      {in + " --device sim:virtual-puppet --mapping " +
           testing::SourcePath("examples/as5600-six-axis.map"),
       1, "a mapping file is for other devices"},
      {in + " --device replay:" + testing::SourcePath("examples/as5600-six-axis.hid") +
           " --mapping " + testing::SourcePath("examples/as5600-six-axis.map") +
           " --calibration " + dir + "/none.cal",
       1, "none.cal"},
  };
  for (const Case& c : cases) {
    const std::string command = "env -u DISPLAY -u WAYLAND_DISPLAY " + ChildEnv() +
                                StudioPath() + " " + c.args + " 2>" + dir + "/err.txt";
    const int status = std::system(command.c_str());
    ASSERT_TRUE(WIFEXITED(status)) << command;
    EXPECT_EQ(WEXITSTATUS(status), c.code) << c.args;
    const std::string err = ReadFile(dir + "/err.txt").value_or("");
    EXPECT_NE(err.find(c.message), std::string::npos) << c.args << "\n" << err;
  }
  EXPECT_EQ(ReadFile(in).value_or(""), ReadFile(kAnvil).value_or("x"));
  EXPECT_EQ(ReadFile(dir + "/other.anvil").value_or(""), "<annotation/>\n");
  EXPECT_FALSE(std::filesystem::exists(dir + "/out.anvil"));
}

// Runs the studio with `args` in a virtual X server and returns the
// studio's own exit status, which a shell inside xvfb-run writes to a file:
// xvfb-run's status is not the program's when its own clean-up fails (it
// exits 5 when it cannot remove its temporary directory, which CI has
// seen). Without that file, the status is xvfb-run's plus 1000. The studio's
// stderr goes to dir/err.txt.
int RunStudioUnderXvfb(const std::string& xvfb_run, const std::string& args,
                       const std::string& dir) {
  const std::string status_file = dir + "/studio-status.txt";
  std::filesystem::remove(status_file);
  const std::string command = ChildEnv() + xvfb_run + " -a -e " + dir +
                              "/xvfb.txt -s '-screen 0 1024x768x24' sh -c \"" + StudioPath() +
                              " " + args + " 2>" + dir + "/err.txt; echo \\$? > " + status_file +
                              "\"";
  const int run = std::system(command.c_str());
  const std::string text = ReadFile(status_file).value_or("");
  if (text.empty()) return 1000 + (WIFEXITED(run) ? WEXITSTATUS(run) : 999);
  return std::atoi(text.c_str());
}

// The real program in a virtual X server: scripted, it saves its window;
// without the panels, the front view is `posebridge render`'s image of the
// same pose (the same renderer through a GLX context instead of OSMesa).
TEST(StudioUnderXvfb, AScriptedScreenshotShowsWhatRenderDraws) {
  const std::string xvfb_run = testing::FindOnPath("xvfb-run");
  if (xvfb_run.empty()) GTEST_SKIP() << "xvfb-run is not installed (apt install xvfb xauth)";
  const std::string dir = testing::TempDir("studio-xvfb");
  const std::string script = dir + "/script.txt";
  ASSERT_TRUE(WriteFileAtomic(script, "select gesture 0\ntime 1.44\nview front\nscreenshot " + dir +
                                          "/panels.png\npanels off\nscreenshot " + dir +
                                          "/figure.png\nquit\n")
                  .has_value());
  const int status =
      RunStudioUnderXvfb(xvfb_run, kAnvil + " --size 640x480 --script " + script, dir);
  ASSERT_EQ(status, 0) << ReadFile(dir + "/err.txt").value_or("")
                       << ReadFile(dir + "/xvfb.txt").value_or("");
  auto figure = LoadPng(dir + "/figure.png");
  ASSERT_TRUE(figure.has_value()) << figure.error().ToString();
  ASSERT_EQ(figure->width, 640);
  ASSERT_EQ(figure->height, 480);

  StudioModel model(DefaultHumanoid());
  ASSERT_TRUE(model.Open(kAnvil).has_value());
  ASSERT_TRUE(model.Select("gesture", 0).has_value());
  model.SetTime(1.44);
  RenderOptions options;
  options.width = 640;
  options.height = 480;
  auto want = RenderPose(model.skeleton(), model.pose(), options);
  ASSERT_TRUE(want.has_value()) << want.error().ToString();
  auto d = CompareImages(*figure, want->image, 8);
  ASSERT_TRUE(d.has_value());
  EXPECT_LE(d->share_over_tolerance, 0.01) << "max difference " << d->max_channel_difference;
  // The same frame with the panel: it differs from the bare figure only
  // where the panel is, at the top left (from the first scripted frame on).
  auto panels = LoadPng(dir + "/panels.png");
  ASSERT_TRUE(panels.has_value());
  int changed = 0, outside = 0;
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 640; ++x) {
      if (panels->At(x, y) == figure->At(x, y)) continue;
      ++changed;
      if (x > 400 || y > 250) ++outside;
    }
  }
  EXPECT_GT(changed, 20000);  // a 360-pixel-wide panel
  EXPECT_EQ(outside, 0);
}

// A save that cannot be written (no file can be made in /proc, even as
// root): the script stops at that line, the studio tries once more at the
// end, says the edits are not saved, exits 1, and the annotation stays.
TEST(StudioUnderXvfb, AnEditThatCannotBeSavedFailsTheRunAndSaysSo) {
  const std::string xvfb_run = testing::FindOnPath("xvfb-run");
  if (xvfb_run.empty()) GTEST_SKIP() << "xvfb-run is not installed (apt install xvfb xauth)";
  const std::string dir = testing::TempDir("studio-xvfb-unsaved");
  const std::string in = EditableCopy(dir);
  const std::string out = "/proc/posebridge-studio-test-" + std::to_string(::getpid()) + ".anvil";
  const std::string script = dir + "/script.txt";
  ASSERT_TRUE(WriteFileAtomic(script, "select gesture 0\ntime 1.3\nkey\nquit\n").has_value());
  const int status = RunStudioUnderXvfb(
      xvfb_run, in + " -o " + out + " --size 640x480 --script " + script, dir);
  EXPECT_EQ(status, 1) << ReadFile(dir + "/xvfb.txt").value_or("");
  const std::string err = ReadFile(dir + "/err.txt").value_or("");
  EXPECT_NE(err.find("script.txt:3: "), std::string::npos) << err;
  EXPECT_NE(err.find("quit with edits NOT saved to " + out), std::string::npos) << err;
  EXPECT_EQ(ReadFile(in).value_or(""), ReadFile(kAnvil).value_or("x"));
}

// The annotator's loop in the real program: a puppet session (the virtual
// puppet, unpaced) plays into the studio while element 1 is at 3 s; each
// press of its capture button keys the pressed pose there (the last press
// wins the frame). Then 'key' at 3.5 s keys the puppet's last pose on the
// nearest frame (88, 3.52 s). The edits go to -o; the annotation read
// stays as it was.
TEST(StudioUnderXvfb, APuppetKeysPosesIntoTheAnnotation) {
  const std::string xvfb_run = testing::FindOnPath("xvfb-run");
  if (xvfb_run.empty()) GTEST_SKIP() << "xvfb-run is not installed (apt install xvfb xauth)";
  const std::string dir = testing::TempDir("studio-xvfb-puppet");
  const std::string in = EditableCopy(dir);
  const std::string out = dir + "/out.anvil";
  const KeyPoseTrack pressed = CapturedByCli(dir, "pressed", "");
  const KeyPoseTrack last = CapturedByCli(dir, "last", "--at 4");
  ASSERT_EQ(pressed.size(), 4u);
  ASSERT_EQ(last.size(), 1u);
  const std::string script = dir + "/script.txt";
  ASSERT_TRUE(WriteFileAtomic(script,
                              "select gesture 1\ntime 3.0\nwait-puppet\ntime 3.5\nkey\nquit\n")
                  .has_value());
  const int status = RunStudioUnderXvfb(
      xvfb_run,
      in + " -o " + out + " --device sim:virtual-puppet --fast --size 640x480 --script " + script,
      dir);
  ASSERT_EQ(status, 0) << ReadFile(dir + "/err.txt").value_or("")
                       << ReadFile(dir + "/xvfb.txt").value_or("");
  EXPECT_EQ(ReadFile(in).value_or(""), ReadFile(kAnvil).value_or("x"));

  const Skeleton skeleton = DefaultHumanoid();
  auto example = AnvilAnnotation::Load(kAnvil);
  ASSERT_TRUE(example.has_value());
  auto original = example->ReadKeyPoses(skeleton, "gesture", 1);
  ASSERT_TRUE(original.has_value());
  KeyPoseTrack want = *original;
  ASSERT_TRUE(want.Insert(skeleton, KeyPose{3.0, 75, pressed.keys()[3].pose}).has_value());
  ASSERT_TRUE(want.Insert(skeleton, KeyPose{88.0 / 25.0, 88, last.keys()[0].pose}).has_value());
  auto doc = AnvilAnnotation::Load(out);
  ASSERT_TRUE(doc.has_value()) << ReadFile(dir + "/err.txt").value_or("");
  auto got = doc->ReadKeyPoses(skeleton, "gesture", 1);
  ASSERT_TRUE(got.has_value());
  ASSERT_EQ(got->size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(got->keys()[i].time_s, want.keys()[i].time_s) << i;
    EXPECT_EQ(got->keys()[i].frame, want.keys()[i].frame) << i;
    ExpectSamePose(got->keys()[i].pose, want.keys()[i].pose, "key " + std::to_string(i));
  }
  // Element 0 and everything else: as they were.
  ExpectFileHolds(out, kAnvil, "gesture", 1, *got);
}
#endif

}  // namespace
}  // namespace pb::gui

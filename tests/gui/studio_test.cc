// The pose studio: its model (no window) and the real program under Xvfb,
// driven by a script, whose screenshot shows what `posebridge render` draws.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>

#include "core/io/file.h"
#include "core/skeleton/default_humanoid.h"
#include "gui/image.h"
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
  ASSERT_EQ(model.selected(), std::optional<size_t>(0));
  const PoseElement e = model.elements()[0];
  EXPECT_EQ(model.time_s(), e.first_key_s);

  // The pose is the track's sample at the time, clamped to the keys.
  const double mid = 0.5 * (e.first_key_s + e.last_key_s);
  model.SetTime(mid);
  auto want = doc->ReadKeyPoses(skeleton, e.track, e.index)->Sample(skeleton, mid);
  ASSERT_TRUE(want.has_value());
  for (size_t j = 0; j < want->local_rotations.size(); ++j) {
    EXPECT_EQ(model.pose().local_rotations[j].coeffs(), want->local_rotations[j].coeffs()) << j;
  }
  model.SetTime(e.last_key_s + 10.0);
  EXPECT_EQ(model.time_s(), e.last_key_s);

  // Playing wraps from the last key to the first; paused, time stands.
  model.SetTime(e.last_key_s - 0.1);
  model.Advance(0.3);
  EXPECT_EQ(model.time_s(), e.last_key_s - 0.1);
  model.SetPlaying(true);
  model.Advance(0.3);
  EXPECT_NEAR(model.time_s(), e.first_key_s + 0.2, 1e-9);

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
  const std::string studio = StudioPath();
  const std::string command = ChildEnv() + xvfb_run + " -a -s '-screen 0 1024x768x24' " + studio +
                              " " + kAnvil + " --size 640x480 --script " + script + " 2>" + dir +
                              "/err.txt";
  const int status = std::system(command.c_str());
  ASSERT_EQ(status, 0) << command << "\n" << ReadFile(dir + "/err.txt").value_or("");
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
#endif

}  // namespace
}  // namespace pb::gui

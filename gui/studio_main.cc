// posebridge-studio: the pose studio. A window (GLFW) with the figure view
// and Dear ImGui panels: pick an annotation element that holds key poses,
// scrub or play its interpolated gesture, set and delete key poses (from
// a live puppet too), turn the view with the mouse.
//
//   posebridge-studio [A.anvil] [-o OUT.anvil] [--device URI [--fast]]
//                     [--fps F] [--skeleton S] [--size WxH] [--script FILE]
//
// --script runs one action a line, one per frame, instead of waiting for
// the mouse (gui/studio_model.h lists them): how the tests drive the studio
// under Xvfb and take screenshots.
// The GL declarations come from gui/imgui_gl.h (with prototypes, for the
// types of its table), so GLFW includes none of its own.
#include "gui/imgui_gl.h"
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include <charconv>
#include <filesystem>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "cli/common.h"
#include "core/formats/collada_geometry.h"
#include "core/io/file.h"
#include "gui/figure_meshes.h"
#include "gui/glfw_window.h"
#include "gui/image.h"
#include "gui/live_puppet.h"
#include "protocols/mapping/mapping_file.h"
#include "gui/skeleton_renderer.h"
#include "gui/studio_model.h"

namespace pb::gui {
namespace {

constexpr const char* kUsage =
    R"(usage: posebridge-studio [A.anvil] [-o OUT.anvil] [--fps F] [--skeleton S]
                         [--device URI [--fast] [--mapping FILE]
                          [--calibration FILE | --no-calibration]]
                         [--size WxH] [--script FILE]

The pose studio: the key poses of an ANVIL annotation, played back on the
skeleton (default: the default humanoid). Pick an element, scrub its time,
play it; drag with the mouse to turn the view, use the wheel to zoom, and
the view buttons for the front, side and top views of 'posebridge render'.

Editing: 'Set key' makes the pose shown the element's key pose at the
video frame nearest to the time (replacing a key on that frame); 'Delete
key' takes that frame's key away; Undo (Ctrl+Z, or the puppet's undo
button) and Redo (Ctrl+Y) step through the edits. Every edit is saved at once, atomically,
to A.anvil, or to -o OUT.anvil (then A.anvil stays as it was). New keys
are numbered at the frame rate the file's keys show (else 25), or --fps F.

--device   a puppet, live: hid:VID:PID[:SERIAL], hidraw:/dev/hidrawN,
           replay:FILE.hid or sim:virtual-puppet, as 'posebridge capture'
           takes them. The figure follows the puppet while 'live' is on,
           'Set key' keys the puppet's pose, and the puppet's capture
           button does the same. --fast plays a recording without pacing.
--mapping  a DIY encoder board's mapping file (docs/devices/mapping-file.md)
--calibration FILE, --no-calibration
           as for 'posebridge capture' (default: the store's file for a
           live puppet, none for recordings)
--size     the window, default 1280x800
--script   actions to run, one a line, one per frame (select TRACK INDEX,
           time S, interpolation I, play, pause, advance S, view V,
           orbit DX DY, zoom F, key, delete-key, undo, redo, live on|off,
           wait-puppet, panels on|off, screenshot FILE.png, quit); a
           script reads the puppet only during wait-puppet, which runs
           frames until its recording has ended
)";

struct Options {
  std::string anvil;
  std::string output;
  std::string device;
  std::string mapping;
  std::string calibration;
  bool no_calibration = false;
  bool fast = false;
  std::optional<double> fps;
  std::string skeleton = "default";
  std::string script;
  int width = 1280;
  int height = 800;
};

// How long a script's wait-puppet waits for a recording to end.
constexpr double kWaitPuppetLimitS = 120.0;

int UsageError(const std::string& message) {
  std::cerr << "posebridge-studio: " << message << " (see: posebridge-studio --help)\n";
  return 2;
}

const char* kInterpolations[] = {"slerp", "nlerp", "spline"};

// What the panel says about the last edit or the puppet.
struct Status {
  std::string message;
  bool error = false;
};

void Edited(const Result<void>& r, const std::string& done, Status* status) {
  *status = r ? Status{done, false} : Status{r.error().ToString(), true};
}

void Panels(StudioModel& model, const LivePuppet* puppet, Status* status, int width,
            int height) {
  ImGui::SetNextWindowPos(ImVec2(10, 10), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(360, 0), ImGuiCond_FirstUseEver);
  ImGui::Begin("posebridge studio");
  if (model.path().empty()) {
    ImGui::TextWrapped("No annotation: the rest pose. Open one with posebridge-studio A.anvil.");
  } else {
    ImGui::TextWrapped("%s", model.path().c_str());
  }
  const auto& elements = model.elements();
  if (!model.path().empty() && elements.empty()) ImGui::Text("No element holds key poses.");
  if (!elements.empty()) {
    const auto label = [](const PoseElement& e) {
      char buf[256];
      std::snprintf(buf, sizeof buf, "%s #%lld  (%zu keys, %.2f-%.2f s)", e.track.c_str(),
                    static_cast<long long>(e.index), e.keys, e.first_key_s, e.last_key_s);
      return std::string(buf);
    };
    const size_t current = model.selected().value_or(0);
    if (ImGui::BeginCombo("element", label(elements[current]).c_str())) {
      for (size_t i = 0; i < elements.size(); ++i) {
        if (ImGui::Selectable(label(elements[i]).c_str(), i == current)) (void)model.Select(i);
      }
      ImGui::EndCombo();
    }
    const PoseElement& e = elements[current];
    double t = model.time_s();
    if (ImGui::SliderScalar("time (s)", ImGuiDataType_Double, &t, &e.range_start_s,
                            &e.range_end_s, "%.3f")) {
      model.SetTime(t);
    }
    if (ImGui::Button(model.playing() ? "Pause" : "Play")) model.SetPlaying(!model.playing());
    ImGui::SameLine();
    int interpolation = static_cast<int>(model.interpolation());
    ImGui::SetNextItemWidth(120);
    if (ImGui::Combo("interpolation", &interpolation, kInterpolations, 3)) {
      model.SetInterpolation(static_cast<Interpolation>(interpolation));
    }
    const std::optional<size_t> key = model.KeyAtTime();
    if (ImGui::Button("Set key")) {
      auto key_time = model.SetKey();
      char buf[96];
      std::snprintf(buf, sizeof buf, "key at %.3f s, saved", key_time ? *key_time : 0.0);
      Edited(key_time ? Result<void>() : Result<void>(Fail(key_time.error())), buf, status);
    }
    ImGui::SameLine();
    ImGui::BeginDisabled(!key);
    if (ImGui::Button("Delete key")) Edited(model.DeleteKey(), "key deleted, saved", status);
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::TextDisabled(key ? "a key on this frame" : "no key on this frame");
    ImGui::BeginDisabled(!model.can_undo());
    if (ImGui::Button("Undo")) Edited(model.Undo(), "undone, saved", status);
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::BeginDisabled(!model.can_redo());
    if (ImGui::Button("Redo")) Edited(model.Redo(), "redone, saved", status);
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::TextDisabled("Ctrl+Z, Ctrl+Y");
    ImGui::TextDisabled("frame %lld at %.6g fps (%s)",
                        static_cast<long long>(std::llround(model.time_s() * model.fps())),
                        model.fps(), model.fps_source().c_str());
  }
  if (puppet != nullptr) {
    ImGui::Separator();
    bool live = model.live();
    if (ImGui::Checkbox("live", &live)) model.SetLive(live);
    ImGui::SameLine();
    ImGui::TextWrapped("%s: %lld frames%s", puppet->uri().c_str(),
                       static_cast<long long>(puppet->frames()),
                       puppet->ended()  ? " (ended)"
                       : puppet->away() ? " (unplugged: waiting for it)"
                                        : "");
  }
  if (!model.save_path().empty()) {
    ImGui::TextDisabled("edits go to %s%s", model.save_path().c_str(),
                        model.unsaved() ? " (NOT saved yet)" : "");
    if (model.unsaved()) {
      ImGui::SameLine();
      if (ImGui::Button("Save again")) Edited(model.SaveAgain(), "saved", status);
    }
  }
  if (!status->message.empty()) {
    if (status->error) {
      ImGui::TextColored(ImVec4(0.8f, 0.1f, 0.1f, 1.0f), "%s", status->message.c_str());
    } else {
      ImGui::TextWrapped("%s", status->message.c_str());
    }
  }
  ImGui::Separator();
  if (ImGui::Button("Front")) model.SetView(View::kFront, width, height);
  ImGui::SameLine();
  if (ImGui::Button("Side")) model.SetView(View::kSide, width, height);
  ImGui::SameLine();
  if (ImGui::Button("Top")) model.SetView(View::kTop, width, height);
  ImGui::TextDisabled("drag: turn the view   wheel: zoom");
  ImGui::End();
}

// -o OUT, checked after the annotation opened and before any work: its
// directory is there; it is not a directory, a symbolic link (the atomic
// save would replace the link) or the annotation itself (-o promises to
// leave that as it is); and it does not hold another annotation that the
// first save would replace (to go on with yesterday's OUT, open OUT).
Result<void> CheckOutput(const std::string& out, const std::string& anvil) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path parent = fs::path(out).parent_path();
  if (!parent.empty() && !fs::is_directory(parent, ec)) {
    return Fail(ErrorCode::kNotFound, "there is no directory " + parent.string());
  }
  if (fs::is_symlink(fs::symlink_status(out, ec))) {
    return Fail(ErrorCode::kInvalidArgument,
                "is a symbolic link; name the file it points to, or another file");
  }
  if (fs::is_directory(out, ec)) {
    return Fail(ErrorCode::kInvalidArgument, "is a directory, not a file to write");
  }
  if (!fs::exists(out, ec)) return {};
  if (fs::equivalent(out, anvil, ec)) {
    return Fail(ErrorCode::kInvalidArgument,
                "is the annotation itself; leave -o out to edit it in place");
  }
  auto there = ReadFile(out);
  auto original = ReadFile(anvil);
  if (!there) return Fail(ErrorCode::kIo, "cannot be read: " + there.error().message);
  if (!original || *there != *original) {
    return Fail(ErrorCode::kInvalidArgument,
                "exists and holds another annotation; open it to go on editing it, or "
                "remove it");
  }
  return {};
}

int Run(const Options& options) {
  auto skeleton = cli::LoadSkeleton(options.skeleton);
  if (!skeleton) {
    std::cerr << "posebridge-studio: " << skeleton.error().ToString() << '\n';
    return 1;
  }
  StudioModel model(std::move(*skeleton));
  // A COLLADA skeleton's meshes, as `posebridge render` draws them.
  if (options.skeleton != "default" && !cli::EndsWithNoCase(options.skeleton, ".zae")) {
    ColladaSkeleton collada;
    auto geometry = LoadColladaGeometry(options.skeleton, {}, {}, &collada);
    if (!geometry) {
      std::cerr << "posebridge-studio: " << geometry.error().ToString()
                << "; showing the skeleton without meshes\n";
    } else if (!geometry->meshes.empty()) {
      model.SetMeshes(BindFigureMeshes(std::move(*geometry), collada, model.skeleton()));
    }
  }
  if (!options.anvil.empty()) {
    if (auto opened = model.Open(options.anvil); !opened) {
      std::cerr << "posebridge-studio: " << opened.error().ToString() << '\n';
      return 1;
    }
  }
  if (!options.output.empty()) {
    if (auto ok = CheckOutput(options.output, options.anvil); !ok) {
      std::cerr << "posebridge-studio: -o " << options.output << ": " << ok.error().message
                << '\n';
      return 1;
    }
    model.SetSavePath(options.output);
  }
  if (options.fps) model.SetFps(*options.fps);
  std::optional<LivePuppet> puppet;
  if (!options.device.empty()) {
    OpenOptions open;
    open.replay.fast = options.fast;
    // A DIY board's mapping file, its joints checked against the skeleton
    // (as `posebridge capture --mapping` checks them).
    std::optional<DeviceMapping> mapping;
    if (!options.mapping.empty()) {
      auto loaded = LoadMappingFile(options.mapping);
      if (loaded) {
        if (auto ok = CheckMappingJoints(*loaded, model.skeleton()); !ok) loaded = Fail(ok.error());
      }
      if (!loaded) {
        std::cerr << "posebridge-studio: " << loaded.error().ToString() << '\n';
        return 1;
      }
      mapping = std::move(*loaded);
      open.mapping = &*mapping;
    }
    if (!options.calibration.empty()) {
      open.calibration.mode = CalibrationChoice::Mode::kFile;
      open.calibration.file = options.calibration;
    }
    if (options.no_calibration) open.calibration.mode = CalibrationChoice::Mode::kOff;
    auto opened = LivePuppet::Open(options.device, model.skeleton(), std::move(open));
    if (!opened) {
      std::cerr << "posebridge-studio: " << options.device << ": " << opened.error().ToString()
                << '\n';
      return 1;
    }
    puppet = std::move(*opened);
    model.SetLive(true);
  }
  std::vector<StudioAction> script;
  const bool scripted = !options.script.empty();
  if (scripted) {
    auto text = ReadFile(options.script);
    if (!text) {
      std::cerr << "posebridge-studio: " << text.error().ToString() << '\n';
      return 1;
    }
    auto parsed = ParseStudioScript(*text, options.script);
    if (!parsed) {
      std::cerr << "posebridge-studio: " << parsed.error().ToString() << '\n';
      return 1;
    }
    script = std::move(*parsed);
  }

  auto window = GlfwWindow::Create("posebridge studio", options.width, options.height);
  if (!window) {
    std::cerr << "posebridge-studio: " << window.error().ToString() << '\n';
    return 1;
  }
  auto renderer = SkeletonRenderer::Create(**window);
  if (!renderer) {
    std::cerr << "posebridge-studio: " << renderer.error().ToString() << '\n';
    return 1;
  }
  if (const char* missing = LoadImguiGl(glfwGetProcAddress)) {
    std::cerr << "posebridge-studio: the window's OpenGL context lacks " << missing << '\n';
    return 1;
  }
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // no imgui.ini next to the user's files
  ImGui::StyleColorsLight();
  ImGui_ImplGlfw_InitForOpenGL((*window)->window(), true);
  ImGui_ImplOpenGL3_Init("#version 330 core");

  model.SetView(View::kFront, (*window)->width(), (*window)->height());
  const RenderStyle style;
  bool panels = true;
  size_t next = 0;
  bool warmed_up = false;
  int status = 0;
  Status edit_status;
  // When the script's wait-puppet began (steady clock seconds), or < 0.
  double waiting_since_s = -1.0;
  const auto now_s = [] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  };
  // Closing with an edit a save did not write: one more save; when that
  // fails too, the window stays open once, saying so.
  bool warned_unsaved = false;
  const auto may_close = [&]() {
    if (!model.unsaved()) return true;
    auto saved = model.SaveAgain();
    if (saved || warned_unsaved) return true;
    warned_unsaved = true;
    edit_status = Status{"NOT saved: " + saved.error().ToString() +
                             ". Save again, or close again to quit without it.",
                         true};
    glfwSetWindowShouldClose((*window)->window(), GLFW_FALSE);
    return false;
  };
  while (!(*window)->ShouldClose() || !may_close()) {
    glfwPollEvents();
    if (!model.unsaved()) warned_unsaved = false;  // the next failure warns again
    const int w = (*window)->width(), h = (*window)->height();
    model.Resize(w, h);
    // A script reads the puppet only while it waits for it (wait-puppet),
    // so that a recording plays at a known point of the script.
    const bool read_puppet =
        !scripted || (warmed_up && next < script.size() &&
                      script[next].kind == StudioAction::Kind::kWaitPuppet);
    if (puppet && read_puppet) {
      const Result<void> polled = puppet->Poll();
      for (const std::string& note : puppet->TakeNotes()) {
        std::cerr << "posebridge-studio: " << puppet->uri() << ": " << note << '\n';
        edit_status = Status{puppet->uri() + ": " + note, puppet->away()};
      }
      model.SetLivePose(puppet->pose());
      // The puppet's capture button keys the pose of its frame, as in
      // `posebridge capture`, at the studio's time; its undo button takes
      // the last edit back. Presses before a failure count too.
      bool key_failed = false;
      for (const PuppetPress& press : puppet->TakePresses()) {
        Result<void> done;
        char buf[96];
        if (press.button == PuppetPress::Button::kCapture) {
          auto t = model.SetKey(press.pose);
          std::snprintf(buf, sizeof buf, "puppet key at %.3f s, saved", t ? *t : 0.0);
          if (!t) done = Fail(t.error());
        } else {
          done = model.Undo();
          std::snprintf(buf, sizeof buf, "puppet undo, saved");
        }
        Edited(done, buf, &edit_status);
        if (!done) {
          std::cerr << "posebridge-studio: " << done.error().ToString() << '\n';
          key_failed = true;
        }
      }
      if (!polled) {
        const std::string m = puppet->uri() + ": " + polled.error().ToString();
        std::cerr << "posebridge-studio: " << m << '\n';
        if (scripted) {
          status = 1;
          break;
        }
        edit_status = Status{m + " (the studio goes on without it)", true};
        puppet.reset();
        model.SetLive(false);
        model.SetLivePose(std::nullopt);
      }
      if (key_failed && scripted) {
        status = 1;
        break;
      }
    }
    std::optional<std::string> screenshot;
    // The script starts on the second frame: ImGui lays a window out on its
    // first frame and shows it from the next, so the first action already
    // sees the panel.
    if (scripted && warmed_up) {
      if (next == script.size()) break;
      const StudioAction& a = script[next];
      if (a.kind == StudioAction::Kind::kWaitPuppet) {
        // Frames go on (the puppet is polled above) until the recording ends.
        if (waiting_since_s < 0.0) waiting_since_s = now_s();
        const char* problem = nullptr;
        if (!puppet) problem = "wait-puppet: the studio has no puppet (--device URI)";
        if (puppet && !puppet->ended() && now_s() - waiting_since_s > kWaitPuppetLimitS) {
          problem = "wait-puppet: the puppet's stream has not ended after 120 s";
        }
        if (problem != nullptr) {
          std::cerr << "posebridge-studio: " << options.script << ":" << a.line << ": " << problem
                    << '\n';
          status = 1;
          break;
        }
        if (puppet->ended()) {
          ++next;
          waiting_since_s = -1.0;
        }
      }
      if (a.kind != StudioAction::Kind::kWaitPuppet) ++next;
      if (a.kind == StudioAction::Kind::kQuit) break;
      if (a.kind == StudioAction::Kind::kPanels) panels = a.on;
      if (a.kind == StudioAction::Kind::kScreenshot) screenshot = a.text;
      if (auto applied = ApplyStudioAction(a, w, h, &model); !applied) {
        std::cerr << "posebridge-studio: " << options.script << ":" << a.line << ": "
                  << applied.error().ToString() << '\n';
        status = 1;
        break;
      }
    } else if (!scripted) {
      model.Advance(static_cast<double>(io.DeltaTime));
    }
    warmed_up = true;

    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    // Ctrl+Z and Ctrl+Y (or Ctrl+Shift+Z): undo and redo.
    if (!io.WantCaptureKeyboard && io.KeyCtrl) {
      const bool z = ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Z), false);
      const bool y = ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Y), false);
      if (z && !io.KeyShift && model.can_undo()) {
        Edited(model.Undo(), "undone, saved", &edit_status);
      }
      if ((y || (z && io.KeyShift)) && model.can_redo()) {
        Edited(model.Redo(), "redone, saved", &edit_status);
      }
    }
    if (!io.WantCaptureMouse) {
      if (ImGui::IsMouseDragging(ImGuiMouseButton_Left) ||
          ImGui::IsMouseDragging(ImGuiMouseButton_Right)) {
        model.Orbit(static_cast<double>(io.MouseDelta.x), static_cast<double>(io.MouseDelta.y));
      }
      if (io.MouseWheel != 0.0f) model.Zoom(std::pow(1.1, static_cast<double>(io.MouseWheel)));
    }
    if (panels) Panels(model, puppet ? &*puppet : nullptr, &edit_status, w, h);
    ImGui::Render();

    // The pose's mesh only: the camera is framed already (the rest pose's
    // mesh is for framing, in StudioModel::SetView).
    auto mesh = BuildPosedMesh(model.skeleton(), model.pose(), style, model.meshes());
    if (!mesh) {
      std::cerr << "posebridge-studio: " << mesh.error().ToString() << '\n';
      status = 1;
      break;
    }
    if (auto drawn = renderer->Draw(*mesh, model.camera(), style, w, h); !drawn) {
      std::cerr << "posebridge-studio: " << drawn.error().ToString() << '\n';
      status = 1;
      break;
    }
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    if (screenshot) {
      auto image = renderer->ReadPixels(w, h);
      auto saved = image ? SavePng(*screenshot, *image) : Result<void>(Fail(image.error()));
      if (!saved) {
        std::cerr << "posebridge-studio: " << saved.error().ToString() << '\n';
        status = 1;
        break;
      }
    }
    (*window)->SwapBuffers();
  }
  // The last chance for an edit a save did not write.
  if (model.unsaved()) {
    if (auto again = model.SaveAgain(); !again) {
      std::cerr << "posebridge-studio: quit with edits NOT saved to " << model.save_path()
                << ": " << again.error().ToString() << '\n';
      status = 1;
    }
  }
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  return status;
}

}  // namespace
}  // namespace pb::gui

int main(int argc, char** argv) {
  pb::gui::Options options;
  const std::vector<std::string> args(argv + 1, argv + argc);
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    const auto value = [&](std::string* out) {
      if (i + 1 >= args.size()) return false;
      *out = args[++i];
      return true;
    };
    if (a == "--help" || a == "-h") {
      std::cout << pb::gui::kUsage;
      return 0;
    } else if (a == "--skeleton") {
      if (!value(&options.skeleton)) return pb::gui::UsageError("--skeleton needs a value");
    } else if (a == "-o") {
      if (!value(&options.output)) return pb::gui::UsageError("-o needs OUT.anvil");
    } else if (a == "--device") {
      if (!value(&options.device)) return pb::gui::UsageError("--device needs a URI");
    } else if (a == "--fast") {
      options.fast = true;
    } else if (a == "--mapping") {
      if (!value(&options.mapping)) return pb::gui::UsageError("--mapping needs a file");
    } else if (a == "--calibration") {
      if (!value(&options.calibration)) return pb::gui::UsageError("--calibration needs a file");
    } else if (a == "--no-calibration") {
      options.no_calibration = true;
    } else if (a == "--fps") {
      std::string f;
      if (!value(&f)) return pb::gui::UsageError("--fps needs a frame rate");
      double fps = 0.0;
      const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), fps);
      if (ec != std::errc() || end != f.data() + f.size() || !(fps >= pb::gui::kMinFps) ||
          !(fps <= pb::gui::kMaxFps)) {
        return pb::gui::UsageError("--fps wants a frame rate from 1 to 1000, not '" + f + "'");
      }
      options.fps = fps;
    } else if (a == "--script") {
      if (!value(&options.script)) return pb::gui::UsageError("--script needs a file");
    } else if (a == "--size") {
      std::string s;
      if (!value(&s)) return pb::gui::UsageError("--size needs WxH");
      const auto wh = pb::cli::ParseImageSize(s, 64, 8192);
      if (!wh) return pb::gui::UsageError(wh.error().message);
      options.width = wh->first;
      options.height = wh->second;
    } else if (!a.empty() && a[0] == '-') {
      return pb::gui::UsageError("unknown option " + a);
    } else if (options.anvil.empty()) {
      options.anvil = a;
    } else {
      return pb::gui::UsageError("one annotation at a time");
    }
  }
  if (!options.output.empty() && options.anvil.empty()) {
    return pb::gui::UsageError("-o goes with an annotation to edit");
  }
  for (const auto& [set, name] : {std::pair{options.fast, "--fast"},
                                  std::pair{!options.mapping.empty(), "--mapping"},
                                  std::pair{!options.calibration.empty(), "--calibration"},
                                  std::pair{options.no_calibration, "--no-calibration"}}) {
    if (set && options.device.empty()) {
      return pb::gui::UsageError(std::string(name) + " goes with --device");
    }
  }
  if (options.no_calibration && !options.calibration.empty()) {
    return pb::gui::UsageError("--no-calibration excludes --calibration");
  }
  return pb::gui::Run(options);
}

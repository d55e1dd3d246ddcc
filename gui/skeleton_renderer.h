// gui/skeleton_renderer.h: draws a posed skeleton with OpenGL, the figure
// view of the pose studio and of `posebridge render`.
//
// The figure is a stick puppet: a sphere at every joint and a cylinder from
// every joint to its parent, lit by a light at the eye (so what faces the
// viewer shows its full colour). Joints named for the left side ("l_...",
// "left...", "...Left...") are blue, the right side orange, the rest grey;
// the default humanoid faces +Z, so its left is +X.
//
// The geometry is built on the CPU (BuildSkeletonMesh, pure, testable
// without OpenGL) and drawn with one OpenGL 3.3 program. The camera is
// core/view/camera.h's: ClipFromModel gives the matrix that puts a point
// where Camera::Project puts it, so a touch on the screen and the pixel
// under it agree.
//
// A document's meshes (gui/figure_meshes.h) can join the figure, posed
// with it, in one wood colour.
//
// Thread safety: a SkeletonRenderer belongs to the context it was created
// with, which must be current on the calling thread for every call,
// including the destructor.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "core/animation/pose.h"
#include "core/math/transform.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"
#include "core/view/camera.h"
#include "gui/gl_context.h"
#include "gui/image.h"

namespace pb::gui {

// The standard views: the figure from its front (the eye on +Z, looking
// toward -Z), from its left side (the eye on +X) and from above (the eye on
// +Y, tilted 1 degree toward +Z: Camera keeps its pitch within 89 degrees,
// so screen up is -Z, the figure's back).
enum class View { kFront, kSide, kTop };

// "front", "side", "top".
Result<View> ParseView(std::string_view name);
std::string_view ViewName(View view);

struct Colour {
  float r = 0.0f, g = 0.0f, b = 0.0f;  // 0..1
};

struct RenderStyle {
  Colour background{0.96f, 0.96f, 0.95f};
  Colour centre{0.62f, 0.62f, 0.60f};
  Colour left{0.20f, 0.45f, 0.85f};
  Colour right{0.90f, 0.45f, 0.15f};
  Colour mesh{0.80f, 0.66f, 0.47f};  // a document's meshes (gui/figure_meshes.h): wood
  // Radii as shares of the figure's size (the diagonal of the box that
  // holds its joints), so any skeleton looks alike at any scale.
  double joint_radius_share = 0.014;
  double bone_radius_share = 0.007;
  // Light: what a surface facing away from the eye keeps (0..1).
  double ambient = 0.30;
};

// Which side a joint name belongs to: -1 left, +1 right, 0 neither.
int JointSide(std::string_view name);

// Triangles, three vertices each; a vertex is position (model space, m),
// unit normal and colour: 9 floats.
struct SkeletonMesh {
  static constexpr int kFloatsPerVertex = 9;
  std::vector<float> vertices;
  Eigen::Vector3d lo_m = Eigen::Vector3d::Zero();  // the box that holds every vertex
  Eigen::Vector3d hi_m = Eigen::Vector3d::Zero();
  size_t vertex_count() const { return vertices.size() / kFloatsPerVertex; }
  // Appends one vertex (`normal` unit length) and widens the box to it.
  void Add(const Eigen::Vector3d& position_m, const Eigen::Vector3d& normal, const Colour& c);
};

// The figure of `skeleton` with its model-space joint transforms `models`
// (size num_joints(), from LocalToModel). `size_m` is the figure size the
// radii are shares of (0: the diagonal of the joints' own box).
SkeletonMesh BuildSkeletonMesh(const Skeleton& skeleton, std::span<const Transform> models,
                               const RenderStyle& style, double size_m = 0.0);

// An orthographic camera of `view` that shows the box [lo_m, hi_m] whole
// and centred on a width_px x height_px image (1 mm of Camera's screen = 1
// pixel), the box's larger projected side filling `fill` of the image.
Camera ViewCamera(View view, const Eigen::Vector3d& lo_m, const Eigen::Vector3d& hi_m, int width_px,
                  int height_px, double fill = 0.85);

// The OpenGL clip-space matrix (column vectors) of `camera`, depth mapped
// from near_m..far_m in front of the eye to -1..1: normalised device x, y
// of a point are where Camera::Project puts it, as -1..1 across the screen
// (y up, where the screen's y runs down).
Eigen::Matrix4d ClipFromModel(const Camera& camera, double near_m, double far_m);

class SkeletonRenderer {
 public:
  // Loads the context's entry points and compiles the program. Fails
  // (kUnsupported) on a context without OpenGL 3.3.
  static Result<SkeletonRenderer> Create(const GlContext& context);

  SkeletonRenderer(SkeletonRenderer&&) noexcept;
  SkeletonRenderer& operator=(SkeletonRenderer&&) noexcept;
  ~SkeletonRenderer();

  // Clears the default framebuffer (width x height) to the background and
  // draws `mesh` as `camera` sees it. Fails on an OpenGL error.
  Result<void> Draw(const SkeletonMesh& mesh, const Camera& camera, const RenderStyle& style,
                    int width, int height);

  // The default framebuffer as an image, top row first.
  Result<Image> ReadPixels(int width, int height) const;

 private:
  struct State;
  explicit SkeletonRenderer(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

// A pose's figure as every view draws it: the meshes of the pose and of
// the rest pose, both with the radii of the rest pose's size, so that one
// skeleton's poses look alike. Fails (kInvalidArgument) when `pose` does
// not fit `skeleton`.
struct Figure {
  SkeletonMesh rest;
  SkeletonMesh posed;
};
// With `meshes` (bound to `skeleton`), their posed triangles join both.
struct FigureMeshes;
Result<Figure> BuildFigure(const Skeleton& skeleton, const Pose& pose, const RenderStyle& style,
                           const FigureMeshes* meshes = nullptr);

// Figure::posed alone, for drawing a frame whose camera is already framed
// (the studio, every frame): the rest pose's mesh is only for framing.
Result<SkeletonMesh> BuildPosedMesh(const Skeleton& skeleton, const Pose& pose,
                                    const RenderStyle& style, const FigureMeshes* meshes = nullptr);

// ViewCamera of `view` framing both meshes of `figure`.
Camera FigureCamera(const Figure& figure, View view, int width_px, int height_px);

// Everything at once, offscreen (an OSMesa context of its own): `pose` of
// `skeleton` in `view`, framed to hold both the pose and the rest pose (so
// poses within the rest pose's box share its scale and centre; one that
// reaches out of it widens the frame rather than being cut off).
struct RenderOptions {
  View view = View::kFront;
  int width = 800;
  int height = 600;
  RenderStyle style;
  // A document's meshes, bound to the skeleton (gui/figure_meshes.h), or
  // none: the stick figure alone. Borrowed for the call.
  const FigureMeshes* meshes = nullptr;
};
struct Rendering {
  Image image;
  Camera camera;  // the camera it was drawn with (Camera::Project: pixels)
};
Result<Rendering> RenderPose(const Skeleton& skeleton, const Pose& pose,
                             const RenderOptions& options);

}  // namespace pb::gui
